// The cache's weights, octree, heuristics and files, and interpolation against a scene whose
// irradiance is known in closed form.
#include "icache/cache.h"

#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <thread>

#include "icache/occlusion.h"
#include "util/constants.h"

using namespace icache;
using reyes::kPi;

namespace {

const float kInf = std::numeric_limits<float>::infinity();

Record recordAt(Vec3 p, float R, Vec3 n = Vec3(0, 0, 1)) {
    Record r;
    r.P = p;
    r.N = n;
    r.E = Color(1.0f);
    for (int c = 0; c < 3; ++c) r.rotationGradient[c] = r.translationGradient[c] = r.dominant[c] = Vec3(0.0f);
    r.R = R;
    r.Roriginal = R;
    r.Rmin = 0;
    r.Rmax = 1e6f;
    return r;
}

// The floor z = 0 under a plane at height 1 that glows (L = 1) over x > 0: irradiance
// pi/2 (1 + x / sqrt(x^2 + 1)) on the floor.
void halfLitSampler(const Vec3& P, const Vec3&, const std::vector<Vec3>& dirs,
                    std::vector<RadianceSample>& out) {
    for (size_t i = 0; i < dirs.size(); ++i) {
        const Vec3& d = dirs[i];
        if (d.z <= 0) {
            out[i] = RadianceSample{Color(0.0f), kInf};
            continue;
        }
        float t = (1 - P.z) / d.z;
        out[i] = RadianceSample{Color(P.x + t * d.x > 0 ? 1.0f : 0.0f), t};
    }
}
float halfLitE(float x) { return 0.5f * kPi * (1 + x / std::sqrt(x * x + 1)); }

// Records along the floor's x axis, 0.1 apart, under the half-lit plane: what the file tests save.
void addRowOfRecords(Cache& cache, int n) {
    for (int i = 0; i < n; ++i) cache.create(Vec3(float(i) * 0.1f, 0, 0), Vec3(0, 0, 1), 0.0f, halfLitSampler, uint32_t(i));
}

std::string tempCachePath(const std::string& stem) {
    return (std::filesystem::temp_directory_path() / (stem + std::to_string(::getpid()) + ".icache")).string();
}

}  // namespace

TEST_CASE("Ward and Tabellion weights vanish at the border of the validity area", "[icache]") {
    Record r = recordAt(Vec3(0.0f), 2.0f);
    const Vec3 up(0, 0, 1);
    // Ward: a R away (same normal) the weight is 0; nearer it is positive and grows.
    CHECK(weight(Weighting::Ward, 0.25f, r, Vec3(0.5f, 0, 0), up) == Approx(0.0f).margin(1e-5));
    CHECK(weight(Weighting::Ward, 0.25f, r, Vec3(0.25f, 0, 0), up) == Approx(4.0f));
    CHECK(weight(Weighting::Ward, 0.25f, r, Vec3(0.6f, 0, 0), up) == 0.0f);
    CHECK(validityRadius(Weighting::Ward, 0.25f, 2.0f) == Approx(0.5f));
    // Tabellion: 1 at the record, 0 at R / (2 kappa), and at 10 degrees of normal for kappa 1.
    CHECK(weight(Weighting::Tabellion, 1.0f, r, Vec3(0.0f), up) == Approx(1.0f));
    CHECK(weight(Weighting::Tabellion, 1.0f, r, Vec3(0.5f, 0, 0), up) == Approx(0.5f));
    CHECK(weight(Weighting::Tabellion, 1.0f, r, Vec3(1.0f, 0, 0), up) == Approx(0.0f).margin(1e-6));
    float ten = 10 * kPi / 180;
    Vec3 tilted(std::sin(ten), 0, std::cos(ten));
    CHECK(weight(Weighting::Tabellion, 1.0f, r, Vec3(0.0f), tilted) == Approx(0.0f).margin(1e-4));
    CHECK(weight(Weighting::Tabellion, 1.0f, r, Vec3(0.0f), glm::normalize(Vec3(0.05f, 0, 1))) > 0.4f);
}

