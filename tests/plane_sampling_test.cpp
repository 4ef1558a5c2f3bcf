// GPU hemisphere sampling (book §5.3) against ray-traced hemisphere sampling of the same
// radiance field: a Cornell-style box whose vertices carry their outgoing radiance, traced
// with Embree (4096 stratified cosine rays per point) and rasterised on 64 x 64 planes.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "icache/hemisphere.h"
#include "preview/plane_sampler.h"
#include "raytrace/scene.h"

using preview::Vec3;
using preview::Vec4;

namespace {

struct Surface {
    Vec3 origin, u, v, normal;  // the quad origin + s u + t v, s, t in [0, 1]
    Vec3 albedo;
};

// The box (open at z = -1, towards the camera side) and a block inside it.
std::vector<Surface> boxSurfaces() {
    std::vector<Surface> s;
    const Vec3 white(0.75f), red(0.63f, 0.06f, 0.05f), green(0.14f, 0.45f, 0.09f);
    s.push_back({Vec3(-1, -1, -1), Vec3(2, 0, 0), Vec3(0, 0, 2), Vec3(0, 1, 0), white});   // floor
    s.push_back({Vec3(-1, 1, -1), Vec3(2, 0, 0), Vec3(0, 0, 2), Vec3(0, -1, 0), white});   // ceiling
    s.push_back({Vec3(-1, -1, 1), Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(0, 0, -1), white});   // back
    s.push_back({Vec3(-1, -1, -1), Vec3(0, 0, 2), Vec3(0, 2, 0), Vec3(1, 0, 0), red});     // left
    s.push_back({Vec3(1, -1, -1), Vec3(0, 0, 2), Vec3(0, 2, 0), Vec3(-1, 0, 0), green});   // right
    // A block: its top and four sides, facing out.
    const Vec3 lo(-0.6f, -1.0f, -0.1f), hi(-0.1f, -0.2f, 0.4f), d = hi - lo;
    s.push_back({Vec3(lo.x, hi.y, lo.z), Vec3(d.x, 0, 0), Vec3(0, 0, d.z), Vec3(0, 1, 0), white});
    s.push_back({lo, Vec3(d.x, 0, 0), Vec3(0, d.y, 0), Vec3(0, 0, -1), white});
    s.push_back({Vec3(lo.x, lo.y, hi.z), Vec3(d.x, 0, 0), Vec3(0, d.y, 0), Vec3(0, 0, 1), white});
    s.push_back({lo, Vec3(0, 0, d.z), Vec3(0, d.y, 0), Vec3(-1, 0, 0), white});
    s.push_back({Vec3(hi.x, lo.y, lo.z), Vec3(0, 0, d.z), Vec3(0, d.y, 0), Vec3(1, 0, 0), white});
    return s;
}

// Outgoing radiance of a vertex: albedo / pi x point-light irradiance (no shadows: the field
// is just something smooth and bright enough to sample).
Vec3 radianceAt(const Surface& s, const Vec3& p) {
    const Vec3 light(0.2f, 0.7f, 0.0f);
    const Vec3 d = light - p;
    const float r2 = glm::dot(d, d);
    const float cosine = std::max(0.0f, glm::dot(s.normal, d) / std::sqrt(r2));
    return s.albedo * (2.0f * cosine / r2);
}

preview::RadianceMesh radianceMesh(int cells) {
    preview::RadianceMesh m;
    for (const Surface& s : boxSurfaces()) {
        const uint32_t base = uint32_t(m.P.size());
        for (int b = 0; b <= cells; ++b)
            for (int a = 0; a <= cells; ++a) {
                const Vec3 p = s.origin + s.u * (float(a) / cells) + s.v * (float(b) / cells);
                m.P.push_back(p);
                m.L.push_back(radianceAt(s, p));
            }
        for (int b = 0; b < cells; ++b)
            for (int a = 0; a < cells; ++a) {
                const uint32_t i = base + uint32_t(b * (cells + 1) + a);
                m.triangles.insert(m.triangles.end(), {i, i + 1, i + uint32_t(cells) + 2, i, i + uint32_t(cells) + 2,
                                                       i + uint32_t(cells) + 1});
            }
    }
    return m;
}

// Points on the box's inner surfaces (not on the block's, nor within 0.05 of an edge).
void recordPoints(int count, std::vector<Vec3>& P, std::vector<Vec3>& N) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.025f, 0.975f);
    const auto surfaces = boxSurfaces();
    const Vec3 lo(-0.65f, -1.0f, -0.15f), hi(-0.05f, -0.15f, 0.45f);
    while (int(P.size()) < count) {
        const Surface& s = surfaces[rng() % 5];
        const Vec3 p = s.origin + s.u * u(rng) + s.v * u(rng);
        if (glm::all(glm::greaterThan(p, lo)) && glm::all(glm::lessThan(p, hi))) continue;  // under the block
        P.push_back(p);
        N.push_back(s.normal);
    }
}

}  // namespace

