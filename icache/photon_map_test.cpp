#include "icache/photon_map.h"

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

using icache::Photon;
using icache::PhotonMap;
using icache::Vec3;

namespace {

// n photons spread uniformly over the unit square of the plane z = 0, `power` each, arriving
// from above (so the irradiance is n power over an area of 1).
PhotonMap plane(int n, float power, uint32_t seed = 7) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    PhotonMap map;
    for (int i = 0; i < n; ++i) {
        Photon p;
        p.P = Vec3(u(rng), u(rng), 0.0f);
        p.power = Vec3(power);
        p.dir = glm::normalize(Vec3(u(rng) - 0.5f, u(rng) - 0.5f, -1.0f));
        p.N = Vec3(0, 0, 1);
        p.bounces = uint32_t(i % 2);
        map.add(p);
    }
    map.build();
    return map;
}

}  // namespace

TEST_CASE("the kd-tree finds the same nearest photons as a search of them all", "[photon]") {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    PhotonMap map;
    for (int i = 0; i < 5000; ++i) {
        Photon p;
        p.P = Vec3(u(rng), u(rng) * 0.2f, u(rng));  // flattened, so axes differ in extent
        map.add(p);
    }
    map.build();
    std::vector<uint32_t> found;
    for (int q = 0; q < 200; ++q) {
        const Vec3 at(u(rng), u(rng), u(rng));
        const int k = 1 + q % 60;
        const float maxDistance = q % 3 == 0 ? 0.2f : 1e30f;
        map.nearest(at, k, maxDistance, found);
        std::vector<float> all;
        for (size_t i = 0; i < map.size(); ++i) {
            const float d = glm::length(map.photon(i).P - at);
            if (d < maxDistance) all.push_back(d);
        }
        std::sort(all.begin(), all.end());
        REQUIRE(found.size() == std::min(all.size(), size_t(k)));
        for (size_t j = 0; j < found.size(); ++j)
            CHECK(glm::length(map.photon(found[j]).P - at) == Approx(all[j]));
    }
}

TEST_CASE("a radiance estimate of uniform photons is their flux per area", "[photon]") {
    // 40,000 photons of 1/40,000 each on the unit square: E = 1 everywhere inside.
    const PhotonMap map = plane(40000, 1.0f / 40000.0f);
    for (auto filter : {icache::PhotonFilter::Box, icache::PhotonFilter::Cone,
                        icache::PhotonFilter::Epanechnikov}) {
        icache::EstimateRequest req;
        req.count = 200;
        req.filter = filter;
        double sum = 0;
        int n = 0;
        for (float x = 0.2f; x <= 0.8f; x += 0.1f)
            for (float y = 0.2f; y <= 0.8f; y += 0.1f) {
                const icache::Estimate e = map.estimate(Vec3(x, y, 0), Vec3(0, 0, 1), req);
                CHECK(e.photons == 199);  // the 200th sets the radius
                CHECK(e.radius > 0.02f);
                CHECK(e.radius < 0.06f);
                sum += e.E.x;
                ++n;
            }
        std::printf("photon estimate, filter %d: mean %.4f (1)\n", int(filter), sum / n);
        CHECK(sum / n == Approx(1.0).epsilon(0.03));
    }
    // From below (a photon's dir along n) and indirect-only requests leave photons out.
    icache::EstimateRequest req;
    req.count = 100;
    CHECK(map.estimate(Vec3(0.5f, 0.5f, 0), Vec3(0, 0, -1), req).E.x == 0.0f);
    req.minBounces = 1;
    const float half = map.estimate(Vec3(0.5f, 0.5f, 0), Vec3(0, 0, 1), req).E.x;
    CHECK(half == Approx(0.5).epsilon(0.15));
}

TEST_CASE("photon map files round-trip and damaged ones are refused", "[photon]") {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "reyes_photon_test";
    std::filesystem::create_directories(dir);
    const std::string path = (dir / "map.ptm").string();
    PhotonMap map = plane(1000, 0.001f);
    map.emitted = 2500;
    std::string why;
    REQUIRE(map.save(path, &why));
    PhotonMap back;
    REQUIRE(back.load(path, &why));
    CHECK(back.size() == 1000);
    CHECK(back.emitted == 2500);
    for (size_t i = 0; i < map.size(); ++i) {
        CHECK(back.photon(i).P == map.photon(i).P);
        CHECK(back.photon(i).bounces == map.photon(i).bounces);
    }
    icache::EstimateRequest req;
    CHECK(back.estimate(Vec3(0.5f, 0.5f, 0), Vec3(0, 0, 1), req).E ==
          map.estimate(Vec3(0.5f, 0.5f, 0), Vec3(0, 0, 1), req).E);
    // One changed byte in the body, then a short file: refused, the map untouched.
    std::string bytes;
    {
        std::ifstream in(path, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    std::string damaged = bytes;
    damaged[damaged.size() / 2] ^= 0x10;
    std::ofstream(path, std::ios::binary) << damaged;
    CHECK_FALSE(back.load(path, &why));
    CHECK(why.find("checksum") != std::string::npos);
    CHECK(back.size() == 1000);
    std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() - 10);
    CHECK_FALSE(back.load(path, &why));
    CHECK(why.find("bytes") != std::string::npos);
    std::ofstream(path, std::ios::binary) << "RYICACHE-not-a-map";
    CHECK_FALSE(back.load(path, &why));
    CHECK(why.find("magic") != std::string::npos);
    std::filesystem::remove_all(dir);
}

TEST_CASE("photon map files damaged at random are refused, never crash", "[photon]") {
    // Every byte of the header and samples of the body, changed one at a time, and cuts at
    // every length of the header: load() answers (refusing all but harmless changes) and a
    // map it accepts holds finite photons.
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "reyes_photon_fuzz";
    std::filesystem::create_directories(dir);
    const std::string path = (dir / "map.ptm").string();
    PhotonMap map = plane(50, 0.01f);
    REQUIRE(map.save(path));
    std::string bytes;
    {
        std::ifstream in(path, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    std::mt19937 rng(11);
    int refused = 0, tries = 0;
    for (size_t at = 0; at < bytes.size(); at += at < 40 ? 1 : 97) {
        for (unsigned char value : {0x00, 0xff, 0x7f}) {
            std::string damaged = bytes;
            if (damaged[at] == char(value)) continue;
            damaged[at] = char(value);
            std::ofstream(path, std::ios::binary | std::ios::trunc) << damaged;
            PhotonMap back;
            std::string why;
            ++tries;
            if (!back.load(path, &why)) {
                ++refused;
                CHECK_FALSE(why.empty());
            } else {
                for (size_t i = 0; i < back.size(); ++i) CHECK(std::isfinite(back.photon(i).P.x));
            }
        }
    }
    for (size_t cut = 0; cut < 40; ++cut) {
        std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes.substr(0, cut);
        PhotonMap back;
        CHECK_FALSE(back.load(path));
    }
    std::printf("photon map damage: %d of %d changed files refused\n", refused, tries);
    // (The emitted count's bytes are not checksummed: a change there alone is accepted.)
    CHECK(refused >= tries - 24);
    std::filesystem::remove_all(dir);
}