TEST_CASE("records in front of a point are not used there", "[icache]") {
    Record r = recordAt(Vec3(0.0f), 1.0f);
    CHECK(inFront(r, Vec3(0.1f, 0, -0.1f), Vec3(0, 0, 1)));   // the record is above p
    CHECK_FALSE(inFront(r, Vec3(0.1f, 0, 0.1f), Vec3(0, 0, 1)));
    CHECK_FALSE(inFront(r, Vec3(0.3f, 0, -0.005f), Vec3(0, 0, 1)));  // within the tolerance
}

TEST_CASE("extrapolation adds both gradients (eq. 2.7)", "[icache]") {
    Record r = recordAt(Vec3(1, 2, 0), 1.0f);
    r.E = Color(1.0f, 2.0f, 3.0f);
    r.translationGradient[0] = Vec3(0.5f, 0, 0);
    r.rotationGradient[1] = Vec3(0, 1, 0);
    Vec3 n = glm::normalize(Vec3(0.1f, 0, 1));  // n_i x n = (0, 0.0995, 0)
    Color e = extrapolate(r, Vec3(1.2f, 2, 0), n);
    CHECK(e.x == Approx(1.1f));
    CHECK(e.y == Approx(2.0f + glm::cross(r.N, n).y));
    CHECK(e.z == Approx(3.0f));
}

TEST_CASE("the octree finds every record whose sphere holds a point", "[icache][octree]") {
    Octree tree(0.5f);  // small on purpose: it must grow
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> pos(-20, 20), rad(0.01f, 3.0f);
    std::vector<std::pair<Vec3, float>> spheres;
    for (uint32_t i = 0; i < 3000; ++i) {
        spheres.push_back({Vec3(pos(rng), pos(rng), pos(rng) * 0.1f), rad(rng) * rad(rng)});
        tree.insert(i, spheres.back().first, spheres.back().second);
    }
    size_t missing = 0, found = 0, visited = 0;
    for (int q = 0; q < 3000; ++q) {
        Vec3 p(pos(rng), pos(rng), pos(rng) * 0.1f);
        std::vector<uint8_t> seen(spheres.size(), 0);
        tree.lookup(p, [&](uint32_t id) {
            seen[id] = 1;
            ++visited;
        });
        for (size_t i = 0; i < spheres.size(); ++i)
            if (glm::length(p - spheres[i].first) <= spheres[i].second) {
                ++found;
                if (!seen[i]) ++missing;
            }
    }
    CHECK(found > 1000);
    CHECK(missing == 0);
    // A lookup examines few more records than it needs (the multiple-reference property).
    CHECK(double(visited) < 8.0 * double(found));
    std::printf("octree: %zu nodes, %zu references for 3000 records; %zu visits for %zu hits\n",
                tree.nodeCount(), tree.referenceCount(), visited, found);
}

TEST_CASE("the octree walk finds small records far from the origin after the root grew", "[icache][octree]") {
    // A lookup works out each node's centre on the way down instead of reading it: deep nodes
    // (half sides of 2^-10 under a root of 2^11) created before and after the root grew must
    // still be found, and a lookup must test only spheres that hold the point.
    Octree tree;
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> unit(-1, 1), rad(0.001f, 0.05f);
    const Vec3 far(1000.3f, -517.7f, 42.1f);
    std::vector<std::pair<Vec3, float>> spheres;
    for (uint32_t i = 0; i < 4000; ++i) {
        // The first half near the origin, then a cluster far away: the root grows under them.
        const Vec3 at = (i < 2000 ? Vec3(0.0f) : far) + Vec3(unit(rng), unit(rng), unit(rng)) * 0.3f;
        spheres.push_back({at, rad(rng)});
        tree.insert(i, at, spheres.back().second);
    }
    size_t missing = 0, wrong = 0, found = 0;
    for (int q = 0; q < 4000; ++q) {
        // Points at the records' own centres and beside them, in both clusters.
        const auto& s = spheres[size_t(q)];
        const Vec3 p = s.first + Vec3(unit(rng), unit(rng), unit(rng)) * (0.5f * s.second);
        std::vector<uint8_t> seen(spheres.size(), 0);
        tree.lookup(p, [&](uint32_t id) { seen[id] = 1; });
        for (size_t i = 0; i < spheres.size(); ++i) {
            const Vec3 d = p - spheres[i].first;
            const bool holds = glm::dot(d, d) <= spheres[i].second * spheres[i].second;
            found += holds;
            if (holds && !seen[i]) ++missing;
            if (!holds && seen[i]) ++wrong;
        }
    }
    CHECK(found >= 4000);
    CHECK(missing == 0);
    CHECK(wrong == 0);
}

