// Visibility: opacity compositing, Matte, the depth filters, instancing, hidden-surface
// culling that never changes the image, surfaces across the eye plane, and thread-count
// independence.
#include <catch2/catch.hpp>

#include "tests/support/render.h"

using namespace reyes;
using namespace reyes::test;

namespace {

const char* kFullSquare = "Polygon \"P\" [-2 -2 0  2 -2 0  2 2 0  -2 2 0]\n";

}  // namespace

TEST_CASE("transparent surfaces composite front to back in either order", "[render][opacity]") {
    // Front: red, opacity 0.5 at z 4; back: blue, opacity 0.5 at z 6. Constant shading gives
    // Ci = Os Cs: C = 0.5 red + 0.5 * 0.5 blue, alpha = 0.5 + 0.5 * 0.5.
    const std::string front =
        "AttributeBegin\nTranslate 0 0 -1\nColor 1 0 0\nOpacity 0.5 0.5 0.5\n" +
        std::string(kFullSquare) + "AttributeEnd\n";
    const std::string back = "AttributeBegin\nTranslate 0 0 1\nColor 0 0 1\nOpacity 0.5 0.5 0.5\n" +
                             std::string(kFullSquare) + "AttributeEnd\n";
    for (const std::string& world : {front + back, back + front}) {
        Rendered r = render(orthoCamera(16, 2) + "WorldBegin\nSurface \"constant\"\n" + world +
                            "WorldEnd\n");
        REQUIRE(r.frames.size() == 1);
        for (int y = 0; y < 16; y += 5)
            for (int x = 0; x < 16; x += 5) {
                CHECK(r.channel(0, x, y, kR) == Approx(0.5).margin(1e-5));
                CHECK(r.channel(0, x, y, kG) == Approx(0).margin(1e-6));
                CHECK(r.channel(0, x, y, kB) == Approx(0.25).margin(1e-5));
                CHECK(r.channel(0, x, y, kA) == Approx(0.75).margin(1e-5));
            }
    }
}

TEST_CASE("Matte objects cut holes in what lies behind them", "[render][matte]") {
    // A matte square over the left half, in front of a red plane: black and transparent there.
    Rendered r = render(
        orthoCamera(20, 2) +
        "WorldBegin\nSurface \"constant\"\nColor 1 0 0\n"
        "AttributeBegin\nTranslate 0 0 1\n" +
        kFullSquare +
        "AttributeEnd\n"
        "AttributeBegin\nMatte 1\nPolygon \"P\" [-2 -2 0  0 -2 0  0 2 0  -2 2 0]\nAttributeEnd\n"
        "WorldEnd\n");
    REQUIRE(r.frames.size() == 1);
    for (int y = 0; y < 20; y += 3) {
        for (int x = 0; x < 10; ++x) {
            CHECK(r.channel(0, x, y, kA) == 0);
            CHECK(r.channel(0, x, y, kR) == 0);
        }
        for (int x = 10; x < 20; ++x) {
            CHECK(r.channel(0, x, y, kA) == Approx(1));
            CHECK(r.channel(0, x, y, kR) == Approx(1));
        }
    }
}

TEST_CASE("Hider depthfilter min, max, average and midpoint", "[render][depth]") {
    // A near square (z 4) over x < 0.01, a far plane (z 6) everywhere. Pixel 50 of 100 is cut
    // at its middle: with 4x4 stratified samples, 8 see z 4 and 8 see z 6.
    auto z = [](const std::string& filter, int x) {
        Rendered r =
            render(orthoCamera(100, 4, "Hider \"hidden\" \"depthfilter\" \"" + filter + "\"\n") +
                   "WorldBegin\nSurface \"constant\"\n"
                   "AttributeBegin\nTranslate 0 0 1\n" +
                   kFullSquare +
                   "AttributeEnd\n"
                   "AttributeBegin\nTranslate 0 0 -1\nPolygon \"P\" [-2 -2 0  0.01 -2 0  0.01 2 0  "
                   "-2 2 0]\nAttributeEnd\n"
                   "WorldEnd\n");
        REQUIRE(r.frames.size() == 1);
        return r.channel(0, x, 30, kZ);
    };
    CHECK(z("min", 50) == Approx(4));
    CHECK(z("max", 50) == Approx(6));
    CHECK(z("average", 50) == Approx(5));
    // Midpoint: halfway between the nearest two surfaces; the far plane alone where it is alone.
    CHECK(z("midpoint", 20) == Approx(5));
    CHECK(z("midpoint", 80) == Approx(6));
}

TEST_CASE("ObjectInstance renders the object again under the current transformation",
          "[render][instances]") {
    Rendered r = render(
        orthoCamera(200, 4) +
        "WorldBegin\nSurface \"constant\"\n"
        "ObjectBegin \"dot\"\nDisk 0 0.2 360\nObjectEnd\n"
        "TransformBegin\nTranslate -0.5 0 0\nObjectInstance \"dot\"\nTransformEnd\n"
        "TransformBegin\nTranslate 0.5 0 0\nObjectInstance \"dot\"\nTransformEnd\n"
        "TransformBegin\nTranslate 0 0.5 0\nScale 2 2 2\nObjectInstance \"dot\"\nTransformEnd\n"
        "WorldEnd\n");
    REQUIRE(r.frames.size() == 1);
    // Radius 20 px twice and 40 px once.
    double expected = kPi * (2 * 20.0 * 20.0 + 40.0 * 40.0);
    CHECK(std::fabs(r.sum(kA) - expected) / expected < 0.005);
    CHECK(r.channel(0, 50, 100, kA) == Approx(1));
    CHECK(r.channel(0, 150, 100, kA) == Approx(1));
    CHECK(r.channel(0, 100, 50, kA) == Approx(1));
}

