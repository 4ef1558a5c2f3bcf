#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "preview/preview.h"

using namespace preview;

namespace {

// A room corner seen from inside: floor y = -1, back wall z = 6, left wall x = -2, as the
// points through pixel centres (the G-buffer a renderer would give).
GBuffer roomCorner(int w, int h) {
    View v;
    v.width = w;
    v.height = h;
    v.focal = 1.0f / std::tan(0.5f * 1.0f);
    const float aspect = float(w) / float(h);
    v.screen[0] = -aspect;
    v.screen[1] = aspect;
    GBuffer g;
    g.resize(v);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            Vec3 o, d;
            v.rasterRay(x + 0.5f, y + 0.5f, o, d);
            float best = 1e30f;
            Vec3 n(0.0f);
            auto plane = [&](int axis, float at, const Vec3& normal) {
                if (std::abs(d[axis]) < 1e-6f) return;
                float t = (at - o[axis]) / d[axis];
                if (t > 0 && t < best) {
                    best = t;
                    n = normal;
                }
            };
            plane(1, -1.0f, Vec3(0, 1, 0));
            plane(2, 6.0f, Vec3(0, 0, -1));
            plane(0, -2.0f, Vec3(1, 0, 0));
            const size_t i = size_t(y) * w + x;
            if (best > 1e29f || y < h / 10) continue;  // a strip of sky
            g.P[i] = o + best * d;
            g.N[i] = n;
            g.albedo[i] = Vec3(0.5f);
            g.direct[i] = Vec3(0.1f);
            g.valid[i] = 1;
        }
    return g;
}

// Records at random visible points, with random irradiance, gradients and radii.
void randomRecords(const GBuffer& g, icache::Cache& cache, int count, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    while (int(cache.size()) < count) {
        size_t i = size_t(u(rng) * float(g.size())) % g.size();
        if (!g.valid[i]) continue;
        icache::Record r;
        r.P = g.P[i];
        r.N = g.N[i];
        r.E = Vec3(0.2f + u(rng), 0.2f + u(rng), 0.2f + u(rng));
        for (int c = 0; c < 3; ++c) {
            r.rotationGradient[c] = 0.3f * Vec3(u(rng) - 0.5f, u(rng) - 0.5f, u(rng) - 0.5f);
            r.translationGradient[c] = 0.1f * Vec3(u(rng) - 0.5f, u(rng) - 0.5f, u(rng) - 0.5f);
        }
        const float R = 0.5f + 3.0f * u(rng);
        r.R.store(R);
        r.Roriginal.store(R);
        r.Rmin = 0;
        r.Rmax = 1e6f;
        cache.insert(r);
    }
}

icache::Settings unclamped(icache::Weighting w, float accuracy) {
    icache::Settings s;
    s.weighting = w;
    s.accuracy = accuracy;
    s.neighbourClamping = false;
    return s;
}

}  // namespace

TEST_CASE("an OpenGL context is made headless (llvmpipe here, a GPU's EGL elsewhere)", "[preview][gl]") {
    std::string why;
    auto gl = makeGlSplatter(&why);
    INFO(why);
    REQUIRE(gl);
    WARN(gl->name());
    CHECK(gl->name().rfind("OpenGL: ", 0) == 0);
}