TEST_CASE("the octree finds the spheres that overlap a sphere", "[icache][octree]") {
    // What neighbour clamping asks (Algorithm 6): every record whose sphere overlaps the new
    // one's, and (the spheres being tested, not only the nodes) no other.
    Octree tree;
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> pos(-5, 5), rad(0.01f, 1.0f);
    std::vector<std::pair<Vec3, float>> spheres;
    for (uint32_t i = 0; i < 3000; ++i) {
        spheres.push_back({Vec3(pos(rng), pos(rng), 0.1f * pos(rng)), rad(rng) * rad(rng)});
        tree.insert(i, spheres.back().first, spheres.back().second);
    }
    size_t missing = 0, extra = 0, found = 0;
    for (int q = 0; q < 500; ++q) {
        const Vec3 c(pos(rng), pos(rng), 0.1f * pos(rng));
        const float r = rad(rng);
        std::vector<uint8_t> seen(spheres.size(), 0);
        tree.overlapping(c, r, [&](uint32_t id) { seen[id] = 1; });
        for (size_t i = 0; i < spheres.size(); ++i) {
            const float d = glm::length(c - spheres[i].first), reach = r + spheres[i].second;
            // (Within a rounding error of touching either answer is right.)
            if (d < reach * 0.9999f) {
                ++found;
                missing += !seen[i];
            } else if (d > reach * 1.0001f) {
                extra += seen[i];
            }
        }
    }
    CHECK(found > 3000);
    CHECK(missing == 0);
    CHECK(extra == 0);
}

TEST_CASE("lookups run while records are inserted", "[icache][octree]") {
    Cache cache;
    std::atomic<bool> done{false};
    std::atomic<size_t> answered{0}, wrong{0};
    // (Catch2 assertions are not thread-safe: the reader counts, the main thread checks.)
    std::thread reader([&] {
        std::mt19937 rng(5);
        std::uniform_real_distribution<float> pos(-10, 10);
        while (!done.load()) {
            Interpolated out;
            if (cache.query(Vec3(pos(rng), pos(rng), 0), Vec3(0, 0, 1), out)) {
                if (std::fabs(out.E.x - 1.0f) > 1e-5f) ++wrong;
                ++answered;
            }
        }
    });
    std::mt19937 rng(6);
    std::uniform_real_distribution<float> pos(-10, 10);
    for (int i = 0; i < 20000; ++i) cache.insert(recordAt(Vec3(pos(rng), pos(rng), 0), 0.5f));
    done = true;
    reader.join();
    CHECK(cache.size() == 20000);
    CHECK(answered.load() > 0);
    CHECK(wrong.load() == 0);
}

