#include "reyes/preview_render.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "preview/plane_sampler.h"
#include "preview/visibility.h"
#include "reyes/filters.h"
#include "reyes/image.h"
#include "reyes/irradiance_driver.h"
#include "reyes/ray_services.h"
#include "reyes/shader_library.h"
#include "reyes/trace_scene.h"
#include "reyes/vertex_radiance.h"
#include "shading/stratified.h"
#include "util/parallel.h"

namespace reyes {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

preview::View viewOf(const Camera& cam, const FrameScene& frame) {
    preview::View v;
    v.width = cam.xres();
    v.height = cam.yres();
    v.worldToCamera = frame.worldToCamera.at(cam.shutterOpen());
    v.perspective = cam.perspective();
    v.focal = cam.focal();
    for (int i = 0; i < 4; ++i) v.screen[i] = cam.screenWindow(i);
    v.hither = cam.hither();
    return v;
}

// Per pixel beyond the G-buffer: the offset of rays leaving it, the trace scene's id of its
// surface (kNone: not known) and its camera depth.
struct PixelExtras {
    std::vector<float> offset, depth;
    std::vector<uint32_t> from;
    // What the pixel's own shader is run on (camera space): the hit and the view direction.
    std::vector<raytrace::SurfacePoint> hit;
    std::vector<Vec3> I;
};

// What a pixel centre sees: the world-space hit and the camera-space direction it was seen
// along. False: nothing.
using PixelFinder = std::function<bool(int x, int y, raytrace::SurfacePoint& world, Vec3& cameraDir)>;

// The G-buffer from what each pixel centre sees, each row's hits shaded together as indirect
// light sees them (direct light x Cs, and Cs).
// `directLight`: each pixel's direct light and Cs too, for the matte image (the scene's
// shaders, run at the pixels later, make their own: a third of the G-buffer's time).
void shadeGBuffer(const PreparedFrame& pf, const PixelFinder& find, preview::GBuffer& g,
                  PixelExtras& extras, bool directLight) {
    const TraceScene& ts = pf.traceScene();
    const preview::View& v = g.view;
    extras.offset.assign(g.size(), 0.0f);
    extras.from.assign(g.size(), raytrace::kNone);
    extras.depth.assign(g.size(), 0.0f);
    extras.hit.assign(g.size(), raytrace::SurfacePoint{});
    extras.I.assign(g.size(), Vec3(0.0f));
    tbb::parallel_for(tbb::blocked_range<int>(0, v.height), [&](const tbb::blocked_range<int>& rows) {
        std::vector<raytrace::SurfacePoint> hits;
        std::vector<ShadeVec> I, L, Cs;
        std::vector<size_t> where;
        for (int y = rows.begin(); y < rows.end(); ++y) {
            hits.clear();
            I.clear();
            where.clear();
            for (int x = 0; x < v.width; ++x) {
                raytrace::SurfacePoint world;
                Vec3 d;
                if (!find(x, y, world, d)) continue;
                const size_t i = size_t(y) * size_t(v.width) + size_t(x);
                Vec3 n = glm::length(world.N) > 0 ? world.N : world.Ng;
                if (!(glm::length(n) > 0)) continue;
                n = glm::normalize(n);
                if (glm::dot(n, transformVector(ts.cameraToWorld(), d)) > 0) n = -n;  // the side the camera sees
                g.P[i] = world.P;
                g.N[i] = n;
                g.valid[i] = 1;
                extras.depth[i] = transformPoint(ts.worldToCamera(), world.P).z;
                extras.offset[i] = ts.offsetFor(ts.primitive(world.user).get());
                extras.from[i] = world.user;
                hits.push_back(toCameraHit(ts, world));
                I.push_back(d);
                where.push_back(i);
                extras.hit[i] = hits.back();
                extras.I[i] = d;
            }
            if (hits.empty() || !directLight) continue;
            L.assign(hits.size(), ShadeVec(0.0f));
            Cs.assign(hits.size(), ShadeVec(0.0f));
            // The last level: direct light only (indirect light is what the records bring).
            pf.hitShader().hitRadiance(hits.data(), I.data(), hits.size(), L.data(),
                                       &pf.irradianceContext(), pf.bounces(), 64, 0.0f, Cs.data());
            for (size_t k = 0; k < hits.size(); ++k) {
                g.direct[where[k]] = L[k];
                g.albedo[where[k]] = Cs[k];
            }
        }
    });
}

// The image's pixels (one sample at each centre, or the mean of an edge pixel's) filtered by
// the frame's PixelFilter; `seen`: the pixels that hold a sample (others count as black).
void filterImage(std::vector<Vec3>& image, const std::vector<uint8_t>& seen,
                 const preview::GBuffer& g, const RenderOptions& o) {
    PixelFilter filter;
    if (!filter.set(o.filter, o.filterWidth[0], o.filterWidth[1])) filter.set("gaussian", 2, 2);
    const int w = g.view.width, h = g.view.height;
    const int rx = int(std::floor(0.5f * filter.xwidth())),
              ry = int(std::floor(0.5f * filter.ywidth()));
    if (rx == 0 && ry == 0) return;
    std::vector<float> weights;
    for (int dy = -ry; dy <= ry; ++dy)
        for (int dx = -rx; dx <= rx; ++dx) weights.push_back(filter(float(dx), float(dy)));
    const std::vector<Vec3> samples = image;
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < w; ++x) {
                Vec3 sum(0.0f);
                float total = 0;
                size_t k = 0;
                for (int dy = -ry; dy <= ry; ++dy)
                    for (int dx = -rx; dx <= rx; ++dx, ++k) {
                        const int xx = x + dx, yy = y + dy;
                        if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
                        const size_t j = size_t(yy) * size_t(w) + size_t(xx);
                        total += weights[k];
                        if (seen[j]) sum += weights[k] * samples[j];
                    }
                if (total != 0) image[size_t(y) * size_t(w) + size_t(x)] = sum / total;
            }
    });
}

