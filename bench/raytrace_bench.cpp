// Ray engine throughput: incoherent cosine-hemisphere rays from points of the true surfaces of
// a scene of about 450k triangles (a closed room and 36 spheres, the scene of
// ../shared/docs/deps.md §5), traced through raytrace::Scene with Tabellion-Lamorlette
// offsetting and hit records (intersect() then surface()) against raw rtcIntersect1 on the
// same triangles and rays, side by side, on 1 and 2 threads; and the time to build trace
// scenes of about 1M triangles, the BVH alone and the whole TraceScene (coarse dicing of RIB
// primitives included).
//
//   raytrace_bench [--rays N] [--repeat R]
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "raytrace/scene.h"
#include "reyes/camera.h"
#include "reyes/scene.h"
#include "reyes/trace_scene.h"
#include "ribparse/ribparse.h"

using namespace raytrace;

namespace {

double wall() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}
double cpu() {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// A grid of nu x nv quads over a parametric surface f(u, v) -> (P, N), as two triangles each.
template <class F>
Mesh gridMesh(int nu, int nv, F f, float errorBound) {
    Mesh m;
    m.P.emplace_back();
    for (int j = 0; j <= nv; ++j)
        for (int i = 0; i <= nu; ++i) {
            Vec3 p, n;
            f(float(i) / float(nu), float(j) / float(nv), p, n);
            m.P[0].push_back(p);
            m.N.push_back(n);
            m.uv.emplace_back(float(i) / float(nu), float(j) / float(nv));
        }
    for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
            uint32_t a = uint32_t(j * (nu + 1) + i), b = a + 1, c = a + uint32_t(nu + 1), d = c + 1;
            m.triangles.insert(m.triangles.end(), {a, b, d, a, d, c});
        }
    m.errorBound = errorBound;
    return m;
}

struct Source {
    Vec3 centre{0.0f};
    float radius = 0;  // 0: a wall
    Vec3 corner{0.0f}, du{0.0f}, dv{0.0f}, normal{0.0f};
    float offset = 0;
};

// The room (10 x 4 x 10, walls of 100 x 100 quads, facing in) and 36 spheres of 96 x 48 quads.
void buildRoom(Scene& scene, std::vector<Source>& sources) {
    auto wall = [&](Vec3 corner, Vec3 du, Vec3 dv) {
        Vec3 n = glm::normalize(glm::cross(du, dv));
        scene.add(gridMesh(
            100, 100,
            [&](float u, float v, Vec3& p, Vec3& nn) {
                p = corner + u * du + v * dv;
                nn = n;
            },
            0.0f));
        Source s;
        s.corner = corner;
        s.du = du;
        s.dv = dv;
        s.normal = n;
        s.offset = 1e-4f;
        sources.push_back(s);
    };
    const float X = 5, Y = 4, Z = 5;
    // Walls face into the room.
    auto inward = [&](Vec3 corner, Vec3 du, Vec3 dv) {
        Vec3 n = glm::cross(du, dv), centre(0, Y / 2, 0);
        if (glm::dot(n, centre - (corner + 0.5f * du + 0.5f * dv)) < 0) std::swap(du, dv);
        wall(corner, du, dv);
    };
    inward({-X, 0, -Z}, {2 * X, 0, 0}, {0, 0, 2 * Z});  // floor
    inward({-X, Y, -Z}, {2 * X, 0, 0}, {0, 0, 2 * Z});  // ceiling
    inward({-X, 0, -Z}, {2 * X, 0, 0}, {0, Y, 0});      // back
    inward({-X, 0, Z}, {2 * X, 0, 0}, {0, Y, 0});       // front
    inward({-X, 0, -Z}, {0, 0, 2 * Z}, {0, Y, 0});      // left
    inward({X, 0, -Z}, {0, 0, 2 * Z}, {0, Y, 0});       // right
    for (int k = 0; k < 36; ++k) {
        Vec3 c(-3.75f + 1.5f * float(k % 6), 0.6f + 0.4f * float(k % 3), -3.75f + 1.5f * float(k / 6));
        const float r = 0.5f;
        // Sagitta of a chord of the 96-segment great circle, with margin for the quad diagonals.
        float err = 2 * r * (1 - std::cos(3.14159265f / 48));
        scene.add(gridMesh(
            96, 48,
            [&](float u, float v, Vec3& p, Vec3& n) {
                float phi = 6.2831853f * u, theta = 3.14159265f * v;
                n = Vec3(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
                p = c + r * n;
            },
            err));
        Source s;
        s.centre = c;
        s.radius = r;
        s.offset = 1.25f * err;
        sources.push_back(s);
    }
}

// Rays from random points of the true surfaces (not the triangles), 64 cosine-distributed per
// point, grouped by point as a renderer shoots them.
std::vector<Ray> hemisphereRays(const std::vector<Source>& sources, size_t count) {
    std::mt19937 rng(4242);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::uniform_int_distribution<size_t> pick(0, sources.size() - 1);
    std::vector<Ray> rays;
    rays.reserve(count);
    while (rays.size() < count) {
        const Source& s = sources[pick(rng)];
        Vec3 p, n;
        if (s.radius > 0) {
            float z = 2 * unit(rng) - 1, phi = 6.2831853f * unit(rng), q = std::sqrt(1 - z * z);
            n = Vec3(q * std::cos(phi), z, q * std::sin(phi));
            p = s.centre + s.radius * n;
        } else {
            p = s.corner + unit(rng) * s.du + unit(rng) * s.dv;
            n = s.normal;
        }
        Vec3 a = std::fabs(n.x) < 0.9f ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
        Vec3 t = glm::normalize(glm::cross(a, n)), b = glm::cross(n, t);
        for (int k = 0; k < 64 && rays.size() < count; ++k) {
            float u1 = unit(rng), u2 = unit(rng), r = std::sqrt(u1), ph = 6.2831853f * u2;
            Ray ray;
            ray.org = p;
            ray.dir = r * std::cos(ph) * t + r * std::sin(ph) * b + std::sqrt(1 - u1) * n;
            ray.offset = s.offset;
            ray.normal = n;
            rays.push_back(ray);
        }
    }
    return rays;
}

struct Rate {
    double wallS = 0, cpuS = 0;
};

template <class F>
Rate timeRun(int threads, size_t n, F f) {
    tbb::task_arena arena(threads);
    Rate r;
    double w0 = wall(), c0 = cpu();
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256),
                          [&](const tbb::blocked_range<size_t>& range) { f(range.begin(), range.end()); });
    });
    r.wallS = wall() - w0;
    r.cpuS = cpu() - c0;
    return r;
}

