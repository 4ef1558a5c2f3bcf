// The shot cache (temporal caching): records carried by their surface's motion, the records a
// frame sees, and its file.
#include "reyes/shot_cache.h"

#include <zlib.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/gtc/matrix_transform.hpp>
#include <random>

using namespace reyes;

namespace {

icache::Record recordAt(const Vec3& P, const Vec3& N, float time, uint32_t surface) {
    icache::Record r;
    r.P = P;
    r.N = N;
    r.E = icache::Color(1.0f, 0.5f, 0.25f);
    r.translationGradient[0] = Vec3(1.0f, 0.0f, 0.0f);
    r.R = 0.5f;
    r.Roriginal = 0.5f;
    r.Rmax = 1.0f;
    r.time = time;
    r.surface = surface;
    r.seed = 1234;
    r.samples = 64;
    return r;
}

std::string tempFile(const std::string& name) {
    return (std::filesystem::temp_directory_path() /
            ("reyes_shot_" + std::to_string(getpid()) + name))
        .string();
}

}  // namespace

TEST_CASE("records follow their surface from frame to frame", "[temporal]") {
    ShotCache shot;
    shot.settings.accuracy = 0.05f;
    const Mat4 at1 = glm::translate(Mat4(1.0f), Vec3(1, 0, 0));
    // Frame 2: moved by (0, 0, 2) and turned 90 degrees about y.
    const Mat4 at2 = glm::translate(Mat4(1.0f), Vec3(1, 0, 2)) *
                     glm::rotate(Mat4(1.0f), glm::radians(90.0f), Vec3(0, 1, 0));
    shot.beginFrame(1, 11, {{7, at1}});
    shot.beginFrame(2, 12, {{7, at2}, {8, Mat4(1.0f)}});
    // On surface 7 at its object-space origin + (1, 0, 0), facing +x.
    const icache::Record r = recordAt(Vec3(2, 0, 0), Vec3(1, 0, 0), 1, 7);
    Mat4 m;
    REQUIRE(shot.motion(r, 2, m));
    const icache::Record c = ShotCache::carried(r, m);
    // Object point (1, 0, 0) turned about y by 90 degrees is (0, 0, -1), then moved.
    CHECK(c.P.x == Approx(1.0f).margin(1e-5));
    CHECK(c.P.z == Approx(1.0f).margin(1e-5));
    CHECK(c.N.z == Approx(-1.0f).margin(1e-5));
    CHECK(c.translationGradient[0].z == Approx(-1.0f).margin(1e-5));
    CHECK(c.E == r.E);
    // A record on no surface stays; one whose surface is gone cannot be carried.
    CHECK(shot.motion(recordAt(Vec3(0.0f), Vec3(0, 1, 0), 1, icache::Record::kNoSurface), 2, m));
    CHECK(m == Mat4(1.0f));
    CHECK_FALSE(shot.motion(recordAt(Vec3(0.0f), Vec3(0, 1, 0), 1, 9), 2, m));
}

TEST_CASE("a frame's cache holds the shot's records valid in it", "[temporal]") {
    ShotCache shot;
    shot.settings.accuracy = 0.05f;
    shot.settings.maxLifespan = 3;
    for (int f = 1; f <= 4; ++f) shot.beginFrame(f, uint64_t(f), {});
    icache::Record steady = recordAt(Vec3(0.0f), Vec3(0, 1, 0), 1, icache::Record::kNoSurface);
    icache::Record changing = recordAt(Vec3(5, 0, 0), Vec3(0, 1, 0), 1, icache::Record::kNoSurface);
    changing.tau = 1.03f;  // lives floor(0.05 / 0.03) + 1 = 2 frames
    icache::Record later = recordAt(Vec3(9, 0, 0), Vec3(0, 1, 0), 3, icache::Record::kNoSurface);
    shot.records() = {steady, changing, later};
    auto count = [&](int t) {
        icache::Settings s;
        s.temporal = shot.settings;
        icache::Cache cache(s);
        cache.setFrame(float(t));
        return shot.fill(cache, t, 0);
    };
    CHECK(count(1) == 2);
    CHECK(count(2) == 2);
    CHECK(count(3) == 2);  // steady (3 frames: 1-3) and later
    CHECK(count(4) == 1);  // later only: steady reached its maximum lifespan
}