// What raster point (x, y) sees through the trace scene at shutter open: false when nothing.
bool traceRaster(const PreparedFrame& pf, const preview::View& v, float x, float y,
                 raytrace::Ray& r, raytrace::Hit& h, Vec3& d) {
    const TraceScene& ts = pf.traceScene();
    Vec3 o;
    v.rasterRay(x, y, o, d);
    r = raytrace::Ray{};
    r.org = transformPoint(ts.cameraToWorld(), o);
    r.dir = transformVector(ts.cameraToWorld(), d);
    r.time = ts.rayTime(pf.camera().shutterOpen());
    r.mask = raytrace::kTraceRays;
    h = ts.rays().intersect(r);
    return h.valid();
}

// Edge pixels (PreviewOptions::edgeSamples): where the one-sample image changes by more than
// a tenth of its mean towards a neighbour, or a neighbour sees nothing and the pixel does (or
// the other way round), each is shaded again at n x n points of a lattice within it and takes
// their mean (what is not seen counts as black, as in the final's pixels); `seen` marks them.
size_t shadeEdges(const PreparedFrame& pf, const preview::GBuffer& g, int n,
                  std::vector<Vec3>& image, std::vector<uint8_t>& seen) {
    const int w = g.view.width, h = g.view.height;
    double mean = 0;
    size_t count = 0;
    for (size_t i = 0; i < g.size(); ++i)
        if (g.valid[i]) {
            mean += double(image[i].x + image[i].y + image[i].z) / 3.0;
            ++count;
        }
    if (count == 0 || n < 2) return 0;
    const float threshold = float(0.1 * mean / double(count));
    auto lum = [&](size_t i) { return (image[i].x + image[i].y + image[i].z) / 3.0f; };
    std::vector<uint32_t> edges;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * size_t(w) + size_t(x);
            bool edge = false;
            for (int dy = -1; dy <= 1 && !edge; ++dy)
                for (int dx = -1; dx <= 1 && !edge; ++dx) {
                    const int xx = x + dx, yy = y + dy;
                    if ((dx == 0 && dy == 0) || xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
                    const size_t j = size_t(yy) * size_t(w) + size_t(xx);
                    edge = g.valid[i] != g.valid[j] ||
                           (g.valid[i] && std::fabs(lum(i) - lum(j)) > threshold);
                }
            if (edge) edges.push_back(uint32_t(i));
        }
    const TraceScene& ts = pf.traceScene();
    std::vector<Vec3> shaded(edges.size(), Vec3(0.0f));
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, edges.size(), 64),
        [&](const tbb::blocked_range<size_t>& range) {
            std::vector<raytrace::SurfacePoint> hits;
            std::vector<ShadeVec> I, Ci;
            std::vector<size_t> owner;
            for (size_t e = range.begin(); e < range.end(); ++e) {
                const int x = int(edges[e] % uint32_t(w)), y = int(edges[e] / uint32_t(w));
                for (int sy = 0; sy < n; ++sy)
                    for (int sx = 0; sx < n; ++sx) {
                        raytrace::Ray r;
                        raytrace::Hit hit;
                        Vec3 d;
                        if (!traceRaster(pf, g.view, float(x) + (float(sx) + 0.5f) / float(n),
                                         float(y) + (float(sy) + 0.5f) / float(n), r, hit, d))
                            continue;
                        hits.push_back(toCameraHit(ts, ts.rays().surface(r, hit)));
                        I.push_back(d);
                        owner.push_back(e);
                    }
            }
            if (hits.empty()) return;
            Ci.assign(hits.size(), ShadeVec(0.0f));
            pf.hitShader().shadeHits(hits.data(), I.data(), hits.size(), 0, Ci.data());
            for (size_t k = 0; k < hits.size(); ++k) shaded[owner[k]] += Ci[k];
        });
    const float per = 1.0f / float(n * n);
    for (size_t e = 0; e < edges.size(); ++e) {
        image[edges[e]] = shaded[e] * per;
        seen[edges[e]] = 1;
    }
    return edges.size();
}

