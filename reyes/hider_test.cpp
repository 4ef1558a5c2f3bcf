// The sample buffer without a render: grids placed by hand in raster space, sampled, resolved
// with a box filter, so coverage and depth order are known exactly.
#include "reyes/hider.h"

#include <catch2/catch.hpp>

#include "reyes/camera.h"
#include "reyes/filters.h"
#include "reyes/options.h"

using namespace reyes;

namespace {

// A one-micropolygon grid over raster [x0, x1] x [y0, y1] at depth z, of colour c.
ShadedGrid quad(float x0, float y0, float x1, float y1, float z, Vec3 c, const Camera& camera,
                uint64_t key) {
    ShadedGrid g;
    g.nu = g.nv = 1;
    g.times = {camera.shutterOpen()};
    g.pos = {Vec3(x0, y0, z), Vec3(x1, y0, z), Vec3(x0, y1, z), Vec3(x1, y1, z)};
    g.C.assign(4, c);
    g.O.assign(4, Vec3(1.0f));
    g.skip = {0};
    g.zmin = g.zmax = z;
    g.key = key;
    for (const Vec3& p : g.pos) g.bound.extend(Vec2(p));
    prepareForSampling(g, camera);
    return g;
}

struct Image {
    int w = 8, h = 8;
    std::vector<float> px;  // R G B A Z per pixel
    const float* at(int x, int y) const { return &px[(size_t(y) * size_t(w) + size_t(x)) * 5]; }
};

}  // namespace

TEST_CASE("the sample buffer covers pixels by the samples inside a micropolygon", "[hider]") {
    RenderOptions o;
    o.xres = o.yres = 8;
    const Camera camera(o, MotionTransform());
    SampleBuffer buffer(camera, 0, 0, 8, 8, 1, 4, 4, true, 0, 1);
    HiderStats stats;
    // x from 0 to 2.5: pixels 0 and 1 covered, pixel 2 half (its samples are stratified in x).
    const ShadedGrid left = quad(0, 0, 2.5f, 8, 1.0f, Vec3(1, 0.5f, 0.25f), camera, 1);
    buffer.sample(left, stats);
    PixelFilter box;
    REQUIRE(box.set("box", 1, 1));
    Image image;
    buffer.resolve(box, SampleBuffer::DepthFilter::Min, image.px);
    REQUIRE(image.px.size() == 8 * 8 * 5);
    for (int y = 0; y < 8; ++y) {
        CHECK(image.at(0, y)[3] == 1.0f);
        CHECK(image.at(1, y)[0] == 1.0f);
        CHECK(image.at(1, y)[2] == 0.25f);
        CHECK(image.at(2, y)[3] == Approx(0.5f));
        CHECK(image.at(2, y)[1] == Approx(0.25f));  // premultiplied
        CHECK(image.at(3, y)[3] == 0.0f);
        CHECK(image.at(0, y)[4] == Approx(1.0f));
    }
    CHECK(stats.sampleHits == 8 * 2 * 16 + 8 * 8);  // two columns and a half, 16 samples a pixel
}

TEST_CASE("the nearest opaque micropolygon wins, whatever the order", "[hider]") {
    RenderOptions o;
    o.xres = o.yres = 8;
    const Camera camera(o, MotionTransform());
    const ShadedGrid near = quad(0, 0, 8, 8, 0.5f, Vec3(0, 0, 1), camera, 1);
    const ShadedGrid far = quad(0, 0, 8, 8, 2.0f, Vec3(1, 0, 0), camera, 2);
    PixelFilter box;
    REQUIRE(box.set("box", 1, 1));
    for (int order = 0; order < 2; ++order) {
        SampleBuffer buffer(camera, 0, 0, 8, 8, 1, 2, 2, true, 0, 7);
        HiderStats stats;
        buffer.sample(order == 0 ? near : far, stats);
        buffer.sample(order == 0 ? far : near, stats);
        Image image;
        buffer.resolve(box, SampleBuffer::DepthFilter::Min, image.px);
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x) {
                CHECK(image.at(x, y)[0] == 0.0f);
                CHECK(image.at(x, y)[2] == 1.0f);
                CHECK(image.at(x, y)[4] == Approx(0.5f));
            }
        // Behind the near quad everything is hidden; in front of it nothing is.
        CHECK(buffer.hidden(Box2{Vec2(1, 1), Vec2(6, 6)}, 1.0f));
        CHECK_FALSE(buffer.hidden(Box2{Vec2(1, 1), Vec2(6, 6)}, 0.25f));
    }
}
