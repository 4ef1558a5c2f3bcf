// Bucket placement without a render: which buckets a raster box reaches.
#include "reyes/bucket_grid.h"

#include <catch2/catch.hpp>
#include <limits>

using namespace reyes;

namespace {
// 4 x 3 buckets of 16 x 16 pixels from pixel (0, 0), a margin of 1 pixel (a 2-wide filter).
const BucketGrid kGrid{0, 0, 16, 16, 4, 3, 1};

bool reach(float x0, float y0, float x1, float y1, int& i0, int& j0, int& i1, int& j1) {
    return kGrid.range(Box2{Vec2(x0, y0), Vec2(x1, y1)}, i0, j0, i1, j1);
}
}  // namespace

TEST_CASE("a raster box reaches the buckets whose samples it may cover", "[buckets]") {
    int i0, j0, i1, j1;
    // Inside the first bucket, clear of its margin's reach into the next.
    REQUIRE(reach(0.5f, 0.5f, 14.5f, 3, i0, j0, i1, j1));
    CHECK((i0 == 0 && i1 == 0 && j0 == 0 && j1 == 0));
    // Within a pixel of the edge: the next bucket samples pixel 15 too (its margin).
    REQUIRE(reach(0.5f, 0.5f, 15.2f, 3, i0, j0, i1, j1));
    CHECK((i0 == 0 && i1 == 1));
    // Just across the edge, and the first bucket's margin still reaches it.
    REQUIRE(reach(16.5f, 20, 17, 21, i0, j0, i1, j1));
    CHECK((i0 == 0 && i1 == 1 && j0 == 1 && j1 == 1));
    // Larger than the image: every bucket, clamped.
    REQUIRE(reach(-100, -100, 1000, 1000, i0, j0, i1, j1));
    CHECK((i0 == 0 && i1 == 3 && j0 == 0 && j1 == 2));
}

TEST_CASE("a raster box off the image or made of NaN reaches no bucket", "[buckets]") {
    int i0, j0, i1, j1;
    CHECK_FALSE(reach(70, 5, 80, 6, i0, j0, i1, j1));   // right of the 64 pixels
    CHECK_FALSE(reach(5, -20, 6, -2, i0, j0, i1, j1));  // above, beyond the margin
    CHECK(reach(5, -20, 6, -0.5f, i0, j0, i1, j1));     // above, within the margin
    const float nan = std::numeric_limits<float>::quiet_NaN();
    CHECK_FALSE(reach(nan, 0, nan, 4, i0, j0, i1, j1));
}