// One ray per pixel centre through the trace scene (the coarse tessellation).
PixelFinder rayFinder(const PreparedFrame& pf, const preview::View& v) {
    return [&pf, &v](int x, int y, raytrace::SurfacePoint& world, Vec3& d) {
        const TraceScene& ts = pf.traceScene();
        Vec3 o;
        raytrace::Ray r;
        raytrace::Hit h;
        // A ray that slips through a crack between the coarse grids of one surface (they are
        // diced apart) tries again a third of a pixel away.
        static const float kRetry[5][2] = {{0.5f, 0.5f}, {0.17f, 0.17f}, {0.83f, 0.83f}, {0.17f, 0.83f}, {0.83f, 0.17f}};
        for (const auto& at : kRetry) {
            v.rasterRay(float(x) + at[0], float(y) + at[1], o, d);
            r.org = transformPoint(ts.cameraToWorld(), o);
            r.dir = transformVector(ts.cameraToWorld(), d);
            r.time = ts.rayTime(pf.camera().shutterOpen());
            r.mask = raytrace::kTraceRays;
            h = ts.rays().intersect(r);
            if (h.valid()) break;
        }
        if (!h.valid()) return false;
        world = ts.rays().surface(r, h);
        return true;
    };
}

// The trace scene's world meshes at shutter open as a triangle soup for the GPU.
preview::TriangleSoup triangleSoup(const raytrace::Scene& scene, const WorldVertices& vertices) {
    preview::TriangleSoup soup;
    for (size_t mi = 0; mi < scene.worldMeshCount(); ++mi) {
        const raytrace::Mesh* mp = scene.worldMesh(mi);
        if (!mp || !(mp->mask & raytrace::kTraceRays) || vertices[mi].empty()) continue;
        const raytrace::Mesh& m = *mp;
        for (size_t t = 0; t < m.triangleCount(); ++t) {
            for (int c = 0; c < 3; ++c) soup.P.push_back(vertices[mi][m.triangles[3 * t + size_t(c)]]);
            soup.mesh.push_back(uint32_t(mi));
            soup.triangle.push_back(uint32_t(t));
        }
    }
    return soup;
}

// The triangles rasterised on the GPU (a visibility buffer), each pixel's hit rebuilt from its
// triangle and barycentrics.
PixelFinder rasterFinder(const PreparedFrame& pf, const preview::View& v, const WorldVertices& vertices,
                         const std::vector<preview::VisibleTriangle>& seen) {
    return [&pf, &v, &vertices, &seen](int x, int y, raytrace::SurfacePoint& world, Vec3& d) {
        const preview::VisibleTriangle& s = seen[size_t(y) * size_t(v.width) + size_t(x)];
        if (s.mesh == preview::VisibleTriangle::kNone) return false;
        const TraceScene& ts = pf.traceScene();
        const raytrace::Mesh& m = *ts.rays().worldMesh(s.mesh);
        const uint32_t* tri = &m.triangles[3 * size_t(s.triangle)];
        const std::vector<Vec3>& P = vertices[s.mesh];
        const Vec3 &p0 = P[tri[0]], &p1 = P[tri[1]], &p2 = P[tri[2]];
        raytrace::Hit h;
        h.mesh = s.mesh;
        h.triangle = s.triangle;
        h.b1 = s.b1;
        h.b2 = s.b2;
        h.t = 0;
        h.Ng = glm::cross(p1 - p0, p2 - p0);
        raytrace::Ray r;
        r.org = (1.0f - s.b1 - s.b2) * p0 + s.b1 * p1 + s.b2 * p2;
        world = ts.rays().surface(r, h);
        d = v.perspective ? glm::normalize(transformPoint(ts.worldToCamera(), world.P)) : Vec3(0, 0, 1);
        return true;
    };
}