TEST_CASE("the sampling plane with stretched borders covers the hemisphere", "[preview][plane]") {
    for (int n : {16, 64}) {
        preview::PlaneSampling s(n);
        // The cosine-weighted solid angle of the hemisphere is pi.
        CHECK(s.totalWeight() == Approx(M_PI).epsilon(1e-3));
        // A uniform environment of radiance L (every pixel a miss): E = pi L, no gradients.
        std::vector<Vec4> px(size_t(n) * size_t(n), Vec4(0.5f, 1.0f, 2.0f, 0.0f));
        const icache::Frame f = icache::Frame::around(glm::normalize(Vec3(0.3f, 1.0f, -0.2f)));
        const icache::HemisphereEstimate e = s.estimate(f, px.data());
        CHECK(e.E.x == Approx(0.5 * M_PI).epsilon(1e-3));
        CHECK(e.E.z == Approx(2.0 * M_PI).epsilon(1e-3));
        CHECK(glm::length(e.rotationGradient[2]) < 1e-3f);
        CHECK(glm::length(e.translationGradient[2]) == 0.0f);
        CHECK(std::isinf(e.harmonicDistance));
    }
}

TEST_CASE("GPU hemisphere sampling matches ray-traced sampling: RMS error over 1000 records below 8%",
          "[preview][plane][gl]") {
    const preview::RadianceMesh mesh = radianceMesh(24);
    std::string why;
    auto gpu = preview::GlPlaneRenderer::create(64, &why);
    INFO(why);
    REQUIRE(gpu);
    gpu->setMesh(mesh, Vec3(0.0f));
    std::vector<Vec3> P, N;
    recordPoints(1000, P, N);
    std::vector<Vec4> pixels;
    gpu->render(P, N, {1e-3f}, pixels);
    const preview::PlaneSampling plane(64);

    raytrace::Scene scene;
    raytrace::Mesh m;
    m.P.push_back(mesh.P);
    m.triangles = mesh.triangles;
    raytrace::MeshVar L{"L", 3, {}};
    for (const Vec3& l : mesh.L) L.values.insert(L.values.end(), {l.x, l.y, l.z});
    m.vars.push_back(L);
    scene.add(std::move(m));
    scene.commit();

    double sum2 = 0, sumDistance2 = 0;
    double rotationError = 0, rotationNorm = 0, translationError = 0, translationNorm = 0;
    int distances = 0;
    const icache::Stratification strata = icache::Stratification::forSamples(4096);
    std::vector<Vec3> dirs;
    std::vector<icache::RadianceSample> samples;
    for (size_t i = 0; i < P.size(); ++i) {
        const icache::Frame f = icache::Frame::around(N[i]);
        icache::hemisphereDirections(f, strata, uint32_t(i) * 7919u + 1u, dirs);
        samples.assign(dirs.size(), icache::RadianceSample{});
        for (size_t k = 0; k < dirs.size(); ++k) {
            raytrace::Ray r;
            r.org = P[i];
            r.dir = dirs[k];
            r.offset = 1e-4f;
            r.normal = N[i];
            const raytrace::Hit h = scene.intersect(r);
            if (!h.valid()) {
                samples[k] = icache::RadianceSample{Vec3(0.0f), std::numeric_limits<float>::infinity()};
                continue;
            }
            float l[3];
            scene.interpolate(h, 0, l);
            samples[k] = icache::RadianceSample{Vec3(l[0], l[1], l[2]), h.t};
        }
        const icache::HemisphereEstimate ref = icache::estimate(f, strata, dirs, samples);
        const icache::HemisphereEstimate est = plane.estimate(f, &pixels[i * 64 * 64]);
        const double a = (ref.E.x + ref.E.y + ref.E.z) / 3, b = (est.E.x + est.E.y + est.E.z) / 3;
        REQUIRE(a > 0);
        for (int c = 0; c < 3; ++c) {
            rotationError += glm::dot(est.rotationGradient[c] - ref.rotationGradient[c],
                                      est.rotationGradient[c] - ref.rotationGradient[c]);
            rotationNorm += glm::dot(ref.rotationGradient[c], ref.rotationGradient[c]);
            translationError += glm::dot(est.translationGradient[c] - ref.translationGradient[c],
                                         est.translationGradient[c] - ref.translationGradient[c]);
            translationNorm += glm::dot(ref.translationGradient[c], ref.translationGradient[c]);
        }
        sum2 += (b - a) * (b - a) / (a * a);
        if (std::isfinite(ref.harmonicDistance) && std::isfinite(est.harmonicDistance)) {
            const double d = (est.harmonicDistance - ref.harmonicDistance) / ref.harmonicDistance;
            sumDistance2 += d * d;
            ++distances;
        }
    }
    const double rms = std::sqrt(sum2 / double(P.size()));
    const double rmsDistance = std::sqrt(sumDistance2 / std::max(1, distances));
    WARN("plane sampling (64 x 64, border stretching) vs 4096 traced rays: irradiance RMS "
         << 100 * rms << "%, harmonic distance RMS " << 100 * rmsDistance << "% over " << P.size()
         << " records; gradients: rotation " << 100 * std::sqrt(rotationError / rotationNorm)
         << "%, translation " << 100 * std::sqrt(translationError / translationNorm) << "% (relative RMS)");
    CHECK(rms < 0.08);
    CHECK(rmsDistance < 0.15);
    // The gradients lean on the grazing directions the plane does not see (the stretched
    // borders stand in for them): measured 42% (rotation) and 85% (translation, whose
    // traced reference is itself noisy at 4096 rays). Guards against regressions only.
    CHECK(std::sqrt(rotationError / rotationNorm) < 0.6);
    CHECK(std::sqrt(translationError / translationNorm) < 1.0);
}
