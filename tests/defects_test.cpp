// Defects of our own renders that a comparison with Aqsis showed (issue 20), each measured
// against what the scene must give.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "tests/support/render.h"

using namespace reyes;
using namespace reyes::test;

TEST_CASE("a matte sphere under a light along the view axis is Kd N.L to 0.1% at p99.9",
          "[render][defects][accuracy]") {
    // Orthographic, 201 x 201 over [-1.1, 1.1], 4 x 4 samples, box filter: a pixel holds the
    // mean of Kd sqrt(1 - r^2) over its area (N.L = n_z for a light along +z). Interior pixels
    // (their corners within r < 0.9, where N.L changes by at most 5% across a pixel) are
    // compared with the mean over the pixel taken on a fine grid. Two causes put this at 0.6%
    // before: flat micropolygons (a staircase in each pixel; smooth shading is the default now)
    // and the jitter's noise on a smooth gradient (antithetic jitter cancels its linear part).
    const int res = 201;
    const float half = 1.1f, kd = 0.8f;
    Rendered r = render("Format 201 201 1\nPixelSamples 4 4\nPixelFilter \"box\" 1 1\n"
                        "ScreenWindow -1.1 1.1 -1.1 1.1\nProjection \"orthographic\"\n"
                        "Translate 0 0 5\nWorldBegin\n"
                        "LightSource \"distantlight\" 1 \"from\" [0 0 0] \"to\" [0 0 1]\n"
                        "Surface \"matte\" \"Kd\" [0.8] \"Ka\" [0]\nSphere 1 -1 1 360\nWorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    const float w = 2 * half / float(res);
    std::vector<double> errors;
    double worst = 0;
    for (int y = 0; y < res; ++y)
        for (int x = 0; x < res; ++x) {
            const float x0 = -half + w * float(x), y0 = half - w * float(y + 1);
            bool inside = true;
            for (int c = 0; c < 4; ++c) {
                float cx = x0 + w * float(c & 1), cy = y0 + w * float(c >> 1);
                inside = inside && cx * cx + cy * cy < 0.9f * 0.9f;
            }
            if (!inside) continue;
            double expected = 0;
            const int fine = 16;
            for (int j = 0; j < fine; ++j)
                for (int i = 0; i < fine; ++i) {
                    double px = x0 + w * (i + 0.5) / fine, py = y0 + w * (j + 0.5) / fine;
                    expected += kd * std::sqrt(std::max(0.0, 1 - px * px - py * py));
                }
            expected /= fine * fine;
            const double e = std::fabs(r.image().pixel(x, y)[kR] - expected) / expected;
            errors.push_back(e);
            worst = std::max(worst, e);
        }
    REQUIRE(errors.size() > 15000);
    std::sort(errors.begin(), errors.end());
    const double p999 = errors[size_t(0.999 * double(errors.size() - 1))];
    const double median = errors[errors.size() / 2];
    INFO("pixels " << errors.size() << " median " << median << " p99.9 " << p999 << " worst " << worst);
    CHECK(p999 < 0.001);
    CHECK(median < 0.0002);
}

TEST_CASE("ray-traced shadows from a concave crease are not blocked by the face beside",
          "[render][defects][shadows]") {
    // A back wall and the ceiling meeting it (edge-on to an orthographic camera), lit by a
    // point light in front of them: nothing shadows the wall, so with ray-traced shadows it
    // must be as bright as without. Its top row had a dashed dark line: shadow rays from
    // grid points on the crease met the ceiling at their origin (without the fix the worst
    // pixel there is 0.49 of its unshadowed value).
    auto wall = [](const std::string& shadows) {
        Rendered r = render(orthoCamera(64, 2) + "WorldBegin\n"
                            "LightSource \"pointlight\" 1 \"from\" [0 0.9 -0.5] \"intensity\" [1] " +
                            shadows + "\nSurface \"matte\"\n"
                            "Polygon \"P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0]\n"   // back wall
                            "Polygon \"P\" [-1 1 0  1 1 0  1 1 -1  -1 1 -1]\n"   // ceiling, y = 1
                            "WorldEnd\n");
        INFO(r.diagnostics);
        REQUIRE(r.errors == 0);
        return r;
    };
    Rendered shadowed = wall("\"shadowname\" [\"raytrace\"]"), lit = wall("");
    int dark = 0;
    double worst = 1;
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 64; ++x) {
            const double ratio = shadowed.channel(0, x, y, kR) / lit.channel(0, x, y, kR);
            worst = std::min(worst, ratio);
            if (ratio < 0.99) ++dark;
        }
    INFO("darkest pixel of the top rows: " << worst << " of its unshadowed value");
    CHECK(dark == 0);
}