// Records by ray tracing: the renderer's own hemisphere sampler (rays offset past the coarse
// surface, radiance at hits = direct light x Cs, §4.3), rays in parallel chunks.
preview::RecordMaker rayTracedMaker(const PreparedFrame& pf, icache::Cache& cache,
                                    const PixelExtras& extras, int samples) {
    return [&pf, &cache, &extras, samples](const preview::GBuffer& g, int x, int y) {
        const size_t i = size_t(y) * size_t(g.view.width) + size_t(x);
        const TraceScene& ts = pf.traceScene();
        const float offset = extras.offset[i];
        const uint32_t from = extras.from[i];
        const float time = ts.rayTime(pf.camera().shutterOpen());
        const Vec3 background = pf.background();
        icache::HemisphereSampler sampler = [&](const Vec3& P, const Vec3& N, const std::vector<Vec3>& dirs,
                                                std::vector<icache::RadianceSample>& out) {
            ts.occlusionRays.fetch_add(dirs.size(), std::memory_order_relaxed);
            // All the hits of the hemisphere shaded together (one grid per surface they hit):
            // records are made in parallel batches, each one's rays on one thread.
            std::vector<raytrace::SurfacePoint> hits;
            std::vector<ShadeVec> I, L;
            std::vector<size_t> which;
            std::vector<raytrace::Hit> raw;
            std::vector<Vec3> rawDirs;
            for (size_t k = 0; k < dirs.size(); ++k) {
                raytrace::Ray r;
                r.org = P;
                r.dir = dirs[k];
                r.offset = offset;
                r.from = from;
                r.normal = N;
                r.time = time;
                r.mask = raytrace::kTraceRays;
                const raytrace::Hit h = ts.rays().intersect(r);
                if (!h.valid()) {
                    out[k] =
                        icache::RadianceSample{background, std::numeric_limits<float>::infinity()};
                    continue;
                }
                out[k].r = std::max(h.t, 1e-6f);
                hits.push_back(toCameraHit(ts, ts.rays().surface(r, h)));
                I.push_back(transformVector(ts.worldToCamera(), dirs[k]));
                which.push_back(k);
                raw.push_back(h);
                rawDirs.push_back(dirs[k]);
            }
            if (hits.empty()) return;
            // The frame's hit light: baked where Option "icache" "hitlight" says so (the final's
            // records take theirs from the same lattice), else shaded at every hit.
            std::vector<ShadeVec> bakedL(hits.size(), ShadeVec(0.0f));
            std::vector<uint8_t> baked(hits.size(), 0);
            pf.hitShader().bakedRadiance(ts.rays(), raw.data(), rawDirs.data(), raw.size(),
                                         &pf.irradianceContext(), bakedL.data(), baked.data());
            std::vector<raytrace::SurfacePoint> shadedHits;
            std::vector<ShadeVec> shadedI;
            std::vector<size_t> at;
            for (size_t h = 0; h < hits.size(); ++h) {
                if (baked[h]) {
                    out[which[h]].L = bakedL[h];
                    continue;
                }
                shadedHits.push_back(hits[h]);
                shadedI.push_back(I[h]);
                at.push_back(which[h]);
            }
            if (shadedHits.empty()) return;
            L.assign(shadedHits.size(), ShadeVec(0.0f));
            pf.hitShader().hitRadiance(shadedHits.data(), shadedI.data(), shadedHits.size(),
                                       L.data(), &pf.irradianceContext(), 1, samples, 0.2f);
            for (size_t h = 0; h < shadedHits.size(); ++h) out[at[h]].L = L[h];
        };
        const uint32_t seed = hash32(uint32_t(i) ^ 0x5bd1e995u);
        return cache.make(g.P[i], g.N[i], g.view.pixelSize(extras.depth[i]), sampler, seed, 0, samples);
    };
}