TEST_CASE("GL and CPU splatters agree per pixel on the same records and G-buffer", "[preview][gl]") {
    const GBuffer g = roomCorner(192, 144);
    std::string why;
    auto gl = makeGlSplatter(&why);
    INFO(why);
    REQUIRE(gl);
    auto cpu = makeCpuSplatter();
    for (auto weighting : {icache::Weighting::Ward, icache::Weighting::Tabellion}) {
        const float accuracy = weighting == icache::Weighting::Ward ? 0.3f : 1.0f;
        icache::Cache cache(unclamped(weighting, accuracy));
        randomRecords(g, cache, 600, 7);
        const SplatSettings s = splatSettingsFor(cache.settings(), 1.5f);
        std::vector<Vec4> a, b;
        gl->setGBuffer(g);
        cpu->setGBuffer(g);
        gl->clear();
        cpu->clear();
        // In two batches: the buffer accumulates across calls.
        gl->splat(cache, 0, 250, s);
        gl->splat(cache, 250, cache.size() - 250, s);
        cpu->splat(cache, 0, cache.size(), s);
        gl->read(a);
        cpu->read(b);
        REQUIRE(a.size() == g.size());
        REQUIRE(b.size() == g.size());
        size_t covered = 0, coverageDiffers = 0, worse = 0;
        double worst = 0;
        for (size_t i = 0; i < g.size(); ++i) {
            if ((a[i].w > 0) != (b[i].w > 0)) {
                ++coverageDiffers;
                continue;
            }
            if (!(b[i].w > 0)) continue;
            ++covered;
            const Vec3 ea = Vec3(a[i]) / a[i].w, eb = Vec3(b[i]) / b[i].w;
            for (int c = 0; c < 3; ++c) {
                const double rel = std::abs(ea[c] - eb[c]) / std::max(1e-6f, std::abs(eb[c]));
                worst = std::max(worst, rel);
                if (rel > 1e-3) ++worse;
            }
        }
        INFO("covered " << covered << ", worst relative difference " << worst);
        CHECK(covered > g.size() / 2);
        CHECK(coverageDiffers == 0);
        CHECK(worse == 0);
    }
}

TEST_CASE("the CPU splat of a cache is its octree queries, pixel by pixel", "[preview]") {
    const GBuffer g = roomCorner(96, 72);
    for (auto weighting : {icache::Weighting::Ward, icache::Weighting::Tabellion}) {
        icache::Cache cache(unclamped(weighting, weighting == icache::Weighting::Ward ? 0.25f : 1.2f));
        randomRecords(g, cache, 300, 3);
        auto cpu = makeCpuSplatter();
        cpu->setGBuffer(g);
        cpu->splat(cache, 0, cache.size(), splatSettingsFor(cache.settings(), 1.5f));
        std::vector<Vec4> sums;
        cpu->read(sums);
        size_t compared = 0, differ = 0;
        for (size_t i = 0; i < g.size(); ++i) {
            if (!g.valid[i]) continue;
            icache::Interpolated q;
            const bool found = cache.query(g.P[i], g.N[i], q, 1.5f);
            if (found != (sums[i].w > 0)) {
                ++differ;
                continue;
            }
            if (!found) continue;
            ++compared;
            const Vec3 e = Vec3(sums[i]) / sums[i].w;
            if (glm::length(e - q.E) > 1e-4f * glm::length(q.E)) ++differ;
            if (std::abs(sums[i].w - q.weightSum) > 1e-4f * q.weightSum) ++differ;
        }
        CHECK(compared > 1000);
        CHECK(differ == 0);
    }
}

namespace {
// A record maker with a smooth irradiance field: E from the position, R growing away from
// the corner's edges, through the cache's R_i limits.
RecordMaker fieldMaker(icache::Cache& cache, int* calls) {
    return [&cache, calls](const GBuffer& g, int x, int y) {
        ++*calls;
        const size_t i = size_t(y) * g.view.width + x;
        icache::HemisphereEstimate e;
        const Vec3 p = g.P[i];
        e.E = Vec3(1.0f + 0.1f * p.x, 1.0f, 1.0f + 0.05f * p.z);
        e.harmonicDistance = 1.0f + 0.2f * std::abs(p.x);
        e.minimumDistance = e.harmonicDistance;
        const float z = Vec3(g.view.worldToCamera * glm::vec4(p, 1.0f)).z;
        return cache.fromEstimate(p, g.N[i], e, g.view.pixelSize(z));
    };
}
}  // namespace

