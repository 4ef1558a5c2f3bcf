// Hemisphere estimates against environments whose irradiance is known in closed form.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "icache/hemisphere.h"

using namespace icache;

namespace {

constexpr float kPi = 3.14159265358979f;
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