// The trace scene as the hemisphere rasteriser draws it (book §5.3): its world meshes at
// shutter open, each vertex carrying the radiance indirect light sees leave it (direct light
// x Cs, as rays' hits get). Instanced prototypes are left out (said once).
preview::RadianceMesh radianceMesh(const PreparedFrame& pf, const WorldVertices& vertices, Diagnostics& diag) {
    const TraceScene& ts = pf.traceScene();
    const raytrace::Scene& scene = ts.rays();
    const VertexHits v = vertexHits(ts, vertices);
    preview::RadianceMesh out;
    for (size_t mi = 0; mi < scene.worldMeshCount(); ++mi) {
        if (v.meshStart[mi] == v.meshStart[mi + 1]) continue;
        const raytrace::Mesh& m = *scene.worldMesh(mi);
        const uint32_t base = uint32_t(out.P.size());
        out.P.insert(out.P.end(), vertices[mi].begin(), vertices[mi].end());
        for (uint32_t t : m.triangles) out.triangles.push_back(base + t);
    }
    if (ts.counts().instances > 0)
        diag.report(ErrorCode::Unimplement, Severity::Warning, SourceLoc{},
                    "--preview-sampler plane: instanced objects are not drawn on the sampling planes");
    out.L = vertexRadiance(pf.hitShader(), pf.irradianceContext(), v, false);
    return out;
}

// Records by rasterising (book §5.3): the radiance mesh drawn on the plane above each, a
// batch of records per read-back, their planes summed on all cores.
preview::BatchRecordMaker planeMaker(preview::GlPlaneRenderer& gpu, const preview::PlaneSampling& plane,
                                     icache::Cache& cache, const PixelExtras& extras) {
    return [&gpu, &plane, &cache, &extras](const preview::GBuffer& g, const std::vector<glm::ivec2>& pixels) {
        std::vector<Vec3> P, N;
        std::vector<float> near;
        std::vector<size_t> at;
        for (const glm::ivec2& p : pixels) {
            const size_t i = size_t(p.y) * size_t(g.view.width) + size_t(p.x);
            P.push_back(g.P[i]);
            N.push_back(g.N[i]);
            near.push_back(std::max(extras.offset[i], 1e-5f * std::abs(extras.depth[i])));
            at.push_back(i);
        }
        std::vector<preview::Vec4> px;
        gpu.render(P, N, near, px);
        const size_t per = size_t(plane.resolution()) * size_t(plane.resolution());
        std::vector<icache::Record> out(pixels.size());
        parallel::forEach(0, pixels.size(), [&](size_t k) {
            const icache::Frame frame = icache::Frame::around(N[k]);
            const icache::HemisphereEstimate e = plane.estimate(frame, &px[k * per], cache.settings().tangentCosine);
            out[k] = cache.fromEstimate(P[k], frame.n, e, g.view.pixelSize(extras.depth[at[k]]));
        });
        return out;
    };
}

}  // namespace

// The G-buffer from the REYES pipeline itself: the frame rendered once with one unjittered
// sample per pixel centre, a box filter of one pixel, every surface a previewmatte, and P, N,
// Cs and Ci (= direct light x Cs) as AOVs. What the final frame sees: fine surfaces,
// displacement, every primitive. False when the pass gave no image.
bool reyesGBuffer(FrameScene& frame, Diagnostics& diag, const RenderSettings& settings, preview::GBuffer& g,
                  PixelExtras& extras, float offset) {
    const RenderOptions saved = frame.options;
    RenderOptions& o = frame.options;
    o.pixelSamples[0] = o.pixelSamples[1] = 1;
    o.jitter = false;
    o.filter = "box";
    o.filterWidth[0] = o.filterWidth[1] = 1;
    o.fstop = FLT_MAX;  // no depth of field: the pixel centre's point
    o.shutterClose = o.shutterOpen;  // everything where the trace scene has it
    o.imager.clear();
    o.crop[0] = o.crop[2] = 0;
    o.crop[1] = o.crop[3] = 1;
    o.displays.clear();
    for (const char* mode : {"rgba", "P", "N", "Cs"}) {
        DisplaySpec d;
        d.name = "gbuffer";
        d.type = "openexr";
        d.mode = mode;
        o.displays.push_back(d);
    }
    RenderSettings s = settings;
    s.writeDisplays = false;
    s.progress = nullptr;
    s.surfaceOverride = ShaderLibrary::shippedFolder() + "/previewmatte.sl";
    bool got = false;
    s.onImage = [&](const FrameBuffer& fb, const FrameScene&) {
        const int cp = fb.channel("P.X"), cn = fb.channel("N.X"), cc = fb.channel("Cs.R");
        if (cp < 0 || cn < 0 || cc < 0 || fb.width() != g.view.width || fb.height() != g.view.height) return;
        got = true;
        const Mat4 toWorld = glm::inverse(g.view.worldToCamera);
        const glm::mat3 normalToWorld = glm::transpose(glm::mat3(g.view.worldToCamera));
        extras.offset.assign(g.size(), offset);
        extras.from.assign(g.size(), raytrace::kNone);
        extras.depth.assign(g.size(), 0.0f);
        for (int y = 0; y < fb.height(); ++y)
            for (int x = 0; x < fb.width(); ++x) {
                const float* p = fb.pixel(x, y);
                const size_t i = size_t(y) * size_t(fb.width()) + size_t(x);
                const float alpha = p[3];
                if (!(alpha > 0)) continue;
                // Colours come premultiplied by coverage; one sample per pixel makes it 0 or 1
                // but for partly transparent surfaces.
                const Vec3 Pc(p[cp], p[cp + 1], p[cp + 2]);
                Vec3 Nc(p[cn], p[cn + 1], p[cn + 2]);
                if (!(glm::length(Nc) > 0)) continue;
                Nc = glm::normalize(Nc);
                if (glm::dot(Nc, Pc) > 0) Nc = -Nc;  // the side the camera sees
                g.P[i] = transformPoint(toWorld, Pc);
                g.N[i] = glm::normalize(normalToWorld * Nc);
                g.albedo[i] = Vec3(p[cc], p[cc + 1], p[cc + 2]) / alpha;
                g.direct[i] = Vec3(p[0], p[1], p[2]) / alpha;
                g.valid[i] = 1;
                extras.depth[i] = Pc.z;
            }
    };
    renderFrame(frame, diag, s);
    frame.options = saved;
    return got;
}