TEST_CASE("shot cache files keep the shot and refuse damage", "[temporal]") {
    ShotCache shot;
    shot.settings.accuracy = 0.1f;
    shot.settings.maxLifespan = 7;
    shot.settings.gradients = icache::TemporalGradients::Extrapolated;
    shot.beginFrame(3, 0x1234, {{5, glm::translate(Mat4(1.0f), Vec3(0, 2, 0))}});
    shot.records().push_back(recordAt(Vec3(1, 2, 3), Vec3(0, 0, 1), 3, 5));
    const std::string path = tempFile(".shot");
    std::string why;
    REQUIRE(shot.save(path, &why));
    ShotCache back;
    REQUIRE(back.load(path, &why));
    CHECK(back.settings.accuracy == 0.1f);
    CHECK(back.settings.maxLifespan == 7);
    CHECK(back.settings.gradients == icache::TemporalGradients::Extrapolated);
    REQUIRE(back.frame(3));
    CHECK(back.frame(3)->worldKey == 0x1234);
    CHECK(back.frame(3)->surfaces.at(5)[3][1] == 2.0f);
    REQUIRE(back.records().size() == 1);
    const icache::Record& r = back.records()[0];
    CHECK(r.P == Vec3(1, 2, 3));
    CHECK(r.seed == 1234u);
    CHECK(r.samples == 64);
    CHECK(r.surface == 5u);
    // One byte changed anywhere: refused, and what was loaded stays.
    std::string bytes;
    {
        std::ifstream in(path, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    bytes[bytes.size() / 2] ^= 0x40;
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    CHECK_FALSE(back.load(path, &why));
    CHECK(why.find("checksum") != std::string::npos);
    CHECK(back.records().size() == 1);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes.substr(0, 30);
    CHECK_FALSE(back.load(path, &why));
    std::filesystem::remove(path);
}

TEST_CASE("shot cache files that lie about their contents are refused, never a crash",
          "[temporal][fuzz]") {
    // Damage behind a checksum that still matches (a writer's bug, or a forged file): every
    // count and size the loader reads is checked against what the file holds.
    ShotCache shot;
    shot.settings.accuracy = 0.05f;
    shot.beginFrame(1, 7, {{1, Mat4(1.0f)}, {2, Mat4(2.0f)}});
    shot.beginFrame(2, 8, {{1, Mat4(1.0f)}});
    for (int i = 0; i < 5; ++i)
        shot.records().push_back(recordAt(Vec3(float(i), 0, 0), Vec3(0, 0, 1), 1, 1));
    const std::string path = tempFile(".fuzz.shot");
    REQUIRE(shot.save(path, nullptr));
    std::string good;
    {
        std::ifstream in(path, std::ios::binary);
        good.assign(std::istreambuf_iterator<char>(in), {});
    }
    const size_t header = 8 + 4 + 4 + 8;  // magic, version, CRC, body size
    std::mt19937 rng(12345);
    int refused = 0, loaded = 0, cut = 0, cutRefused = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        std::string bytes = good;
        const int edits = 1 + int(rng() % 4);
        for (int e = 0; e < edits; ++e) {
            const size_t at = header + rng() % (bytes.size() - header);
            bytes[at] = char(rng() % 4 == 0 ? 0xff : rng());
        }
        const bool shortened = rng() % 8 == 0;
        if (shortened) bytes.resize(header + rng() % (bytes.size() - header));  // cut short
        const uint64_t body = bytes.size() - header;
        std::memcpy(&bytes[16], &body, sizeof body);
        const uint32_t crc =
            uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(bytes.data() + header), uInt(body)));
        std::memcpy(&bytes[12], &crc, sizeof crc);
        std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
        ShotCache back;
        std::string why;
        const bool ok = back.load(path, &why);
        (ok ? loaded : refused)++;
        cut += shortened;
        cutRefused += shortened && !ok;
        if (ok) CHECK(back.frames().size() <= 2);
    }
    // (Changed numbers inside a transformation or a record may still be a valid file.)
    CHECK(refused > 300);
    CHECK(cut > 200);
    CHECK(cutRefused == cut);  // a file cut short never loads
    std::filesystem::remove(path);
}
