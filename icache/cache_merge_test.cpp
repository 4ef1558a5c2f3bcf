// Merging the cache files of several tasks (the farm's): order-independent, duplicates
// dropped, other worlds refused.
#include "icache/cache_merge.h"

#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "icache/cache.h"

using namespace icache;

namespace {

// Records of a lit floor along x, from `first`, `n` of them 0.1 apart.
void floorRecords(Cache& cache, int first, int n) {
    HemisphereSampler sampler = [](const Vec3&, const Vec3&, const std::vector<Vec3>& dirs,
                                   std::vector<RadianceSample>& out) {
        for (size_t k = 0; k < dirs.size(); ++k)
            out[k] = dirs[k].x > 0 ? RadianceSample{Color(1.0f), 2.0f}
                                   : RadianceSample{Color(0.2f), 1.0f};
    };
    for (int i = first; i < first + n; ++i)
        cache.create(Vec3(float(i) * 0.1f, 0, 0), Vec3(0, 0, 1), 0.0f, sampler, uint32_t(i));
}

std::string path(const std::string& name) {
    return (std::filesystem::temp_directory_path() /
            (name + std::to_string(::getpid()) + ".icache"))
        .string();
}

std::string bytes(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

}  // namespace

TEST_CASE("merged cache files are the same whatever the order, without duplicates",
          "[icache][file][merge]") {
    // Two tasks' files sharing 10 records (both read the same first records), and a third.
    Cache a, b, c;
    floorRecords(a, 0, 40);
    floorRecords(b, 30, 40);
    floorRecords(c, 100, 5);
    const std::string pa = path("merge_a"), pb = path("merge_b"), pc = path("merge_c");
    const std::string out1 = path("merge_1"), out2 = path("merge_2");
    std::string error;
    REQUIRE(a.save(pa, &error, 0x77));
    REQUIRE(b.save(pb, &error, 0x77));
    REQUIRE(c.save(pc, &error, 0x77));
    MergeResult r1, r2;
    REQUIRE(mergeCacheFiles({pa, pb, pc}, out1, 0.01f, r1, error));
    REQUIRE(mergeCacheFiles({pc, pb, pa}, out2, 0.01f, r2, error));
    CHECK(r1.read == 85);
    CHECK(r1.duplicates == 10);
    CHECK(r1.written == 75);
    CHECK(r2.written == 75);
    CHECK(bytes(out1) == bytes(out2));
    // The merged file keeps the scene key and every distinct record.
    Cache merged;
    uint64_t key = 0;
    REQUIRE(merged.load(out1, &error, 0x77, &key));
    CHECK(key == 0x77);
    CHECK(merged.size() == 75);
    // A record moved a little (1e-4 of its R_i) is still a duplicate; one moved 0.05 apart is
    // a record of its own.
    Cache near;
    floorRecords(near, 0, 1);
    Record moved = near.record(0);
    moved.P.x += 1e-4f * moved.R.load();
    Cache shifted;
    shifted.add(moved);
    Record far = near.record(0);
    far.P.x += 0.05f;
    shifted.add(far);
    const std::string ps = path("merge_s");
    REQUIRE(shifted.save(ps, &error, 0x77));
    MergeResult r3;
    REQUIRE(mergeCacheFiles({pa, ps}, out1, 0.01f, r3, error));
    CHECK(r3.duplicates == 1);
    CHECK(r3.written == 41);
    // Files of another world are refused, and nothing is written.
    REQUIRE(c.save(pc, &error, 0x78));
    std::filesystem::remove(out2);
    MergeResult r4;
    CHECK_FALSE(mergeCacheFiles({pa, pc}, out2, 0.01f, r4, error));
    CHECK(error.find("another world") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(out2));
    for (const auto& p : {pa, pb, pc, ps, out1}) std::filesystem::remove(p);
}
