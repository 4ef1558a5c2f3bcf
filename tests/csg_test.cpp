// Solid modelling (RISpec 3.2 §5.8): a sphere A and a smaller sphere B in front of it combined
// by union, intersection and difference, seen along the axis through both centres.
#include <catch2/catch.hpp>
#include <cmath>

#include "tests/support/render.h"

using namespace reyes;
using namespace reyes::test;

namespace {

// A (green, radius 0.6 at the origin) and B (red, radius 0.4, 0.5 nearer the camera and 0.35
// to the right), one sided, in a SolidBegin `op` block (empty: no CSG).
Rendered solids(const std::string& op) {
    std::string a = "SolidBegin \"primitive\"\nColor [0 1 0]\nSphere 0.6 -0.6 0.6 360\nSolidEnd\n";
    std::string b = "SolidBegin \"primitive\"\nColor [1 0 0]\nTranslate 0.35 0 -0.5\nSphere 0.4 -0.4 0.4 360\nSolidEnd\n";
    std::string world = op.empty() ? "Color [0 1 0]\nSphere 0.6 -0.6 0.6 360\nColor [1 0 0]\n"
                                     "Translate 0.35 0 -0.5\nSphere 0.4 -0.4 0.4 360\n"
                                   : "SolidBegin \"" + op + "\"\n" + a + b + "SolidEnd\n";
    return render(orthoCamera(40, 2) + "WorldBegin\nSides 1\nSurface \"constant\"\n" + world + "WorldEnd\n");
}

}  // namespace

TEST_CASE("CSG shows each solid's surfaces where the combined solid begins", "[render][csg]") {
    // Pixel centres (orthographic, 20 pixels a unit): x = -0.375 A only, x = 0.225 both,
    // x = 0.675 B only, on the row y = -0.025. Depths: a sphere's front or back at the pixel
    // centre (the min depth filter may take a sample nearer by a little).
    const int aOnly = 12, both = 24, bOnly = 33, row = 20;
    const double x = 0.225, y = -0.025;
    const double bHalf = std::sqrt(0.16 - (x - 0.35) * (x - 0.35) - y * y);
    const double aHalf = std::sqrt(0.36 - x * x - y * y);
    auto depth = [](const Rendered& r, int x) { return r.channel(0, x, row, kZ); };
    SECTION("no CSG: the nearer surface") {
        Rendered r = solids("");
        REQUIRE(r.errors == 0);
        CHECK(r.channel(0, aOnly, row, kG) == Approx(1));
        CHECK(r.channel(0, both, row, kR) == Approx(1));
        CHECK(r.channel(0, bOnly, row, kR) == Approx(1));
    }
    SECTION("union: the same from outside") {
        Rendered r = solids("union");
        REQUIRE(r.errors == 0);
        CHECK(r.channel(0, aOnly, row, kG) == Approx(1));
        CHECK(r.channel(0, both, row, kR) == Approx(1));
        CHECK(depth(r, both) == Approx(5 - 0.5 - bHalf).margin(0.02));
        CHECK(r.channel(0, bOnly, row, kR) == Approx(1));
    }
    SECTION("intersection: A's front inside B, nothing outside either") {
        Rendered r = solids("intersection");
        REQUIRE(r.errors == 0);
        CHECK(r.channel(0, aOnly, row, kA) == Approx(0));
        CHECK(r.channel(0, both, row, kG) == Approx(1));
        CHECK(r.channel(0, both, row, kR) == Approx(0));
        CHECK(depth(r, both) == Approx(5 - aHalf).margin(0.02));
        CHECK(r.channel(0, bOnly, row, kA) == Approx(0));
    }
    SECTION("difference: B's far side (a back face, kept under Sides 1) as the cavity's floor") {
        Rendered r = solids("difference");
        REQUIRE(r.errors == 0);
        CHECK(r.channel(0, aOnly, row, kG) == Approx(1));
        CHECK(r.channel(0, both, row, kR) == Approx(1));
        CHECK(r.channel(0, both, row, kG) == Approx(0));
        CHECK(depth(r, both) == Approx(5 - 0.5 + bHalf).margin(0.02));
        CHECK(r.channel(0, bOnly, row, kA) == Approx(0));
    }
}