TEST_CASE("hidden geometry is culled without changing a single pixel", "[render][hidden]") {
    const std::string camera =
        "Format 96 64 1\nPixelSamples 3 3\nProjection \"perspective\" \"fov\" [40]\nTranslate 0 0 "
        "6\n";
    const std::string front =
        "WorldBegin\nSurface \"plastic\"\nLightSource \"distantlight\" 1\n"
        "Sphere 2 -2 2 360\n";
    std::string behind;
    for (int i = 0; i < 12; ++i)
        behind += "AttributeBegin\nTranslate " + std::to_string(0.3 * (i % 4) - 0.45) + " " +
                  std::to_string(0.3 * (i / 4) - 0.3) +
                  " 4\nSphere 0.3 -0.3 0.3 360\n"
                  "Patch \"bicubic\" \"P\" [-0.5 -0.5 0 -0.2 -0.5 0 0.2 -0.5 0 0.5 -0.5 0 -0.5 "
                  "-0.2 0 -0.2 -0.2 0.3 "
                  "0.2 -0.2 0.3 0.5 -0.2 0 -0.5 0.2 0 -0.2 0.2 0.3 0.2 0.2 0.3 0.5 0.2 0 -0.5 0.5 "
                  "0 -0.2 0.5 0 0.2 0.5 0 "
                  "0.5 0.5 0]\nAttributeEnd\n";
    Rendered alone = render(camera + front + "WorldEnd\n");
    Rendered both = render(camera + front + behind + "WorldEnd\n");
    REQUIRE(alone.frames.size() == 1);
    REQUIRE(both.frames.size() == 1);
    CHECK(both.stats->get("reyes.hidden_surfaces") + both.stats->get("reyes.hidden_blocks") > 0);
    int differ = 0;
    const FrameBuffer &a = alone.image(), &b = both.image();
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x)
            for (int c = 0; c < a.channels(); ++c) differ += a.pixel(x, y)[c] != b.pixel(x, y)[c];
    CHECK(differ == 0);
}

TEST_CASE("a ground plane through the eye plane renders up to its horizon", "[render][eyeplane]") {
    // The camera 1 above an endless-looking plane (it reaches 100 ahead and 100 behind),
    // looking along it: with fov 90 over 100 rows the horizon is half a pixel below the
    // centre, so rows 51 and down are covered, rows 49 and up are empty.
    Rendered r = render(
        "Format 100 100 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [90]\n"
        "Translate 0 -1 0\nWorldBegin\nSurface \"constant\"\n"
        "Polygon \"P\" [-100 0 -100  100 0 -100  100 0 100  -100 0 100]\nWorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.frames.size() == 1);
    CHECK(r.diagnostics.find("eye splits") == std::string::npos);
    int wrong = 0;
    for (int y = 0; y < 100; ++y)
        for (int x = 0; x < 100; ++x) {
            float a = r.channel(0, x, y, kA);
            if (y >= 51 && a != 1.0f) ++wrong;
            if (y <= 49 && a != 0.0f) ++wrong;
        }
    CHECK(wrong == 0);
}

TEST_CASE("level of detail: the representation whose DetailRange holds the box's raster area",
          "[render][detail]") {
    // A unit box (Detail) drawn as a red sphere when small on screen, green when large. The
    // box is 2 x 2 in a 4-wide orthographic screen of 40 px: 400 px^2 at scale 1, 100 at 0.5.
    auto centre = [](float scale) {
        std::ostringstream rib;
        rib << orthoCamera(40, 2, "ScreenWindow -2 2 -2 2\n") << "WorldBegin\nSurface \"constant\"\n"
            << "Scale " << scale << " " << scale << " " << scale << "\n"
            << "AttributeBegin\nDetail [-1 1 -1 1 -1 1]\n"
            << "DetailRange [0 0 200 300]\nColor [1 0 0]\nSphere 1 -1 1 360\n"
            << "DetailRange [200 300 1e38 1e38]\nColor [0 1 0]\nSphere 1 -1 1 360\n"
            << "AttributeEnd\nWorldEnd\n";
        Rendered r = render(rib.str());
        INFO(r.diagnostics);
        REQUIRE(r.errors == 0);
        CHECK(r.diagnostics.find("Detail") == std::string::npos);  // no "ignored" warning
        return Vec3(r.channel(0, 20, 20, kR), r.channel(0, 20, 20, kG), r.channel(0, 20, 20, kB));
    };
    CHECK(centre(1.0f) == Vec3(0, 1, 0));
    CHECK(centre(0.5f) == Vec3(1, 0, 0));
}