float previewAccuracy(const RenderOptions& frameOptions, const PreviewOptions& options) {
    if (options.accuracy > 0) return options.accuracy;
    const CacheAccuracy frame = cacheAccuracy(frameOptions);
    // Ward's a grows looser, Tabellion's shrinks.
    return frame.weighting == icache::Weighting::Tabellion
               ? frame.accuracy / PreviewOptions::kLooseness
               : frame.accuracy * PreviewOptions::kLooseness;
}

PreviewResult renderPreview(FrameScene& frame, Diagnostics& diag, const RenderSettings& settings,
                            const PreviewOptions& options) {
    const auto start = Clock::now();
    PreviewResult result;
    // The frame's own cache (what the scene's shaders read at the visible points) at the
    // preview's accuracy: records made at a looser one left it gaps at the frame's, where the
    // shaders sampled small hemispheres of their own (--preview-accuracy 0.75 on
    // scenes/irradiance.rib: 5.57 s, against 0.77 s read at 0.75).
    const float accuracy = previewAccuracy(frame.options, options);
    std::unique_ptr<PreparedFrame> pf;
    {
        const RenderOptions saved = frame.options;
        Param a;
        a.name = "accuracy";
        a.floats = {accuracy};
        frame.options.values["icache:accuracy"] = a;
        pf = prepareFrame(frame, diag, settings);
        frame.options = saved;
    }
    // The preview's own cache: the frame's settings (Option "icache"), at the preview's
    // accuracy, starting from the records of --preview-cache or of the frame's cache file.
    icache::Settings cs = pf->irradianceCache() ? pf->irradianceCache()->settings() : icache::Settings();
    cs.accuracy = accuracy;
    cs.samples = options.samples;
    cs.maxSmoothing = std::max(cs.maxSmoothing, pf->smoothing());
    icache::Cache cache(cs);
    if (!options.cacheFile.empty()) {
        std::string why;
        if (!cache.load(options.cacheFile, &why, frame.worldKey))
            diag.report(ErrorCode::System, Severity::Warning, SourceLoc{},
                        "--preview-cache: " + why + "; starting from an empty cache");
    } else if (const icache::Cache* own = pf->irradianceCache()) {
        for (size_t k = 0; k < own->size(); ++k) cache.insert(own->record(uint32_t(k)));
    }
    result.loadedRecords = cache.size();

    auto t = Clock::now();
    preview::GBuffer& g = result.gbuffer;
    g.resize(viewOf(pf->camera(), frame));
    PixelExtras extras;
    // The visible points: rasterised on a GPU (or when asked), else traced; instanced objects
    // are only in the ray-traced scene.
    std::unique_ptr<preview::GlVisibility> raster;
    const bool instanced = pf->traceScene().counts().instances > 0;
    bool fromReyes = false;
    if (options.gbuffer == GBufferSource::Reyes) {
        // Rays leaving the fine surface: the scene's largest offset (the pass does not say
        // which primitive a pixel sees).
        fromReyes = reyesGBuffer(frame, diag, settings, g, extras, pf->traceScene().offsetFor(nullptr));
        if (fromReyes) result.gbufferSource = "reyes";
    } else if (options.gbuffer != GBufferSource::Rays && !instanced &&
               (options.gbuffer != GBufferSource::Automatic || preview::gpuDevicePresent())) {
        std::string why;
        raster = preview::GlVisibility::create(&why);
        if (raster && options.gbuffer == GBufferSource::Automatic && preview::softwareRenderer(raster->name()))
            raster.reset();  // llvmpipe: Embree is as fast and needs no copy of the scene
        if (!raster && options.gbuffer == GBufferSource::OpenGL)
            diag.report(ErrorCode::System, Severity::Warning, SourceLoc{},
                        "--preview-gbuffer gl: no OpenGL context (" + why + "); tracing rays instead");
    } else if (options.gbuffer == GBufferSource::OpenGL) {
        diag.report(ErrorCode::Unimplement, Severity::Warning, SourceLoc{},
                    "--preview-gbuffer gl: the scene has instanced objects; tracing rays instead");
    }
    // The image from the scene's own shaders at the visible points (else a matte of Cs).
    const bool shadersImage = options.shadeSurfaces && !fromReyes && pf->irradianceCache();
    std::vector<preview::VisibleTriangle> seen;
    WorldVertices vertices;
    if (raster || options.planeSampling) vertices = worldVertices(pf->traceScene().rays());
    if (fromReyes) {
    } else if (raster) {
        const preview::TriangleSoup soup = triangleSoup(pf->traceScene().rays(), vertices);
        raster->setTriangles(soup);
        Vec3 lo(1e30f), hi(-1e30f);
        for (const auto& mesh : vertices)
            for (const Vec3& p : mesh) {
                const Vec3 c = transformPoint(pf->traceScene().worldToCamera(), p);
                lo = glm::min(lo, c);
                hi = glm::max(hi, c);
            }
        raster->render(g.view, std::max(1e-3f, 1.01f * std::max(std::abs(hi.z), std::abs(lo.z))), seen);
        result.gbufferSource = raster->name();
        shadeGBuffer(*pf, rasterFinder(*pf, g.view, vertices, seen), g, extras, !shadersImage);
    } else {
        result.gbufferSource = "rays";
        shadeGBuffer(*pf, rayFinder(*pf, g.view), g, extras, !shadersImage);
    }
    result.gbufferSeconds = since(t);

    std::unique_ptr<preview::Splatter> splatter = preview::makeSplatter(options.splatter);
    result.splatter = splatter->name();
    splatter->setGBuffer(g);
    if (options.fill) {
        preview::FillSettings fill;
        fill.detect = preview::splatSettingsFor(cs, 1.0f);
        fill.maxNewRecords = options.maxNewRecords;
        std::unique_ptr<preview::GlPlaneRenderer> gpu;
        if (options.planeSampling) {
            std::string why;
            gpu = preview::GlPlaneRenderer::create(options.planeResolution, &why);
            if (!gpu)
                diag.report(ErrorCode::System, Severity::Warning, SourceLoc{},
                            "--preview-sampler plane: no OpenGL context (" + why + "); tracing rays instead");
        }
        if (gpu) {
            gpu->setMesh(radianceMesh(*pf, vertices, diag), pf->background());
            const preview::PlaneSampling plane(options.planeResolution);
            fill.batch = 64;  // one read-back for many hemispheres
            result.fill = preview::fillCache(*splatter, g, cache, planeMaker(*gpu, plane, cache, extras), fill);
        } else {
            // Records of a batch of misses (the next in scan order, 8 pixels or more apart) on
            // both cores at once; each is its pixel's alone, so the cache is the same.
            fill.batch = options.batch;
            fill.spacingFromReach = true;
            const preview::RecordMaker one = rayTracedMaker(*pf, cache, extras, options.samples);
            result.fill = preview::fillCache(
                *splatter, g, cache,
                preview::BatchRecordMaker(
                    [&one](const preview::GBuffer& gb, const std::vector<glm::ivec2>& pixels) {
                        std::vector<icache::Record> out(pixels.size());
                        tbb::parallel_for(size_t(0), pixels.size(), [&](size_t k) {
                            out[k] = one(gb, pixels[k].x, pixels[k].y);
                        });
                        return out;
                    }),
                fill);
        }
    }
    // Step 5: every record at the final pass's accuracy (smoothing, §3.1.3), normalised.
    t = Clock::now();
    std::vector<preview::Vec4> sums;
    splatter->clear();
    splatter->splat(cache, 0, cache.size(), preview::splatSettingsFor(cs, pf->smoothing()));
    splatter->read(sums);
    result.finalSplatSeconds = since(t);
    result.image = preview::compose(g, sums);
    result.records = cache.size();
    // The scene's own shaders at the visible points, reading the preview's records where the
    // final frame reads its own: what the shader writer wrote, not a matte stand-in.
    icache::Cache* frameCache = pf->irradianceCache();
    if (shadersImage) {
        t = Clock::now();
        for (size_t k = frameCache->size(); k < cache.size(); ++k)
            frameCache->add(cache.record(uint32_t(k)));
        const int w = g.view.width;
        tbb::parallel_for(
            tbb::blocked_range<int>(0, g.view.height), [&](const tbb::blocked_range<int>& rows) {
                std::vector<raytrace::SurfacePoint> hits;
                std::vector<ShadeVec> I, Ci;
                std::vector<size_t> where;
                for (int y = rows.begin(); y < rows.end(); ++y) {
                    hits.clear();
                    I.clear();
                    where.clear();
                    for (int x = 0; x < w; ++x) {
                        const size_t i = size_t(y) * size_t(w) + size_t(x);
                        if (!g.valid[i]) continue;
                        hits.push_back(extras.hit[i]);
                        I.push_back(extras.I[i]);
                        where.push_back(i);
                    }
                    if (hits.empty()) continue;
                    Ci.assign(hits.size(), ShadeVec(0.0f));
                    pf->hitShader().shadeHits(hits.data(), I.data(), hits.size(), 0, Ci.data());
                    for (size_t k = 0; k < hits.size(); ++k)
                        result.image.radiance[where[k]] = Ci[k];
                }
            });
        result.shaded = true;
        std::vector<uint8_t> seen = g.valid;
        result.edgePixels = shadeEdges(*pf, g, options.edgeSamples, result.image.radiance, seen);
        // One sample per pixel centre, reconstructed by the frame's own pixel filter over its
        // neighbours' samples (what is not seen counts as black, as in the final's pixels):
        // the final's filtered edges, not point-sampled stairs.
        if (options.filterPixels) filterImage(result.image.radiance, seen, g, frame.options);
        result.shadeSeconds = since(t);
    }
    result.totalSeconds = since(start);
    if (Stats* st = settings.stats) {
        st->add("preview.records", int64_t(result.records));
        st->add("preview.loaded_records", int64_t(result.loadedRecords));
        st->add("preview.records_made", int64_t(result.fill.created));
        st->add("preview.uncovered_pixels", int64_t(result.image.uncovered));
        st->add("preview.edge_pixels", int64_t(result.edgePixels));
        st->add("time.preview_gbuffer_s", result.gbufferSeconds);
        st->add("time.preview_records_s", result.fill.createSeconds);
        st->add("time.preview_splat_s", result.fill.splatSeconds + result.finalSplatSeconds);
        st->add("time.preview_shade_s", result.shadeSeconds);
        st->add("time.preview_total_s", result.totalSeconds);
        pf->traceScene().report(*st);
    }
    return result;
}

