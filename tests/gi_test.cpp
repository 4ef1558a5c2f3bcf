// Global illumination below the first bounce (book §4.3): emission at ray hits and bounces by
// path tracing, against furnaces whose answer is known in closed form.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "tests/support/render.h"

using reyes::test::render;
using reyes::test::supportShaders;

namespace {

// The camera at the centre of a closed cube whose inside is matte of albedo rho and glows
// with Ke (seen by rays through Attribute "irradiance" "color emission"): every point's
// radiance after n bounces is Ke (1 + rho + ... + rho^n), and Ke / (1 - rho) with all of them.
// (Flat walls: a curved one's coarse tessellation lets grazing rays slip out between it and
// the true surface, 2 error / radius of them, 0.4% for a unit sphere.) The camera sees the
// front wall; the others are seen by rays alone.
std::string furnace(float rho, float ke, int bounces, int pathtrace, const std::string& extra = "",
                    float maxerror = 0) {
    char buf[2000];
    std::snprintf(buf, sizeof buf,
                  "Option \"searchpath\" \"shader\" [\"%s:@\"]\n%s"
                  "Format 16 16 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [60]\n"
                  "WorldBegin\n"
                  "Attribute \"irradiance\" \"color emission\" [%g %g %g]\n"
                  "Color [%g %g %g]\nSides 2\n"
                  "Surface \"glowmatte\" \"Ke\" [%g %g %g] \"samples\" [64] \"bounces\" [%d] "
                  "\"pathtrace\" [%d] \"maxerror\" [%g]\n"
                  "Polygon \"P\" [-1 -1 1  1 -1 1  1 1 1  -1 1 1]\n"
                  "Attribute \"visibility\" \"int camera\" [0]\n"
                  "Polygon \"P\" [-1 -1 -1  1 -1 -1  1 1 -1  -1 1 -1]\n"
                  "Polygon \"P\" [-1 -1 -1  -1 1 -1  -1 1 1  -1 -1 1]\n"
                  "Polygon \"P\" [1 -1 -1  1 1 -1  1 1 1  1 -1 1]\n"
                  "Polygon \"P\" [-1 -1 -1  1 -1 -1  1 -1 1  -1 -1 1]\n"
                  "Polygon \"P\" [-1 1 -1  1 1 -1  1 1 1  -1 1 1]\nWorldEnd\n",
                  supportShaders().c_str(), extra.c_str(), ke, ke, ke, rho, rho, rho, ke, ke, ke,
                  bounces, pathtrace, maxerror);
    return buf;
}

double meanRed(const reyes::test::Rendered& r) {
    const auto& f = r.image();
    return r.sum(0) / double(f.width() * f.height());
}

}  // namespace

TEST_CASE("a glowing furnace's light by paths is the closed form's", "[gi]") {
    const float rho = 0.5f, ke = 0.2f;
    for (int bounces : {1, 3}) {
        // Exact: below the third bounce nothing is random in a furnace (every direction brings
        // the same light), so the truncated series comes out to rounding.
        auto r = render(furnace(rho, ke, bounces, 1));
        INFO(r.diagnostics);
        REQUIRE(r.errors == 0);
        double expected = 0;
        for (int k = 0; k <= bounces; ++k) expected += ke * std::pow(rho, k);
        std::printf("furnace by paths, %d bounces: %.5f (closed form %.5f)\n", bounces, meanRed(r),
                    expected);
        CHECK(std::fabs(meanRed(r) - expected) < 1e-3 * expected);
    }
    // Deep paths end by Russian roulette (each going on with probability rho): unbiased, so
    // the mean over the image is the series to within its noise.
    auto deep = render(furnace(rho, ke, 40, 1));
    REQUIRE(deep.errors == 0);
    const double all = ke / (1 - rho) * (1 - std::pow(rho, 41));
    std::printf("furnace by paths, 40 bounces: %.5f (closed form %.5f)\n", meanRed(deep), all);
    CHECK(std::fabs(meanRed(deep) - all) < 3e-3 * all);
}

TEST_CASE("caches and paths agree on a furnace's bounces", "[gi]") {
    // The deeper levels' caches (§4.3.2) against paths: the same three bounces.
    auto cached = render(furnace(0.5f, 0.2f, 3, 0, "", -1));
    auto paths = render(furnace(0.5f, 0.2f, 3, 1));
    REQUIRE(cached.errors == 0);
    REQUIRE(paths.errors == 0);
    CHECK(std::fabs(meanRed(cached) - meanRed(paths)) < 5e-3 * meanRed(paths));
    // Option "icache" "string secondary" ["pathtrace"] picks paths for calls that do not say.
    auto byOption = render(
        furnace(0.5f, 0.2f, 3, 1, "Option \"icache\" \"string secondary\" [\"pathtrace\"]\n"));
    REQUIRE(byOption.errors == 0);
    CHECK(meanRed(byOption) == Approx(meanRed(paths)).epsilon(1e-6));
}

TEST_CASE("a surface whose shader reads no light glows at ray hits", "[gi]") {
    // A plane inside a sphere shaded "constant" with Cs 0.3: its every hemisphere ray hits the
    // sphere, which sends its Ci (0.3) and reflects nothing, so E / pi = 0.3.
    const std::string rib =
        "Option \"searchpath\" \"shader\" [\"" + supportShaders() +
        ":@\"]\n"
        "Format 16 16 1\nProjection \"perspective\" \"fov\" [40]\nTranslate 0 0 3\n"
        "WorldBegin\n"
        "LightSource \"pointlight\" 1 \"from\" [0 0 -1] \"intensity\" [5]\n"
        "AttributeBegin\n  Color [0.3 0.3 0.3]\n  Sides 2\n  Surface \"constant\"\n"
        "  Sphere 20 -20 20 360\nAttributeEnd\n"
        "Color [1 1 1]\nSurface \"indirectonly\" \"samples\" [64] \"maxerror\" [0]\n"
        "Polygon \"P\" [-5 -5 0  5 -5 0  5 5 0  -5 5 0]\nWorldEnd\n";
    auto r = render(rib);
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    std::printf("plane in a constant sphere: %.5f (0.3)\n", meanRed(r));
    CHECK(std::fabs(meanRed(r) - 0.3) < 1e-3);
}
