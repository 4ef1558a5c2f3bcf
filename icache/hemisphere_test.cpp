// Hemisphere estimates against environments whose irradiance is known in closed form.
#include "icache/hemisphere.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "util/constants.h"

using namespace icache;
using reyes::kPi;

namespace {

const float kInf = std::numeric_limits<float>::infinity();

// Samples an environment f(origin, direction) -> (L, r) over one stratified hemisphere.
template <class F>
HemisphereEstimate sampleWith(const Vec3& origin, const Vec3& normal, int cells, F f,
                              uint32_t seed = 1) {
    Frame frame = Frame::around(normal);
    Stratification s = Stratification::forSamples(cells);
    std::vector<Vec3> dirs;
    hemisphereDirections(frame, s, seed, dirs);
    std::vector<RadianceSample> samples(dirs.size());
    for (size_t i = 0; i < dirs.size(); ++i) samples[i] = f(origin, dirs[i]);
    return estimate(frame, s, dirs, samples);
}

// A plane at height h above z = 0, glowing (L = 1) over x > 0 and black elsewhere.
RadianceSample halfLitPlane(const Vec3& o, const Vec3& d, float h = 1) {
    RadianceSample s;
    if (d.z <= 0) {
        s.r = kInf;
        return s;
    }
    float t = (h - o.z) / d.z;
    s.r = t;
    s.L = Color(o.x + t * d.x > 0 ? 1.0f : 0.0f);
    return s;
}

Vec3 rotate(const Vec3& v, const Vec3& axis, float angle) {
    Vec3 a = glm::normalize(axis);
    return v * std::cos(angle) + glm::cross(a, v) * std::sin(angle) +
           a * glm::dot(a, v) * (1 - std::cos(angle));
}

}  // namespace

TEST_CASE("stratification has N about pi M", "[icache][hemisphere]") {
    Stratification s = Stratification::forSamples(1000);
    CHECK(s.count() == Approx(1000).epsilon(0.05));
    CHECK(float(s.N) / float(s.M) == Approx(kPi).epsilon(0.1));
}

TEST_CASE("directions are cosine distributed, one per cell", "[icache][hemisphere]") {
    Frame f = Frame::around(glm::normalize(Vec3(0.3f, -0.5f, 0.8f)));
    Stratification s{16, 50};
    std::vector<Vec3> dirs;
    hemisphereDirections(f, s, 7, dirs);
    REQUIRE(dirs.size() == 800);
    double meanCos = 0;
    for (int j = 0; j < s.M; ++j)
        for (int k = 0; k < s.N; ++k) {
            const Vec3& d = dirs[size_t(j * s.N + k)];
            CHECK(glm::length(d) == Approx(1.0f).margin(1e-5));
            float c = glm::dot(d, f.n);
            // Row j: sin^2(theta) in [j/M, (j+1)/M).
            CHECK(1 - c * c >= float(j) / float(s.M) - 1e-5f);
            CHECK(1 - c * c <= float(j + 1) / float(s.M) + 1e-5f);
            meanCos += c;
        }
    CHECK(meanCos / 800 == Approx(2.0 / 3.0).epsilon(0.01));  // E[cos] under cos/pi
    std::vector<Vec3> again;
    hemisphereDirections(f, s, 7, again);
    CHECK(again == dirs);
}

TEST_CASE("a uniform sky gives pi and no gradients", "[icache][hemisphere]") {
    HemisphereEstimate e = sampleWith(Vec3(0.0f), Vec3(0, 0, 1), 500, [](const Vec3&, const Vec3&) {
        return RadianceSample{Color(1.0f), kInf};
    });
    CHECK(e.E.x == Approx(kPi).epsilon(1e-5));
    for (int c = 0; c < 3; ++c) {
        CHECK(glm::length(e.rotationGradient[c]) < 1e-4f);
        CHECK(glm::length(e.translationGradient[c]) < 1e-6f);
    }
    CHECK(std::isinf(e.harmonicDistance));
}