TEST_CASE("neighbour clamping enforces the triangle inequality both ways", "[icache]") {
    Settings s;
    s.accuracy = 1.0f;
    Cache cache(s);
    cache.insert(recordAt(Vec3(0.0f), 0.1f));
    // A record 0.3 away that missed the feature the first one saw: at most 0.1 + 0.3.
    uint32_t b = cache.insert(recordAt(Vec3(0.3f, 0, 0), 10.0f));
    CHECK(cache.record(b).Roriginal.load() == Approx(0.4f));
    CHECK(cache.record(b).R.load() == Approx(0.4f));
    // And a new close one with a small R pulls its neighbours down.
    cache.insert(recordAt(Vec3(0.5f, 0, 0), 0.05f));
    CHECK(cache.record(b).R.load() == Approx(0.25f));
    // One in front of it is no neighbour.
    Settings t;
    t.accuracy = 1.0f;
    Cache other(t);
    other.insert(recordAt(Vec3(0, 0, 0.5f), 0.1f));
    uint32_t c = other.insert(recordAt(Vec3(0.0f), 10.0f));
    CHECK(other.record(c).R.load() == Approx(10.0f));
}

TEST_CASE("neighbour clamping leaves records whose normals no query could mix", "[icache]") {
    // The validity area is in position and normal (eq. 2.8): a record on a sphere's far side
    // (its normal turned away, its R tiny) must not shrink the visible side's records, nor a
    // floor's records at a crease the wall's.
    Settings s;
    s.accuracy = 0.25f;
    s.maxSmoothing = 1.5f;  // the widest a query reads: sqrt(1 - n . n_i) < 0.375
    Cache cache(s);
    cache.insert(recordAt(Vec3(0.0f), 0.01f, Vec3(0, 0, 1)));
    // The same place, the normal 90 degrees away: no neighbour.
    const uint32_t side = cache.insert(recordAt(Vec3(0.05f, 0, 0), 1.0f, Vec3(1, 0, 0)));
    CHECK(cache.record(side).R.load() == Approx(1.0f));
    // 40 degrees (1 - cos 40 = 0.234 > 0.375^2 = 0.141): none either.
    const Vec3 steep(std::sin(0.698f), 0, std::cos(0.698f));
    const uint32_t far = cache.insert(recordAt(Vec3(0.05f, 0, 0.01f), 1.0f, steep));
    CHECK(cache.record(far).R.load() == Approx(1.0f));
    // 20 degrees from the first (1 - cos 20 = 0.06): a neighbour, clamped to 0.01 + 0.05.
    Cache second(s);
    second.insert(recordAt(Vec3(0.0f), 0.01f, Vec3(0, 0, 1)));
    const Vec3 tilted(std::sin(0.349f), 0, std::cos(0.349f));
    const uint32_t near = second.insert(recordAt(Vec3(0.05f, 0, 0), 1.0f, tilted));
    CHECK(second.record(near).R.load() == Approx(0.06f));
}

TEST_CASE("records below fixedBelow are not clamped by new ones", "[icache]") {
    Settings s;
    s.accuracy = 1.0f;
    Cache cache(s);
    const uint32_t loaded = cache.insert(recordAt(Vec3(0.0f), 10.0f));
    // A later one with a small R beside it: both ways by default...
    Cache free(s);
    const uint32_t a = free.insert(recordAt(Vec3(0.0f), 10.0f));
    free.insert(recordAt(Vec3(0.3f, 0, 0), 0.1f));
    CHECK(free.record(a).R.load() == Approx(0.4f));
    // ... but a record of a finished render stays as it was; the new one is still clamped.
    const uint32_t fresh = cache.insert(recordAt(Vec3(0.3f, 0, 0), 20.0f), nullptr, nullptr, 1);
    CHECK(cache.record(loaded).R.load() == Approx(10.0f));
    CHECK(cache.record(fresh).R.load() == Approx(10.3f));
    cache.insert(recordAt(Vec3(0.5f, 0, 0), 0.1f), nullptr, nullptr, 1);
    CHECK(cache.record(loaded).R.load() == Approx(10.0f));
    CHECK(cache.record(fresh).R.load() == Approx(0.3f));
}

