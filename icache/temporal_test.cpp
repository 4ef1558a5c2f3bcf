// Temporal caching (book chapter 6) against hemispheres whose radiance changes with the frame
// in closed form: the weighting (eq. 6.2-6.5), the temporal gradients (eq. 6.6-6.7) and the
// contribution formula of §6.3 through the cache.
#include "icache/temporal.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "icache/cache.h"
#include "util/constants.h"

using namespace icache;
using reyes::kPi;

namespace {

TemporalSettings temporal(float accuracy, int maxLifespan = 20,
                          TemporalGradients g = TemporalGradients::Extrapolated) {
    TemporalSettings s;
    s.accuracy = accuracy;
    s.maxLifespan = maxLifespan;
    s.gradients = g;
    return s;
}

Record bornAt(float frame, float tau) {
    Record r;
    r.time = frame;
    r.tau = tau;
    r.E = Color(1.0f);
    r.R = 1.0f;
    return r;
}

// A sky of radiance `L` (uniform, every ray escapes): E = pi L, no gradients.
HemisphereSampler sky(Color L) {
    return [L](const Vec3&, const Vec3&, const std::vector<Vec3>& directions,
               std::vector<RadianceSample>& samples) {
        for (size_t i = 0; i < directions.size(); ++i)
            samples[i] = RadianceSample{L, std::numeric_limits<float>::infinity()};
    };
}

}  // namespace

TEST_CASE("the temporal ratio is the channel that changes most", "[icache][temporal]") {
    CHECK(temporalRatio(Color(1, 1, 1), Color(1.1f, 1, 1)) == Approx(1.1f));
    CHECK(temporalRatio(Color(2, 1, 4), Color(2, 0.5f, 5)) == Approx(0.5f));  // |0.5-1| > |1.25-1|
    CHECK(temporalRatio(Color(0), Color(0)) == 1.0f);
    CHECK(temporalRatio(Color(1, 0, 1), Color(1, 0.2f, 1)) == kUnboundedRatio);
}

TEST_CASE("a record lives while |tau - 1| (t - t_i) <= a^t, and less than the maximum",
          "[icache][temporal]") {
    // eq. 6.4 with a^t = 0.05 and tau = 1.02: ages 0, 1 and 2 (0.04 <= 0.05), not 3 (0.06).
    const TemporalSettings s = temporal(0.05f, 20);
    const Record r = bornAt(10, 1.02f);
    CHECK_FALSE(temporallyValid(r, 9, s));  // never before its birth
    CHECK(temporallyValid(r, 10, s));
    CHECK(temporallyValid(r, 12, s));
    CHECK_FALSE(temporallyValid(r, 13, s));
    CHECK(lifespan(r, s) == 3);
    // A fall in irradiance counts as a rise does.
    CHECK(lifespan(bornAt(0, 0.98f), s) == 3);
    // eq. 6.5: a static record (tau = 1) lives delta t_max frames, ages 0 .. 19.
    const Record still = bornAt(0, 1.0f);
    CHECK(temporallyValid(still, 19, s));
    CHECK_FALSE(temporallyValid(still, 20, s));
    CHECK(lifespan(still, s) == 20);
    // One that changes without bound is used in its own frame only.
    CHECK(lifespan(bornAt(0, kUnboundedRatio), s) == 1);
}

TEST_CASE("extrapolated temporal gradients follow a sky that brightens frame by frame",
          "[icache][temporal]") {
    // The sky's radiance at frame t is 0.3 (1 + 0.01 t): linear in t, so eq. 6.6's difference
    // of two frames is its exact derivative and §6.3 gives every later frame exactly.
    auto skyAt = [](float t) { return Color(0.3f * (1 + 0.01f * t)); };
    Settings settings;
    settings.temporal = temporal(0.05f, 20, TemporalGradients::Extrapolated);
    settings.worldMaxSpacing = 10.0f;
    Cache cache(settings);
    const HemisphereSampler now = sky(skyAt(4)), next = sky(skyAt(5));
    Record r = cache.make(Vec3(0), Vec3(0, 0, 1), 0, now, 7, 4, 64, &next);
    CHECK(r.time == 4);
    CHECK(r.E.x == Approx(kPi * 0.3f * 1.04f).epsilon(1e-4));
    CHECK(r.tau == Approx(1.05f / 1.04f).epsilon(1e-4));
    CHECK(r.temporalE.x == Approx(kPi * 0.3f * 0.01f).epsilon(1e-3));
    // |tau - 1| = 0.0096 a frame: ages 0 .. 5 (0.048), not 6 (0.058).
    CHECK(lifespan(r, settings.temporal) == 6);
    cache.insert(r);
    for (int frame = 4; frame <= 12; ++frame) {
        cache.setFrame(float(frame));
        Interpolated out;
        const bool found = cache.query(Vec3(0.01f, 0, 0), Vec3(0, 0, 1), out);
        INFO("frame " << frame);
        CHECK(found == (frame <= 9));
        if (found) CHECK(out.E.x == Approx(kPi * skyAt(float(frame)).x).epsilon(1e-4));
    }
    // The expiry a shot's record pass replaces: valid at 9, not at 10.
    CHECK(cache.expiring(10).size() == 1);
    CHECK(cache.expiring(9).empty());
    CHECK(cache.expiring(11).empty());
}