TEST_CASE("distances to a plane above: harmonic mean 1.5 h, minimum h", "[icache][hemisphere]") {
    const float h = 2.5f;
    HemisphereEstimate e = sampleWith(Vec3(0.0f), Vec3(0, 0, 1), 2000, [&](const Vec3& o, const Vec3& d) {
        return halfLitPlane(o, d, h);
    });
    // 1/r = cos(theta) / h, whose mean under the cosine distribution is 2 / (3 h).
    CHECK(e.harmonicDistance == Approx(1.5f * h).epsilon(0.01));
    CHECK(e.minimumDistance == Approx(h).epsilon(0.01));
}

TEST_CASE("the translation gradient of a half-lit plane matches its derivative", "[icache][hemisphere]") {
    // At x = d under the plane at height 1 lit over x > 0: E = pi/2 (1 + d / sqrt(d^2 + 1)),
    // dE/dx = pi/2 / (d^2 + 1)^1.5.
    for (float d : {0.3f, 0.5f, -0.8f}) {
        HemisphereEstimate e = sampleWith(Vec3(d, 0, 0), Vec3(0, 0, 1), 4096, [](const Vec3& o, const Vec3& dir) {
            return halfLitPlane(o, dir);
        });
        const float E = 0.5f * kPi * (1 + d / std::sqrt(d * d + 1));
        const float dEdx = 0.5f * kPi / std::pow(d * d + 1, 1.5f);
        INFO("d = " << d);
        CHECK(e.E.x == Approx(E).epsilon(0.01));
        CHECK(e.translationGradient[0].x == Approx(dEdx).epsilon(0.04));
        CHECK(std::fabs(e.translationGradient[0].y) < 0.03f * dEdx);
        CHECK(std::fabs(e.translationGradient[0].z) < 1e-5f);  // in the tangent plane
        // The light comes from +x: the dominant direction leans that way.
        CHECK(e.dominant[0].x > 0.2f);
    }
    // Right under the edge the azimuthal walls near the zenith make single estimates noisy:
    // their mean over independent hemispheres.
    double mean = 0;
    for (uint32_t seed = 1; seed <= 32; ++seed)
        mean += sampleWith(Vec3(0.0f), Vec3(0, 0, 1), 4096, [](const Vec3& o, const Vec3& dir) {
                    return halfLitPlane(o, dir);
                }, seed).translationGradient[0].x / 32;
    CHECK(mean == Approx(0.5 * kPi).epsilon(0.04));
}

TEST_CASE("the rotation gradient predicts the change of irradiance with the normal", "[icache][hemisphere]") {
    // A distant environment brighter towards +x: L = 1 + direction.x.
    auto sky = [](const Vec3&, const Vec3& d) { return RadianceSample{Color(1.0f + d.x, 1.0f, 1.0f), kInf}; };
    const Vec3 n = glm::normalize(Vec3(0.2f, 0.1f, 1.0f));
    HemisphereEstimate e = sampleWith(Vec3(0.0f), n, 4096, sky);
    // The exact irradiance for normal m: pi + (2 pi / 3) m.x.
    auto exact = [](const Vec3& m) { return kPi + 2 * kPi / 3 * m.x; };
    CHECK(e.E.x == Approx(exact(n)).epsilon(0.005));
    for (Vec3 axis : {Vec3(0, 1, 0), glm::normalize(glm::cross(n, Vec3(1, 0, 0))), glm::normalize(Vec3(1, 1, 0))}) {
        axis = glm::normalize(axis - glm::dot(axis, n) * n);  // rotations that tilt the normal
        const float delta = 1e-3f;
        float want = (exact(rotate(n, axis, delta)) - exact(rotate(n, axis, -delta))) / (2 * delta);
        float got = glm::dot(axis, e.rotationGradient[0]);
        INFO("axis " << axis.x << " " << axis.y << " " << axis.z);
        CHECK(got == Approx(want).margin(0.03f * 2 * kPi / 3));
    }
    CHECK(glm::length(e.rotationGradient[1]) < 0.02f);  // uniform channels: none
}