TEST_CASE("furnace: inside a closed sphere whose walls emit L, E = pi L", "[icache][furnace]") {
    // Walls of radius 2 about the origin emit L = (0.7, 0.4, 0.2) and reflect nothing: every
    // ray ends on them at its own distance, all bring L, so E = pi L wherever the point and
    // whichever way it faces, and neither gradient has anything to follow.
    const Color L(0.7f, 0.4f, 0.2f);
    const float radius = 2.0f;
    auto walls = [&](const Vec3& P, const Vec3&, const std::vector<Vec3>& dirs, std::vector<RadianceSample>& out) {
        for (size_t i = 0; i < dirs.size(); ++i) {
            // |P + t d| = radius, the root ahead (P is inside: one positive root).
            const float b = glm::dot(P, dirs[i]), c = glm::dot(P, P) - radius * radius;
            out[i] = RadianceSample{L, -b + std::sqrt(b * b - c)};
        }
    };
    Settings s;
    s.samples = 256;
    Cache cache(s);
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(-1, 1);
    auto randomUnit = [&] {
        Vec3 v;
        do v = Vec3(u(rng), u(rng), u(rng));
        while (glm::dot(v, v) > 1 || glm::dot(v, v) < 1e-4f);
        return glm::normalize(v);
    };
    double worst = 0;
    for (int k = 0; k < 50; ++k) {
        const Vec3 P = randomUnit() * (1.6f * std::fabs(u(rng))), N = randomUnit();
        const Record& r = cache.record(cache.create(P, N, 0.0f, walls, uint32_t(k + 1)));
        for (int c = 0; c < 3; ++c) {
            worst = std::max(worst, std::fabs(r.E[c] / (kPi * L[c]) - 1.0));
            CHECK(glm::length(r.translationGradient[c]) < 1e-4f * kPi * L[c]);
            CHECK(glm::length(r.rotationGradient[c]) < 1e-4f * kPi * L[c]);
        }
        CHECK(std::isfinite(r.R.load()));
    }
    CHECK(worst < 0.01);
    // Interpolated from those records, too.
    size_t answered = 0;
    for (int k = 0; k < 200; ++k) {
        const Vec3 P = randomUnit() * (1.6f * std::fabs(u(rng))), N = randomUnit();
        Interpolated q;
        if (!cache.query(P, N, q, 2.0f)) continue;
        ++answered;
        for (int c = 0; c < 3; ++c) CHECK(q.E[c] == Approx(kPi * L[c]).epsilon(0.01));
    }
    CHECK(answered > 0);
    std::printf("furnace: worst record off by %.2g; %zu of 200 queries answered\n", worst, answered);
}

TEST_CASE("record spacing: limits in pixels and by the gradient", "[icache]") {
    Settings s;
    s.samples = 1024;
    Cache cache(s);
    // At x = -0.8 E = 0.589 and |grad| = 0.748: R_i <= E / |grad| = 0.79 (the harmonic mean
    // of the ray lengths alone would give 1.5).
    Record r = cache.make(Vec3(-0.8f, 0, 0), Vec3(0, 0, 1), 0.0f, halfLitSampler, 1);
    const float E = halfLitE(-0.8f), g = 0.5f * kPi / std::pow(1.64f, 1.5f);
    CHECK(r.Roriginal.load() == Approx(E / g).epsilon(0.05));
    // With a pixel 0.001 wide the validity radius (a R_i, a = 0.25) is kept between 1.5 and
    // 20 pixels.
    Record near = cache.make(Vec3(0.0f), Vec3(0, 0, 1), 0.001f, halfLitSampler, 1);
    CHECK(near.Rmin == Approx(0.006f));
    CHECK(near.Rmax == Approx(0.08f));
    CHECK(near.R.load() == Approx(0.08f));
    // A uniform open sky: every ray misses, R is as large as the limits allow.
    Record open = cache.make(Vec3(0.0f), Vec3(0, 0, 1), 0.01f,
                             [](const Vec3&, const Vec3&, const std::vector<Vec3>& d,
                                std::vector<RadianceSample>& out) {
                                 for (size_t i = 0; i < d.size(); ++i) out[i] = {Color(1.0f), kInf};
                             },
                             1);
    CHECK(open.R.load() == Approx(0.8f));
    CHECK(open.E.x == Approx(kPi));
}

