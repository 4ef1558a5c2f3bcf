// Ray-traced shading in REYES renders, against answers known in closed form: ray-traced
// shadows, area light intensities, gather, transmission, interior and exterior volumes. (The
// penumbra, occlusion beside a wall, the mirror and thread independence are data-driven
// image tests in tests/render/.)
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "tests/support/render.h"

using namespace reyes;
using reyes::test::render;
using reyes::test::TempDir;

namespace {

// A camera-facing receiver at depth 10 filling an orthographic view of [-w, w] x [-h, h].
std::string orthoView(int xres, int yres, float w, float h) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "Format %d %d 1\nProjection \"orthographic\"\nScreenWindow %g %g %g %g\n"
                  "PixelFilter \"box\" 1 1\n",
                  xres, yres, -w, w, -h, h);
    return buf;
}

// The integral of cos(light) cos(receiver) / d^2 over the rectangle [0, X] x [0, Y] of a plane
// at height h above the receiving point, parallel to it (signed: odd in X and in Y).
double corner(double X, double Y, double h) {
    X /= h;
    Y /= h;
    double a = std::sqrt(X * X + 1), b = std::sqrt(Y * Y + 1);
    return 0.5 * (X / a * std::atan(Y / a) + Y / b * std::atan(X / b));
}
// The same over [x0, x1] x [y0, y1], seen from (px, py).
double rectangle(double x0, double x1, double y0, double y1, double px, double py, double h) {
    if (x1 <= x0 || y1 <= y0) return 0;
    return corner(x1 - px, y1 - py, h) - corner(x0 - px, y1 - py, h) -
           corner(x1 - px, y0 - py, h) + corner(x0 - px, y0 - py, h);
}

// The RMS difference between a 40 x 4 image of [-2, 2] x [-0.2, 0.2] and `want(d, channel)`,
// d the signed distance of the pixel centre from the line x = 0 (the pixels on it left out),
// over the given channels.
template <class Want>
double profileError(const reyes::test::Rendered& r, std::initializer_list<int> channels, Want want) {
    double sum2 = 0;
    int n = 0;
    for (int x = 0; x < 40; ++x) {
        const double px = -2 + (x + 0.5) * 0.1;
        if (std::fabs(px) < 0.1) continue;
        for (int y = 0; y < 4; ++y)
            for (int c : channels) {
                const double d = r.channel(0, x, y, c) - want(px, c);
                sum2 += d * d;
                ++n;
            }
    }
    return std::sqrt(sum2 / n);
}

}  // namespace

TEST_CASE("an area light's intensity is the whole light's, as a point light's is", "[trace][arealight]") {
    // BMRT's convention: the light's samples are averaged, so a square of side a and
    // "intensity" I glows with radiance I / a^2, and the irradiance at height h below its
    // centre is I / a^2 times the integral of cos cos / d^2 over it: I / h^2 for a small one.
    for (double side : {0.2, 1.0, 3.0}) {
        char light[512];
        const double a = side / 2;
        std::snprintf(light, sizeof light,
                      "AttributeBegin\n"
                      "  Attribute \"visibility\" \"camera\" [0]\n"
                      "  AreaLightSource \"arealight\" 1 \"intensity\" [2] \"samples\" [256]\n"
                      "  Polygon \"P\" [%g %g 9  %g %g 9  %g %g 9  %g %g 9]\n"
                      "AttributeEnd\n",
                      -a, -a, a, -a, a, a, -a, a);
        auto r = render(orthoView(8, 8, 0.04f, 0.04f) + "PixelSamples 2 2\nWorldBegin\n" + light +
                        "Illuminate 1 1\nSurface \"matte\" \"Ka\" [0] \"Kd\" [1]\n"
                        "Polygon \"P\" [-5 -5 10  5 -5 10  5 5 10  -5 5 10]\nWorldEnd\n");
        INFO(r.diagnostics);
        REQUIRE(r.errors == 0);
        const double got = r.sum(0) / 64.0, want = 2 / (side * side) * rectangle(-a, a, -a, a, 0, 0, 1);
        std::printf("square area light of side %g, intensity 2, at height 1: irradiance %.4f, "
                    "analytic %.4f\n", side, got, want);
        CHECK(got == Approx(want).epsilon(0.01));
    }
    // Seen from the side it lights, the shape glows with that radiance, I / a^2.
    auto glow = render(orthoView(8, 8, 0.04f, 0.04f) + "WorldBegin\nSurface \"constant\"\nColor [0 0 0]\n"
                       "AreaLightSource \"arealight\" 1 \"intensity\" [2]\n"
                       "Polygon \"P\" [-1 -1 9  -1 1 9  1 1 9  1 -1 9]\nWorldEnd\n");
    INFO(glow.diagnostics);
    CHECK(glow.channel(0, 4, 4, 0) == Approx(2.0 / 4).epsilon(1e-4));
}