namespace {

// Irradiance at (P, n) from a uniformly emitting polygon wholly above P's tangent plane, in
// closed form (Lambert): E = L/2 sum over edges of the edge's angle seen from P times n . the
// unit normal of the plane through P and the edge.
double polygonIrradiance(const std::vector<glm::dvec3>& corners, const glm::dvec3& P, const glm::dvec3& n) {
    double sum = 0;
    for (size_t i = 0; i < corners.size(); ++i) {
        const glm::dvec3 a = glm::normalize(corners[i] - P), b = glm::normalize(corners[(i + 1) % corners.size()] - P);
        const glm::dvec3 c = glm::cross(a, b);
        sum += std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)) * glm::dot(n, glm::normalize(c));
    }
    return 0.5 * std::fabs(sum);
}

// The first positive hit of a ray with a convex planar quad (corners in order), else inf.
float quadHit(const Vec3& o, const Vec3& d, const Vec3 q[4]) {
    const Vec3 normal = glm::normalize(glm::cross(q[1] - q[0], q[2] - q[0]));
    const float denom = glm::dot(normal, d);
    if (std::fabs(denom) < 1e-12f) return kInf;
    const float t = glm::dot(normal, q[0] - o) / denom;
    if (!(t > 0)) return kInf;
    const Vec3 p = o + t * d;
    for (int i = 0; i < 4; ++i)
        if (glm::dot(glm::cross(q[(i + 1) % 4] - q[i], p - q[i]), normal) < 0) return kInf;
    return t;
}

glm::dvec3 rotated(const glm::dvec3& v, const glm::dvec3& axis, double angle) {
    const glm::dvec3 a = glm::normalize(axis);
    return v * std::cos(angle) + glm::cross(a, v) * std::sin(angle) + a * glm::dot(a, v) * (1 - std::cos(angle));
}

}  // namespace

TEST_CASE("gradients match central differences: a bright quad beside a floor", "[icache][hemisphere][gradients]") {
    // A wall quad at x = 1 (y in [-1, 1], z in [0.2, 1.5]) emits L = 1 towards the floor
    // points; elsewhere is dark. The closed-form irradiance differenced over 2e-3 is the truth
    // the estimates (eq. 2.4, 2.5; 4096 cells) must follow within 10% of the gradient's size.
    const Vec3 quad[4] = {Vec3(1, -1, 0.2f), Vec3(1, -1, 1.5f), Vec3(1, 1, 1.5f), Vec3(1, 1, 0.2f)};
    const std::vector<glm::dvec3> corners(quad, quad + 4);
    auto scene = [&](const Vec3& o, const Vec3& d) {
        const float t = quadHit(o, d, quad);
        return std::isinf(t) ? RadianceSample{Color(0.0f), kInf} : RadianceSample{Color(1.0f), t};
    };
    const double h = 1e-3;
    for (Vec3 P : {Vec3(0.0f), Vec3(-0.5f, 0.3f, 0), Vec3(0.4f, -0.6f, 0)}) {
        const glm::dvec3 Pd(P), n(0, 0, 1);
        const HemisphereEstimate e = sampleWith(P, Vec3(0, 0, 1), 4096, scene);
        INFO("P = " << P.x << " " << P.y);
        // The closed form is the irradiance: a fine hemisphere agrees, the record's is near.
        CHECK(sampleWith(P, Vec3(0, 0, 1), 1 << 20, scene).E.x == Approx(polygonIrradiance(corners, Pd, n)).epsilon(0.001));
        CHECK(e.E.x == Approx(polygonIrradiance(corners, Pd, n)).epsilon(0.02));
        // Translation: dE/dx, dE/dy.
        const glm::dvec2 want((polygonIrradiance(corners, Pd + glm::dvec3(h, 0, 0), n) -
                               polygonIrradiance(corners, Pd - glm::dvec3(h, 0, 0), n)) / (2 * h),
                              (polygonIrradiance(corners, Pd + glm::dvec3(0, h, 0), n) -
                               polygonIrradiance(corners, Pd - glm::dvec3(0, h, 0), n)) / (2 * h));
        const glm::dvec2 got(e.translationGradient[0].x, e.translationGradient[0].y);
        CHECK(glm::length(got - want) < 0.1 * glm::length(want));
        // Rotation: the change of E as the normal tilts about x and about y.
        const glm::dvec2 wantR((polygonIrradiance(corners, Pd, rotated(n, {1, 0, 0}, h)) -
                                polygonIrradiance(corners, Pd, rotated(n, {1, 0, 0}, -h))) / (2 * h),
                               (polygonIrradiance(corners, Pd, rotated(n, {0, 1, 0}, h)) -
                                polygonIrradiance(corners, Pd, rotated(n, {0, 1, 0}, -h))) / (2 * h));
        const glm::dvec2 gotR(e.rotationGradient[0].x, e.rotationGradient[0].y);
        CHECK(glm::length(gotR - wantR) < 0.1 * glm::length(wantR));
    }
}