TEST_CASE("interpolated temporal gradients run to the record that replaces it",
          "[icache][temporal]") {
    // Record i at frame 0 with E = pi 0.3, its replacement l at frame 4 with E = pi 0.5:
    // eq. 6.7 makes frames 1-3 the straight line between them.
    Settings settings;
    settings.temporal = temporal(0.5f, 4, TemporalGradients::Interpolated);
    settings.worldMaxSpacing = 10.0f;
    Cache cache(settings);
    const uint32_t id =
        cache.insert(cache.make(Vec3(0), Vec3(0, 0, 1), 0, sky(Color(0.3f)), 1, 0, 64));
    const Record l = cache.make(Vec3(0), Vec3(0, 0, 1), 0, sky(Color(0.5f)), 2, 4, 64);
    CHECK(cache.expiring(4) == std::vector<uint32_t>{id});
    cache.interpolateTowards(id, l);
    CHECK(cache.record(id).temporalE.x == Approx(kPi * 0.2f / 4).epsilon(1e-4));
    for (int frame = 0; frame < 4; ++frame) {
        cache.setFrame(float(frame));
        Interpolated out;
        REQUIRE(cache.query(Vec3(0), Vec3(0, 0, 1), out));
        CHECK(out.E.x == Approx(kPi * (0.3f + 0.05f * float(frame))).epsilon(1e-4));
    }
    // "none": tau is still measured, but E stays as made.
    Settings none = settings;
    none.temporal.gradients = TemporalGradients::None;
    Cache plain(none);
    const HemisphereSampler later = sky(Color(0.31f));
    const Record flat = plain.make(Vec3(0), Vec3(0, 0, 1), 0, sky(Color(0.3f)), 1, 0, 64, &later);
    CHECK(flat.tau == Approx(0.31f / 0.3f).epsilon(1e-4));
    CHECK(flat.temporalE == Color(0.0f));
}

TEST_CASE("temporal gradients of the gradients carry them along (§6.3)", "[icache][temporal]") {
    // A record whose translation gradient grows by g per frame: at age 2 the irradiance a unit
    // offset away is E + (grad + 2 g) . offset.
    Record r = bornAt(3, 1.0f);
    r.P = Vec3(0);
    r.N = Vec3(0, 0, 1);
    r.E = Color(1.0f);
    r.temporalE = Color(0.1f);
    for (int c = 0; c < 3; ++c) {
        r.translationGradient[c] = Vec3(0.2f, 0, 0);
        r.temporalTranslationGradient[c] = Vec3(0.05f, 0, 0);
        r.rotationGradient[c] = Vec3(0, 0.3f, 0);
        r.temporalRotationGradient[c] = Vec3(0, -0.1f, 0);
    }
    // n tilted about y: n_i x n has a y component sin(theta).
    const float theta = 0.1f;
    const Vec3 n(std::sin(theta), 0, std::cos(theta));
    const Color e = extrapolateInTime(r, Vec3(1, 0, 0), n, 5);
    const float want =
        1.0f + 0.1f * 2 + (0.2f + 0.05f * 2) * 1.0f + std::sin(theta) * (0.3f - 0.1f * 2);
    CHECK(e.x == Approx(want).epsilon(1e-5));
}

TEST_CASE("cache files keep a record's birth frame, ratio and temporal gradients",
          "[icache][temporal][file]") {
    Settings settings;
    settings.temporal = temporal(0.05f);
    settings.worldMaxSpacing = 10.0f;
    Cache cache(settings);
    const HemisphereSampler next = sky(Color(0.33f));
    cache.insert(cache.make(Vec3(1, 2, 3), Vec3(0, 0, 1), 0, sky(Color(0.3f)), 5, 7, 64, &next));
    const std::string path =
        (std::filesystem::temp_directory_path() / "icache_temporal_test.cache").string();
    std::string error;
    REQUIRE(cache.save(path, &error));
    Cache back(settings);
    REQUIRE(back.load(path, &error));
    std::filesystem::remove(path);
    REQUIRE(back.size() == 1);
    const Record& a = cache.record(0);
    const Record& b = back.record(0);
    CHECK(b.time == 7);
    CHECK(b.tau == a.tau);
    CHECK(b.temporalE == a.temporalE);
    for (int c = 0; c < 3; ++c) {
        CHECK(b.temporalTranslationGradient[c] == a.temporalTranslationGradient[c]);
        CHECK(b.temporalRotationGradient[c] == a.temporalRotationGradient[c]);
    }
}