TEST_CASE("interpolated irradiance follows the closed form, better with gradients", "[icache]") {
    // Lazy evaluation (Algorithm 5) over a grid of floor points, then queries in between.
    auto run = [](bool gradients, double& rms, size_t& records, bool tabellion = false) {
        Settings s;
        s.samples = 2048;
        s.accuracy = 0.3f;
        if (tabellion) {
            // Tabellion and Lamorlette's weight with the minimum ray length (their pairing).
            s.weighting = Weighting::Tabellion;
            s.minimumDistance = true;
            s.accuracy = 1.5f;
        }
        s.useGradients = gradients;
        s.worldMaxSpacing = 2.0f;
        Cache cache(s);
        uint32_t seed = 1;
        for (int j = 0; j <= 40; ++j)
            for (int i = 0; i <= 80; ++i) {
                Vec3 p(-2 + 0.05f * float(i), -1 + 0.05f * float(j), 0);
                Interpolated out;
                if (!cache.query(p, Vec3(0, 0, 1), out)) cache.create(p, Vec3(0, 0, 1), 0.0f, halfLitSampler, seed++);
            }
        double sum2 = 0;
        int n = 0;
        for (int j = 0; j < 20; ++j)
            for (int i = 0; i < 79; ++i) {
                Vec3 p(-1.975f + 0.05f * float(i), -0.5f + 0.05f * float(j) + 0.0125f, 0);
                Interpolated out;
                if (!cache.query(p, Vec3(0, 0, 1), out)) {
                    // Lazy evaluation: where no record reaches, one is made.
                    cache.create(p, Vec3(0, 0, 1), 0.0f, halfLitSampler, seed++);
                    REQUIRE(cache.query(p, Vec3(0, 0, 1), out));
                }
                double want = halfLitE(p.x), got = out.E.x;
                sum2 += (got - want) * (got - want) / (want * want);
                ++n;
            }
        rms = std::sqrt(sum2 / n);
        records = cache.size();
    };
    double withGradients = 0, without = 0;
    size_t records = 0, records2 = 0;
    run(true, withGradients, records);
    run(false, without, records2);
    std::printf("interpolation against the closed form: RMS relative error %.4f with gradients, "
                "%.4f without (%zu and %zu records)\n",
                withGradients, without, records, records2);
    CHECK(records < 200);  // far fewer than the 3321 points
    CHECK(withGradients < 0.02);
    CHECK(withGradients < 0.7 * without);
    double tabellion = 0;
    size_t records3 = 0;
    run(true, tabellion, records3, true);
    std::printf("  Tabellion weights, minimum distance: %.4f (%zu records)\n", tabellion, records3);
    CHECK(tabellion < 0.02);
    CHECK(records3 < 400);
}