TEST_CASE("gradients match central differences: inside a split sphere", "[icache][hemisphere][gradients]") {
    // Inside a sphere of radius 2 whose walls emit L = 1 where x > 0 and nothing elsewhere.
    // The truth: brute-force irradiance from 2^20 cells at points 0.05 apart (the same
    // directions at both, so their noise mostly cancels), for translation and rotation.
    auto scene = [](const Vec3& o, const Vec3& d) {
        const float b = glm::dot(o, d), c = glm::dot(o, o) - 4.0f;
        const float t = -b + std::sqrt(b * b - c);
        return RadianceSample{Color((o + t * d).x > 0 ? 1.0f : 0.0f), t};
    };
    auto brute = [&](const Vec3& P, const Vec3& n) { return double(sampleWith(P, n, 1 << 20, scene, 7).E.x); };
    const float h = 0.05f;
    const Vec3 P(0.2f, 0.3f, -0.4f);
    for (Vec3 n : {Vec3(0, 0, 1), glm::normalize(Vec3(0.3f, -0.2f, 1.0f)), Vec3(0, 1, 0)}) {
        const Frame f = Frame::around(n);
        const HemisphereEstimate e = sampleWith(P, n, 4096, scene);
        INFO("n = " << n.x << " " << n.y << " " << n.z);
        // Along the tangent plane's two axes.
        const glm::dvec2 want((brute(P + h * f.t, n) - brute(P - h * f.t, n)) / (2 * h),
                              (brute(P + h * f.b, n) - brute(P - h * f.b, n)) / (2 * h));
        const glm::dvec2 got(glm::dot(e.translationGradient[0], f.t), glm::dot(e.translationGradient[0], f.b));
        CHECK(glm::length(got - want) < 0.1 * glm::length(want));
        const float a = 0.05f;
        const glm::dvec2 wantR((brute(P, rotate(n, f.t, a)) - brute(P, rotate(n, f.t, -a))) / (2 * a),
                               (brute(P, rotate(n, f.b, a)) - brute(P, rotate(n, f.b, -a))) / (2 * a));
        const glm::dvec2 gotR(glm::dot(e.rotationGradient[0], f.t), glm::dot(e.rotationGradient[0], f.b));
        CHECK(glm::length(gotR - wantR) < 0.1 * glm::length(wantR));
    }
}