TEST_CASE("geometry across the near clipping plane renders where it lies beyond it",
          "[defects][render]") {
    // Issue 20 (bike.rib): a floor running from behind the camera far ahead, under a near
    // clipping plane at 1. Pieces across the clipping plane (not the eye plane) were eye-split
    // and left out ("2159 pieces still crossed the eye plane"), leaving a band of floor out.
    // Rows whose ray meets the floor (0.5 below the eye) beyond depth 1 show it: screen y
    // above -0.5, with fov 90 over a square image; those nearer are clipped.
    Rendered r = render("Format 64 64 1\nPixelSamples 2 2\nClipping 1 1000\n"
                        "Projection \"perspective\" \"fov\" [90]\nWorldBegin\nSurface \"constant\"\n"
                        "Polygon \"P\" [-50 -0.5 -10  50 -0.5 -10  50 -0.5 200  -50 -0.5 200]\n"
                        "WorldEnd\n");
    REQUIRE(r.errors == 0);
    CHECK(r.diagnostics.find("eye plane") == std::string::npos);
    // Pixel row y covers screen y from 1 - 2 y / 64 down: row 46 is y = -0.47..-0.44.
    for (int x = 0; x < 64; x += 9) {
        CHECK(r.channel(0, x, 46, kA) == Approx(1));
        CHECK(r.channel(0, x, 40, kA) == Approx(1));
        CHECK(r.channel(0, x, 50, kA) == Approx(0));  // y = -0.59..-0.56: nearer than 1
    }
}

TEST_CASE("a lone sphere does not occlude itself at its silhouette", "[defects][render][trace]") {
    // Issue 20: brute-force occlusion() on a lone sphere (trace tessellation 0.02, 64 samples,
    // 256x256) had one silhouette pixel at 0.979 instead of 1: rays leaving grazing points
    // hit the sphere's own coarse tessellation. Nothing else is there: 1 - occlusion is 1.
    // (The outward normal: with faceforward, the grid points just beyond the silhouette turn
    // their hemisphere into the sphere; docs/raytrace.md.)
    TempDir dir("occlusion");
    dir.write("unoccluded.sl", "surface unoccluded(float samples = 64) {\n"
                               "    normal Nn = normalize(N);\n"
                               "    Oi = 1;\n    Ci = 1 - occlusion(P, Nn, samples);\n}\n");
    Rendered r = render("Option \"searchpath\" \"shader\" [\"" + dir.path.string() + ":@\"]\n"
                        "Format 256 256 1\nPixelSamples 4 4\nProjection \"perspective\" \"fov\" [30]\n"
                        "Translate 0 0 4\nWorldBegin\nAttribute \"trace\" \"float tessellation\" [0.02]\n"
                        "Surface \"unoccluded\"\nSphere 0.9 -0.9 0.9 360\nWorldEnd\n");
    REQUIRE(r.errors == 0);
    float worst = 1;
    int wx = -1, wy = -1, covered = 0;
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 256; ++x) {
            float a = r.channel(0, x, y, kA);
            if (a < 0.01f) continue;  // unpremultiplied below: too little coverage to judge
            ++covered;
            float v = r.channel(0, x, y, kR) / a;
            if (v < worst) worst = v, wx = x, wy = y;
        }
    CAPTURE(wx, wy, covered);
    CHECK(covered > 10000);
    CHECK(worst > 0.995f);
}

TEST_CASE("displacement beyond its declared bound loses the same pieces on any number of threads",
          "[defects][render][displacement]") {
    // Aqsis's vase.rib: grid pieces displaced past Attribute "displacementbound" into buckets
    // left of or above the one dicing them were lost where those buckets had finished, which
    // depended on the threads (100-105 pieces from run to run, and the image with them). Now
    // they are lost there whichever: the same image and count on 1 and 2 threads.
    TempDir dir("overflow");
    dir.write("swell.sl",
              "displacement swell(float Km = 0.25) {\n"
              "    P += Km * normalize(N) * (0.5 + 0.5 * sin(20 * xcomp(P)));\n"
              "    N = calculatenormal(P);\n}\n");
    const std::string rib =
        "Option \"searchpath\" \"shader\" [\"" + dir.path.string() +
        ":@\"]\n"
        "Format 96 96 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [40]\n"
        "Translate 0 0 4\nWorldBegin\nAttribute \"displacementbound\" \"sphere\" [0.01]\n"
        "Displacement \"swell\"\nSurface \"matte\"\n"
        "LightSource \"distantlight\" 1\nSphere 0.9 -0.9 0.9 360\nWorldEnd\n";
    Rendered two = render(rib, 2), one = render(rib, 1);
    REQUIRE(two.errors == 0);
    REQUIRE(one.errors == 0);
    CHECK(two.diagnostics.find("fell outside their displacement") != std::string::npos);
    CHECK(two.diagnostics == one.diagnostics);  // the same count of lost pieces
    int differing = 0;
    for (int y = 0; y < 96; ++y)
        for (int x = 0; x < 96; ++x)
            for (int c = 0; c < 4; ++c)
                differing += two.channel(0, x, y, c) != one.channel(0, x, y, c);
    CHECK(differing == 0);
}