TEST_CASE("cache files round-trip and bad ones are refused", "[icache][file]") {
    Cache cache;
    addRowOfRecords(cache, 100);
    const std::string path = tempCachePath("icache_test_");
    std::string error;
    REQUIRE(cache.save(path, &error));
    Cache back;
    REQUIRE(back.load(path, &error));
    REQUIRE(back.size() == 100);
    for (uint32_t i = 0; i < 100; ++i) {
        CHECK(back.record(i).P == cache.record(i).P);
        CHECK(back.record(i).E == cache.record(i).E);
        CHECK(back.record(i).translationGradient[0] == cache.record(i).translationGradient[0]);
        CHECK(back.record(i).R.load() == cache.record(i).R.load());
    }
    // Truncated: refused with the reason, nothing half-loaded past the damage.
    std::filesystem::resize_file(path, std::filesystem::file_size(path) - 10);
    Cache broken;
    CHECK_FALSE(broken.load(path, &error));
    CHECK(error.find("records") != std::string::npos);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << "not a cache";
    CHECK_FALSE(broken.load(path, &error));
    CHECK(error.find("magic") != std::string::npos);
    // One flipped byte in the middle: the checksum finds it, nothing is added.
    REQUIRE(cache.save(path, &error));
    {
        std::fstream f(path, std::ios::binary | std::ios::in | std::ios::out);
        f.seekp(1000);
        char c = 0;
        f.read(&c, 1);
        f.seekp(1000);
        c = char(c ^ 0x40);
        f.write(&c, 1);
    }
    Cache damaged;
    CHECK_FALSE(damaged.load(path, &error));
    CHECK(error.find("checksum") != std::string::npos);
    CHECK(damaged.size() == 0);
    CHECK_FALSE(broken.load(path + ".missing", &error));
    // The renderer's scene key: a file written for another scene is refused, untouched.
    REQUIRE(cache.save(path, &error, 0x5eedull));
    Cache same, other, unchecked;
    CHECK(same.load(path, &error, 0x5eedull));
    CHECK(same.size() == 100);
    CHECK_FALSE(other.load(path, &error, 0xbeefull));
    CHECK(error.find("different scene") != std::string::npos);
    CHECK(other.size() == 0);
    CHECK(unchecked.load(path, &error));
    CHECK(unchecked.size() == 100);
    std::filesystem::remove(path);
}