// About 1M coarse triangles from RIB: 520 spheres and 520 bicubic patches.
std::string millionTriangleRib() {
    std::ostringstream rib;
    rib << "Format 640 480 1\nProjection \"perspective\" \"fov\" [40]\nTranslate 0 0 40\n"
           "WorldBegin\n";
    for (int k = 0; k < 520; ++k) {
        rib << "AttributeBegin\nTranslate " << (k % 20) - 10 << " " << (k / 20) - 10 << " 0\n"
            << "Sphere 0.45 -0.45 0.45 360\nAttributeEnd\n";
        rib << "AttributeBegin\nTranslate " << (k % 20) - 10 << " " << (k / 20) - 10 << " 3\n"
            << "Patch \"bicubic\" \"P\" [";
        for (int j = 0; j < 4; ++j)
            for (int i = 0; i < 4; ++i)
                rib << (i / 3.0 - 0.5) << " " << (j / 3.0 - 0.5) << " " << ((i * j) % 3) * 0.1 << " ";
        rib << "]\nAttributeEnd\n";
    }
    rib << "WorldEnd\n";
    return rib.str();
}

}  // namespace

int main(int argc, char** argv) {
    size_t count = 1 << 20;
    int repeat = 3;
    for (int i = 1; i + 1 < argc; ++i) {
        if (!std::strcmp(argv[i], "--rays")) count = size_t(std::atol(argv[++i]));
        else if (!std::strcmp(argv[i], "--repeat")) repeat = std::atoi(argv[++i]);
    }
    Scene scene;
    std::vector<Source> sources;
    buildRoom(scene, sources);
    {
        tbb::task_arena arena(2);
        arena.execute([&] { scene.commit(); });
    }
    std::printf("scene: %zu triangles in %zu meshes, BVH built in %.3f s (2 threads)\n",
                scene.stats().triangles, scene.stats().meshes, scene.stats().buildSeconds);
    std::vector<Ray> rays = hemisphereRays(sources, count);
    std::vector<Hit> hits(rays.size());
    std::vector<SurfacePoint> points(rays.size());
    std::printf("rays: %zu incoherent cosine-hemisphere rays from true-surface points, 64 per point\n",
                rays.size());

    for (int threads : {1, 2}) {
        Rate bestRaw{1e30, 1e30}, bestModule{1e30, 1e30}, bestShaded{1e30, 1e30};
        size_t rawHits = 0, moduleHits = 0;
        // Interleaved, best of `repeat`: the machine's speed drifts, the ratio should not.
        for (int r = 0; r < repeat; ++r) {
            Rate raw = timeRun(threads, rays.size(), [&](size_t b, size_t e) {
                scene.intersectRaw(&rays[b], &hits[b], e - b);
            });
            if (r == 0) {
                rawHits = 0;
                for (const Hit& h : hits) rawHits += h.valid();
            }
            // The module's query: offsetting, and the hit record (primitive, barycentrics,
            // distance, world-space Ng, effective origin).
            Rate mod = timeRun(threads, rays.size(), [&](size_t b, size_t e) {
                scene.intersect(&rays[b], &hits[b], e - b);
            });
            if (r == 0) {
                moduleHits = 0;
                for (const Hit& h : hits) moduleHits += h.valid();
            }
            // And what a renderer then asks of each hit: position, interpolated normal, (u, v).
            Rate shaded = timeRun(threads, rays.size(), [&](size_t b, size_t e) {
                for (size_t i = b; i < e; ++i) {
                    hits[i] = scene.intersect(rays[i]);
                    if (hits[i].valid()) points[i] = scene.surface(rays[i], hits[i]);
                }
            });
            if (raw.wallS < bestRaw.wallS) bestRaw = raw;
            if (mod.wallS < bestModule.wallS) bestModule = mod;
            if (shaded.wallS < bestShaded.wallS) bestShaded = shaded;
        }
        const double n = double(rays.size()) * 1e-6;
        std::printf("%d thread%s: raw rtcIntersect1 %.2f Mrays/s (%.2f per cpu-s); module "
                    "(offsetting + hit records) %.2f Mrays/s (%.2f per cpu-s) = %.0f%% of raw; "
                    "module + surface() %.2f Mrays/s = %.0f%% of raw; hits %zu raw, %zu module\n",
                    threads, threads > 1 ? "s" : "", n / bestRaw.wallS, n / bestRaw.cpuS,
                    n / bestModule.wallS, n / bestModule.cpuS,
                    100.0 * bestRaw.wallS / bestModule.wallS, n / bestShaded.wallS,
                    100.0 * bestRaw.wallS / bestShaded.wallS, rawHits, moduleHits);
    }

    // Building 1M triangles: the BVH of ready meshes, then a whole TraceScene from RIB.
    {
        Scene big;
        for (int k = 0; k < 110; ++k) {
            Vec3 c(float(k % 10) * 1.2f, float(k / 10) * 1.2f, 0);
            big.add(gridMesh(
                96, 48,
                [&](float u, float v, Vec3& p, Vec3& nn) {
                    float phi = 6.2831853f * u, theta = 3.14159265f * v;
                    nn = Vec3(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
                    p = c + 0.5f * nn;
                },
                0.0f));
        }
        tbb::task_arena arena(2);
        double w0 = wall();
        arena.execute([&] { big.commit(); });
        std::printf("build: %zu triangles, BVH in %.3f s wall (2 threads)\n",
                    big.stats().triangles, wall() - w0);
    }
    {
        std::ostringstream log;
        reyes::Diagnostics diag(&log);
        std::vector<reyes::FrameScene> frames;
        reyes::SceneBuilder builder(diag, [&](reyes::FrameScene& f) { frames.push_back(f); });
        reyes::RibParser parser(builder, diag);
        builder.setParser(&parser);
        parser.parseString(millionTriangleRib(), "bench.rib");
        parser.finish();
        if (frames.empty()) {
            std::fprintf(stderr, "raytrace_bench: the build scene did not parse:\n%s", log.str().c_str());
            return 1;
        }
        reyes::Camera camera(frames[0].options, frames[0].worldToCamera);
        for (int threads : {1, 2}) {
            tbb::task_arena arena(threads);
            double w0 = wall(), c0 = cpu();
            std::unique_ptr<reyes::TraceScene> ts;
            arena.execute([&] { ts = std::make_unique<reyes::TraceScene>(frames[0], camera); });
            double w = wall() - w0, c = cpu() - c0;
            std::printf("build: TraceScene of %zu primitives, %zu coarse triangles: %.3f s wall "
                        "(%.3f cpu) on %d thread%s: dicing %.3f s, BVH %.3f s\n",
                        ts->counts().primitives, ts->counts().triangles, w, c, threads,
                        threads > 1 ? "s" : "", ts->counts().diceSeconds, ts->counts().buildSeconds);
        }
    }
    return 0;
}