TEST_CASE("ray-traced shadows from distant and point lights fall where they should",
          "[trace][shadow]") {
    // An occluder over x < 0.2 at depth 9, a receiver at depth 10; lights along the view.
    const std::string world =
        "AttributeBegin\n  Attribute \"visibility\" \"camera\" [0]\n"
        "  Polygon \"P\" [-5 -5 9  0.2 -5 9  0.2 5 9  -5 5 9]\nAttributeEnd\n"
        "Surface \"matte\" \"Ka\" [0] \"Kd\" [1]\n"
        "Polygon \"P\" [-5 -5 10  5 -5 10  5 5 10  -5 5 10]\nWorldEnd\n";
    auto lit = [&](const std::string& light) {
        return render(orthoView(40, 4, 1, 0.1f) + "PixelSamples 2 2\nWorldBegin\n" + light +
                      " \"shadowname\" [\"raytrace\"]\n" + world);
    };
    SECTION("distant") {
        auto r = lit("LightSource \"distantlight\" 1 \"from\" [0 0 0] \"to\" [0 0 1]");
        INFO(r.diagnostics);
        REQUIRE(r.errors == 0);
        // Pixel i covers x in [-1 + i/20, -1 + (i+1)/20]: the edge x = 0.2 is between 23 and 24.
        for (int x = 0; x < 40; ++x) {
            float v = r.channel(0, x, 2, 0);
            if (x <= 22) CHECK(v == Approx(0.0f).margin(1e-6));
            if (x >= 25) CHECK(v == Approx(1.0f).epsilon(1e-4));
        }
    }
    SECTION("point") {
        // From depth 5 the edge x = 0.2 at depth 9 shadows x < 0.2 * 5 / 4 = 0.25 at depth 10.
        auto r = lit("LightSource \"pointlight\" 1 \"from\" [0 0 5] \"intensity\" [25]");
        INFO(r.diagnostics);
        REQUIRE(r.errors == 0);
        for (int x = 0; x < 40; ++x) {
            float v = r.channel(0, x, 2, 0);
            float px = -1 + (x + 0.5f) / 20;
            float d2 = px * px + 25, want = 25 / d2 * (5 / std::sqrt(d2));
            if (x <= 23) CHECK(v == Approx(0.0f).margin(1e-6));
            if (x >= 26) CHECK(v == Approx(want).epsilon(0.01));
        }
    }
}