TEST_CASE("damaged cache files are refused whole, never half read", "[icache][file]") {
    // A mutation fuzz of the loader: flipped bytes, bytes set anywhere (header included),
    // truncations and appended bytes. Each load either adds every record or none.
    Cache cache;
    addRowOfRecords(cache, 40);
    const std::string path = tempCachePath("icache_fuzz_");
    std::string error;
    REQUIRE(cache.save(path, &error, 42));
    std::string good;
    {
        std::ifstream in(path, std::ios::binary);
        good.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    std::mt19937 rng(11);
    size_t refused = 0, whole = 0, partial = 0;
    for (int round = 0; round < 400; ++round) {
        std::string bad = good;
        switch (round % 4) {
            case 0: bad[rng() % bad.size()] ^= char(1u << (rng() % 8)); break;
            case 1: bad[rng() % std::min<size_t>(bad.size(), 40)] = char(rng()); break;  // the header
            case 2: bad.resize(rng() % bad.size()); break;
            case 3: bad += std::string(1 + rng() % 200, char(rng())); break;
        }
        std::ofstream(path, std::ios::binary | std::ios::trunc) << bad;
        Cache back;
        const bool ok = back.load(path, &error, 42);
        if (!ok) ++refused;
        if (ok && back.size() == cache.size()) ++whole;
        if (back.size() != 0 && back.size() != cache.size()) ++partial;
        if (!ok) CHECK(back.size() == 0);
    }
    std::filesystem::remove(path);
    CHECK(partial == 0);
    CHECK(refused > 350);  // all but a header byte set to the value it had
    std::printf("cache file mutations: %zu refused, %zu read whole of 400\n", refused, whole);
}

TEST_CASE("ambient occlusion is cached like irradiance (§3.4)", "[icache][occlusion]") {
    // The floor beside a wall of height 1 standing on it along x = 0: at distance d the wall
    // hides (1 - d / sqrt(d^2 + 1)) / 2 of the cosine-weighted hemisphere.
    auto wall = [](const Vec3& P, const Vec3& d) {
        if (d.x >= 0 || P.x <= 0) return kInf;
        float t = -P.x / d.x;
        float z = P.z + t * d.z;
        return z >= 0 && z <= 1 ? t : kInf;
    };
    Settings s;
    s.samples = 1024;
    s.worldMaxSpacing = 1.0f;
    Cache cache(s);
    HemisphereSampler sampler = visibilitySampler(wall);
    uint32_t seed = 1;
    double sum2 = 0;
    int n = 0;
    for (int pass = 0; pass < 2; ++pass)
        for (int i = 0; i < 200; ++i) {
            Vec3 p(0.05f + 0.01f * float(i) + (pass ? 0.005f : 0.0f), 0.3f, 0);
            float A = 0;
            if (!queryOcclusion(cache, p, Vec3(0, 0, 1), A)) {
                cache.create(p, Vec3(0, 0, 1), 0.0f, sampler, seed++);
                REQUIRE(queryOcclusion(cache, p, Vec3(0, 0, 1), A));
            }
            if (pass == 1) {
                double d = p.x, want = 1 - 0.5 * (1 - d / std::sqrt(d * d + 1));
                sum2 += (A - want) * (A - want);
                ++n;
            }
        }
    double rms = std::sqrt(sum2 / n);
    std::printf("occlusion caching beside a wall: RMS error %.4f with %zu records for 400 points\n",
                rms, cache.size());
    CHECK(rms < 0.01);
    CHECK(cache.size() < 100);
}

TEST_CASE("the last query is reused only within its pixel, its size and its normal", "[icache]") {
    LastQuery last;
    Interpolated r, out;
    r.E = Color(2.0f);
    CHECK_FALSE(last.reuse(7, Vec3(0.0f), Vec3(0, 0, 1), 0.1f, out));
    last.remember(7, Vec3(0.0f), Vec3(0, 0, 1), r);
    CHECK(last.reuse(7, Vec3(0.05f, 0, 0), Vec3(0, 0, 1), 0.1f, out));
    CHECK(out.E.x == 2.0f);
    CHECK_FALSE(last.reuse(8, Vec3(0.05f, 0, 0), Vec3(0, 0, 1), 0.1f, out));   // another pixel
    CHECK_FALSE(last.reuse(7, Vec3(0.15f, 0, 0), Vec3(0, 0, 1), 0.1f, out));   // too far
    CHECK_FALSE(last.reuse(7, Vec3(0.0f), glm::normalize(Vec3(0.5f, 0, 1)), 0.1f, out));  // turned
}

TEST_CASE("gradient spacing widens records where the light changes slowly, within its cap",
          "[icache]") {
    // A record 0.1 from a wall (the split sphere's R_i 0.1, below the minimum spacing 0.2).
    HemisphereEstimate e;
    e.E = Color(1.0f);
    e.harmonicDistance = e.minimumDistance = 0.1f;
    Settings plain;
    plain.worldMinSpacing = 0.2f;
    Settings wide = plain;
    wide.gradientSpacing = 3;
    // Slow light (E / |grad E| = 10): R_i up to 3 x the minimum spacing.
    for (int c = 0; c < 3; ++c) e.translationGradient[c] = Vec3(0.1f, 0, 0);
    CHECK(Cache(plain).fromEstimate(Vec3(0.0f), Vec3(0, 0, 1), e, 0).R.load() == Approx(0.2f));
    CHECK(Cache(wide).fromEstimate(Vec3(0.0f), Vec3(0, 0, 1), e, 0).R.load() == Approx(0.6f));
    // E / |grad E| = 0.4: as far as that.
    for (int c = 0; c < 3; ++c) e.translationGradient[c] = Vec3(2.5f, 0, 0);
    CHECK(Cache(wide).fromEstimate(Vec3(0.0f), Vec3(0, 0, 1), e, 0).R.load() == Approx(0.4f));
    // Fast light (E / |grad E| = 0.05, below the split sphere's R_i): no wider than without.
    for (int c = 0; c < 3; ++c) e.translationGradient[c] = Vec3(20.0f, 0, 0);
    CHECK(Cache(wide).fromEstimate(Vec3(0.0f), Vec3(0, 0, 1), e, 0).R.load() ==
          Approx(Cache(plain).fromEstimate(Vec3(0.0f), Vec3(0, 0, 1), e, 0).R.load()));
}