TEST_CASE("super-sampling a bright spot: unbiased, less noise, within its budget",
          "[icache][hemisphere][supersample]") {
    // A bright spot 40 degrees from the normal, 0.35 rad across (radiance 20), over a dim sky
    // (0.1): most of the irradiance comes through a few cells, the blotches' cause. Its
    // irradiance, integrated on a fine grid in the cells' own measure (cos theta d omega =
    // d(sin^2 theta) d phi / 2), against the mean and spread of 400 records' estimates.
    const Vec3 spot = glm::normalize(Vec3(std::sin(0.7f), 0.0f, std::cos(0.7f)));
    auto radiance = [&](const Vec3& d) {
        return glm::dot(d, spot) > std::cos(0.175f) ? 20.0f : 0.1f;
    };
    double exact = 0;
    const int G = 2000;
    for (int a = 0; a < G; ++a)
        for (int b = 0; b < G; ++b) {
            const double sin2 = (a + 0.5) / G, phi = 2 * kPi * (b + 0.5) / G;
            const double st = std::sqrt(sin2), ct = std::sqrt(1 - sin2);
            exact +=
                radiance(Vec3(float(st * std::cos(phi)), float(st * std::sin(phi)), float(ct)));
        }
    exact *= kPi / (double(G) * G);  // the integral of L cos theta d omega
    const Frame frame = Frame::around(Vec3(0, 0, 1));
    const Stratification s = Stratification::forSamples(256);
    auto statistics = [&](float fraction, double& mean, double& spread, double& extraRays) {
        SuperSampling options;
        options.fraction = fraction;
        double sum = 0, sum2 = 0, extra = 0;
        const int records = 400;
        for (int seed = 1; seed <= records; ++seed) {
            std::vector<Vec3> dirs;
            hemisphereDirections(frame, s, uint32_t(seed), dirs);
            std::vector<RadianceSample> samples(dirs.size());
            for (size_t i = 0; i < dirs.size(); ++i) samples[i] = {Color(radiance(dirs[i])), 1.0f};
            std::vector<uint32_t> cells;
            std::vector<Vec3> more;
            superSampleCells(frame, s, uint32_t(seed), samples, options, cells, more);
            REQUIRE(more.size() == 3 * cells.size());
            CHECK(cells.size() <= size_t(fraction * float(s.count())));
            std::vector<RadianceSample> moreSamples(more.size());
            for (size_t i = 0; i < more.size(); ++i) {
                // Each extra ray lies in its cell: the same row and column of eq. 2.3.
                const float sin2 = 1 - more[i].z * more[i].z;
                const int j = int(sin2 * float(s.M));
                CHECK(std::abs(j - int(cells[i / 3]) / s.N) <= 0);
                moreSamples[i] = {Color(radiance(more[i])), 1.0f};
            }
            foldSuperSamples(cells, moreSamples, samples);
            const double e = estimate(frame, s, dirs, samples).E.x;
            sum += e;
            sum2 += e * e;
            extra += double(more.size());
        }
        mean = sum / records;
        spread = std::sqrt(std::max(0.0, sum2 / records - mean * mean));
        extraRays = extra / records;
    };
    double plainMean, plainSpread, plainExtra, superMean, superSpread, superExtra;
    statistics(0.0f, plainMean, plainSpread, plainExtra);
    statistics(0.125f, superMean, superSpread, superExtra);
    INFO("exact " << exact << ", plain " << plainMean << " +- " << plainSpread << ", super "
                  << superMean << " +- " << superSpread << " with " << superExtra << " extra rays");
    CHECK(plainExtra == 0);
    CHECK(superExtra > 0);
    CHECK(superExtra <= 3 * 0.125 * s.count());
    // Unbiased: both means within three standard errors (of 400) of the exact value.
    CHECK(std::fabs(plainMean - exact) < 3 * plainSpread / 20);
    CHECK(std::fabs(superMean - exact) < 3 * superSpread / 20);
    // Less noise for at most 37.5% more rays: more than 1.6 times as many plain rays would
    // be needed for the same spread.
    CHECK(superSpread < 0.6 * plainSpread);
}

TEST_CASE("super-sampling leaves a smooth hemisphere alone", "[icache][hemisphere][supersample]") {
    const Frame frame = Frame::around(Vec3(0, 0, 1));
    const Stratification s = Stratification::forSamples(256);
    std::vector<Vec3> dirs;
    hemisphereDirections(frame, s, 3, dirs);
    std::vector<RadianceSample> samples(dirs.size());
    // A sky brightening smoothly towards the zenith: no neighbour differs by half the mean.
    for (size_t i = 0; i < dirs.size(); ++i) samples[i] = {Color(1.0f + 0.5f * dirs[i].z), kInf};
    std::vector<uint32_t> cells;
    std::vector<Vec3> more;
    superSampleCells(frame, s, 3, samples, SuperSampling{}, cells, more);
    CHECK(cells.empty());
    CHECK(more.empty());
}