TEST_CASE("gather runs its body for the rays that hit and else for the others", "[trace][gather]") {
    // A constant-coloured half-plane over x < 0, one unit in front of the receiver: from the
    // receiver at x = d the rays hit it with the probability (1 - d / sqrt(d^2 + 1)) / 2 for
    // d > 0 (the wall's form factor: the same rays), and 1 - that for d < 0.
    TempDir dir("gather");
    dir.write("gathertest.sl",
              "surface gathertest(float samples = 256) {\n"
              "    color sum = 0, hitColour = 0;\n"
              "    float len = 0;\n"
              "    normal Nf = faceforward(normalize(N), I);\n"
              "    gather(\"illuminance\", P, Nf, PI / 2, samples, \"surface:Ci\", hitColour,\n"
              "           \"ray:length\", len) {\n"
              "        sum += hitColour;\n"
              "    } else {\n"
              "        sum += color(0, 0, 1);\n"
              "    }\n"
              "    Ci = sum / samples;\n"
              "}\n");
    auto r = render("Option \"searchpath\" \"shader\" [\"" + dir.path.string() + ":@\"]\n" +
                    orthoView(40, 4, 2, 0.2f) + "PixelSamples 2 2\nWorldBegin\n"
                    "AttributeBegin\n  Attribute \"visibility\" \"camera\" [0]\n"
                    "  Surface \"constant\"\n  Color [1 0 0]\n"
                    "  Polygon \"P\" [-100 -100 9  0 -100 9  0 100 9  -100 100 9]\nAttributeEnd\n"
                    "Surface \"gathertest\"\n"
                    "Polygon \"P\" [-5 -5 10  5 -5 10  5 5 10  -5 5 10]\nWorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    // Red: the fraction of rays that hit; blue: the fraction that missed.
    const double rms = profileError(r, {0, 2}, [](double px, int c) {
        const double d = std::fabs(px), f = 0.5 * (1 - d / std::sqrt(d * d + 1));
        const double hitFraction = px > 0 ? f : 1 - f;
        return c == 0 ? hitFraction : 1 - hitFraction;
    });
    std::printf("gather beside a half-plane: RMS error %.4f (256 rays a point)\n", rms);
    CHECK(rms < 0.01);
}

TEST_CASE("transmission \"Os\" dims shadows by the occluder's opacity", "[trace][shadow]") {
    auto r = render(orthoView(40, 4, 1, 0.1f) + "PixelSamples 2 2\nWorldBegin\n"
                    "LightSource \"distantlight\" 1 \"from\" [0 0 0] \"to\" [0 0 1] "
                    "\"shadowname\" [\"raytrace\"]\n"
                    "AttributeBegin\n  Attribute \"visibility\" \"camera\" [0] "
                    "\"string transmission\" [\"Os\"]\n  Opacity [0.25 0.5 0.75]\n"
                    "  Polygon \"P\" [-5 -5 9  0 -5 9  0 5 9  -5 5 9]\nAttributeEnd\n"
                    "AttributeBegin\n  Attribute \"visibility\" \"camera\" [0] "
                    "\"string transmission\" [\"transparent\"]\n"
                    "  Polygon \"P\" [0 -5 9  5 -5 9  5 5 9  0 5 9]\nAttributeEnd\n"
                    "Surface \"matte\" \"Ka\" [0] \"Kd\" [1]\n"
                    "Polygon \"P\" [-5 -5 10  5 -5 10  5 5 10  -5 5 10]\nWorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    // shadow() is the mean blocked fraction: 1 - (0.75 + 0.5 + 0.25) / 3 = 0.5 of it.
    CHECK(r.channel(0, 5, 2, 0) == Approx(0.5f).epsilon(1e-4));
    CHECK(r.channel(0, 35, 2, 0) == Approx(1.0f).epsilon(1e-4));
}

TEST_CASE("Interior and Exterior shaders attenuate traced rays by the side they leave into",
          "[trace][volume]") {
    // A mirror and a see-through surface at depth 10 facing the camera (wound so that their
    // normal points at it), constant walls 15 units in front and behind: reflected rays run 15
    // units along the surface's normal (the Exterior), straight-through rays 15 units against
    // it (the Interior).
    TempDir dir("volumes");
    dir.write("straight.sl",
              "surface straight() {\n"
              "    if (Ng . I > 0) Ci = color(0, 0, 1);  // it must face the camera\n"
              "    else Ci = trace(P, normalize(I));\n"
              "}\n");
    auto scene = [&](const std::string& surface, const std::string& volumes) {
        return render("Option \"searchpath\" \"shader\" [\"" + dir.path.string() + ":@\"]\n" +
                      orthoView(8, 8, 1, 1) + "WorldBegin\n"
                      "AttributeBegin\n  Surface \"constant\"\n  Color [0.2 0.4 0.8]\n"
                      "  Polygon \"P\" [-50 -50 -5  50 -50 -5  50 50 -5  -50 50 -5]\n"
                      "  Polygon \"P\" [-50 -50 25  50 -50 25  50 50 25  -50 50 25]\n"
                      "AttributeEnd\n" + volumes + surface +
                      "Polygon \"P\" [-5 -5 10  -5 5 10  5 5 10  5 -5 10]\nWorldEnd\n");
    };
    const float wall[3] = {0.2f, 0.4f, 0.8f};
    auto fogged = [&](int c, const float background[3], float distance) {
        const float d = 1 - std::exp(-15.0f / distance);
        return wall[c] + (background[c] - wall[c]) * d;
    };
    const float red[3] = {1, 0, 0}, green[3] = {0, 1, 0};
    const std::string exterior = "Exterior \"fog\" \"distance\" [10] \"background\" [1 0 0]\n";
    const std::string interior = "Interior \"fog\" \"distance\" [5] \"background\" [0 1 0]\n";
    const std::string mirror = "Surface \"mirror\" \"Ks\" [0]\n",
                      straight = "Surface \"straight\"\n";
    auto reflected = scene(mirror, exterior + interior),
         through = scene(straight, exterior + interior),
         reflectedInside = scene(mirror, interior), throughOutside = scene(straight, exterior);
    INFO(reflected.diagnostics << through.diagnostics);
    REQUIRE(reflected.errors == 0);
    REQUIRE(through.errors == 0);
    for (int c = 0; c < 3; ++c) {
        CHECK(reflected.channel(0, 4, 4, c) == Approx(fogged(c, red, 10)).epsilon(1e-3));
        CHECK(through.channel(0, 4, 4, c) == Approx(fogged(c, green, 5)).epsilon(1e-3));
        // Each ray crosses only its own side's volume.
        CHECK(reflectedInside.channel(0, 4, 4, c) == Approx(wall[c]).epsilon(1e-4));
        CHECK(throughOutside.channel(0, 4, 4, c) == Approx(wall[c]).epsilon(1e-4));
    }
}

TEST_CASE("atmosphere(), incident() and opposite() read the volume shaders around a surface",
          "[trace][volume][messages]") {
    TempDir dir("volumemessages");
    // The camera's grid: its atmosphere (which its incident ray crossed) and its Interior.
    dir.write("asks.sl",
              "surface asks() {\n"
              "    float a = -1, i = -1, o = -1, none = -1;\n"
              "    float fa = atmosphere(\"distance\", a), fi = incident(\"distance\", i);\n"
              "    float fo = opposite(\"distance\", o), fn = opposite(\"nosuch\", none);\n"
              "    Ci = color(fa * a, fi * i, fo * o) + (fn + 1 + none) * 1000;\n"
              "}\n");
    // A surface hit by a traced ray: the volume that ray crossed.
    dir.write("hitasks.sl",
              "surface hitasks() {\n"
              "    float i = -1;\n"
              "    float fi = incident(\"distance\", i);\n"
              "    color bg = 0;\n"
              "    incident(\"background\", bg);\n"
              "    Ci = color(fi * i / 1000, comp(bg, 1), 0);\n"
              "}\n");
    auto asks = [&](const std::string& polygon) {
        return render("Option \"searchpath\" \"shader\" [\"" + dir.path.string() + ":@\"]\n" +
                      orthoView(8, 8, 1, 1) + "WorldBegin\n"
                      "Atmosphere \"fog\" \"distance\" [1e9]\n"
                      "Interior \"fog\" \"distance\" [7]\n"
                      "Exterior \"fog\" \"distance\" [3]\n"
                      "Surface \"asks\"\nPolygon \"P\" [" + polygon + "]\nWorldEnd\n");
    };
    // Seen from outside (its normal towards the camera) and from inside (wound the other way).
    auto r = asks("-5 -5 10  -5 5 10  5 5 10  5 -5 10"), inside = asks("-5 -5 10  5 -5 10  5 5 10  -5 5 10");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    // The atmosphere fogs by 1 - exp(-10 / 1e9): nothing measurable.
    CHECK(r.channel(0, 4, 4, 0) == Approx(1e9).epsilon(1e-4));
    CHECK(r.channel(0, 4, 4, 1) == Approx(1e9).epsilon(1e-4));
    CHECK(r.channel(0, 4, 4, 2) == Approx(7).epsilon(1e-4));
    CHECK(inside.channel(0, 4, 4, 2) == Approx(3).epsilon(1e-4));

    auto hit = render("Option \"searchpath\" \"shader\" [\"" + dir.path.string() + ":@\"]\n" +
                      orthoView(8, 8, 1, 1) + "WorldBegin\n"
                      "AttributeBegin\n  Surface \"hitasks\"\n"
                      "  Polygon \"P\" [-50 -50 -5  50 -50 -5  50 50 -5  -50 50 -5]\nAttributeEnd\n"
                      "Exterior \"fog\" \"distance\" [1000] \"background\" [0 0.5 0]\n"
                      "Surface \"mirror\" \"Ks\" [0]\n"
                      "Polygon \"P\" [-5 -5 10  -5 5 10  5 5 10  5 -5 10]\nWorldEnd\n");
    INFO(hit.diagnostics);
    REQUIRE(hit.errors == 0);
    // Red: 1000 / 1000 fogged over 15 units; green: the background read by message, fogged
    // toward the same background (0.5 either way).
    const float d = 1 - std::exp(-15.0f / 1000);
    CHECK(hit.channel(0, 4, 4, 0) == Approx(1 - d).epsilon(1e-3));
    CHECK(hit.channel(0, 4, 4, 1) == Approx(0.5).epsilon(1e-3));
}