TEST_CASE("cache-miss detection leaves no pixel without weight; re-splatting needs no records", "[preview][gl]") {
    const GBuffer g = roomCorner(128, 96);
    icache::Settings settings;
    settings.accuracy = 0.3f;
    settings.minPixels = 2;
    settings.maxPixels = 30;
    icache::Cache cache(settings);
    int calls = 0;
    auto splatter = makeSplatter(SplatterChoice::OpenGL);
    splatter->setGBuffer(g);
    FillSettings fill;
    fill.detect = splatSettingsFor(settings, 1.0f);
    const FillReport report = fillCache(*splatter, g, cache, fieldMaker(cache, &calls), fill);
    INFO(splatter->name() << ": " << report.created << " records in " << report.rounds << " rounds");
    CHECK(report.created == cache.size());
    CHECK(int(report.created) == calls);
    CHECK(report.uncovered == 0);
    CHECK(report.created > 20);
    CHECK(report.created < g.size() / 20);  // sparse: records reach many pixels each

    // The final image at the smoothed accuracy covers everything, and so does a re-splat at a
    // new, wider accuracy, from the same records (Fig. 5.12): no record is made.
    std::vector<Vec4> sums;
    for (float smoothing : {1.5f, 3.0f}) {
        splatter->clear();
        splatter->splat(cache, 0, cache.size(), splatSettingsFor(settings, smoothing));
        splatter->read(sums);
        Composite c = compose(g, sums);
        CHECK(c.uncovered == 0);
        // The smooth field comes back within the error of its linear extrapolation.
        double err = 0;
        size_t n = 0;
        for (size_t i = 0; i < g.size(); ++i)
            if (g.valid[i]) {
                err += std::abs(c.irradiance[i].x - (1.0f + 0.1f * g.P[i].x));
                ++n;
            }
        CHECK(err / double(n) < 0.02);
    }
    CHECK(int(cache.size()) == calls);

    // A narrower accuracy leaves holes, which a second fill closes with new records.
    icache::Settings tighter = settings;
    tighter.accuracy = 0.15f;
    splatter->clear();
    splatter->splat(cache, 0, cache.size(), splatSettingsFor(tighter, 1.0f));
    splatter->read(sums);
    CHECK(compose(g, sums).uncovered > 0);
}

TEST_CASE("progressive filling makes at most K records per call (book §5.5.2)", "[preview]") {
    const GBuffer g = roomCorner(128, 96);
    icache::Settings settings;
    settings.accuracy = 0.3f;
    icache::Cache cache(settings);
    int calls = 0;
    auto splatter = makeCpuSplatter();
    splatter->setGBuffer(g);
    FillSettings fill;
    fill.detect = splatSettingsFor(settings, 1.0f);
    fill.maxNewRecords = 10;
    size_t frames = 0;
    FillReport r;
    do {
        r = fillCache(*splatter, g, cache, fieldMaker(cache, &calls), fill);
        CHECK(r.created <= 10);
        ++frames;
    } while (r.uncovered > 0 && frames < 1000);
    CHECK(r.uncovered == 0);
    CHECK(frames > 2);
    CHECK(int(cache.size()) == calls);
}

TEST_CASE("batched cache-miss detection covers every pixel, deterministically", "[preview]") {
    const GBuffer g = roomCorner(128, 96);
    icache::Settings settings;
    settings.accuracy = 0.3f;
    size_t single = 0;
    {
        icache::Cache cache(settings);
        int calls = 0;
        auto splatter = makeCpuSplatter();
        splatter->setGBuffer(g);
        FillSettings fill;
        fill.detect = splatSettingsFor(settings, 1.0f);
        single = fillCache(*splatter, g, cache, fieldMaker(cache, &calls), fill).created;
    }
    std::vector<size_t> counts;
    for (int run = 0; run < 2; ++run) {
        icache::Cache cache(settings);
        int calls = 0;
        RecordMaker one = fieldMaker(cache, &calls);
        size_t batches = 0;
        BatchRecordMaker many = [&](const GBuffer& gb, const std::vector<glm::ivec2>& pixels) {
            ++batches;
            std::vector<icache::Record> out;
            for (const glm::ivec2& p : pixels) out.push_back(one(gb, p.x, p.y));
            return out;
        };
        auto splatter = makeCpuSplatter();
        splatter->setGBuffer(g);
        FillSettings fill;
        fill.detect = splatSettingsFor(settings, 1.0f);
        fill.batch = 16;
        const FillReport r = fillCache(*splatter, g, cache, many, fill);
        CHECK(r.uncovered == 0);
        CHECK(r.created == cache.size());
        CHECK(size_t(calls) == r.created + r.discarded);
        CHECK(batches * 4 < size_t(calls));  // records really were made together
        counts.push_back(r.created);
    }
    CHECK(counts[0] == counts[1]);
    CHECK(double(counts[0]) < 1.3 * double(single));
    CHECK(double(counts[0]) > 0.7 * double(single));
}