bool writePreview(const PreviewResult& result, const FrameScene& frame, const std::string& path,
                  std::string& error) {
    const preview::GBuffer& g = result.gbuffer;
    const int w = g.view.width, h = g.view.height;
    const bool png = path.size() > 4 && path.compare(path.size() - 4, 4, ".png") == 0;
    std::vector<std::string> names = {"R", "G", "B", "A", "Z", "irradiance.R", "irradiance.G", "irradiance.B"};
    FrameBuffer fb(w, h, names);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t i = size_t(y) * size_t(w) + size_t(x);
            float* p = fb.pixel(x, y);
            const Vec3 L = result.image.radiance[i], E = result.image.irradiance[i];
            const Vec3 camera = transformPoint(g.view.worldToCamera, g.P[i]);
            p[0] = L.x;
            p[1] = L.y;
            p[2] = L.z;
            p[3] = g.valid[i] ? 1.0f : 0.0f;
            p[4] = g.valid[i] ? camera.z : std::numeric_limits<float>::max();
            p[5] = E.x;
            p[6] = E.y;
            p[7] = E.z;
        }
    OutputPlan plan;
    plan.display.name = path;
    plan.display.type = png ? "png" : "openexr";
    plan.display.mode = "rgba";
    const int channels = png ? 3 : 8;
    for (int c = 0; c < channels; ++c) {
        plan.source.push_back(c);
        plan.names.push_back(names[size_t(c)]);
        plan.isColor.push_back(c < 3 || c >= 5);
    }
    ImageMetadata meta;
    meta.frame = frame.frameNumber;
    meta.worldToCamera = g.view.worldToCamera;
    meta.cropX1 = w;
    meta.cropY1 = h;
    meta.renderSeconds = result.totalSeconds;
    return writeOutput(plan, fb, frame.options, meta, error);
}

}  // namespace reyes
