// Shaders from the shading language in whole renders: found on the search path, their outputs
// as AOVs, primitive variables bound to parameters, displacement, lights in their own space,
// and broken or missing shaders that fall back without stopping the render.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>
#include <jpeglib.h>
#include <tiffio.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "tests/support/render.h"

using namespace reyes;
using namespace reyes::test;
namespace fs = std::filesystem;

namespace {

// A square over the whole screen of orthoCamera(), facing it.
const std::string kScreenSquare = "Polygon \"P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0]\n";

// A temporary folder on the shader search path (before the shipped library).
struct ShaderDir : TempDir {
    ShaderDir() : TempDir("shaders") {}
    std::string option() const {
        return "Option \"searchpath\" \"shader\" [\"" + path.string() + ":@\"]\n";
    }
};



}  // namespace

TEST_CASE("a shader's output is an AOV and primitive variables bind to its parameters",
          "[render][shading]") {
    ShaderDir dir;
    dir.write("weighted.sl", R"(
        surface weighted(varying float weight = 1; output varying color mycolor = 0) {
            mycolor = color (s, t, weight);
            Ci = Cs * weight;
            Oi = 1;
        })");
    // A square over the whole screen; weight runs 0 -> 1 from left to right.
    Rendered r = render(orthoCamera(64, 2, dir.option() + "DisplayChannel \"varying color mycolor\"\n" +
                                               "Display \"+aov.exr\" \"openexr\" \"mycolor\"\n") +
                        "WorldBegin\nSurface \"weighted\"\nColor [1 1 1]\n"
                        "Polygon \"P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0] "
                        "\"st\" [0 0  1 0  1 1  0 1] \"varying float weight\" [0 1 1 0]\n"
                        "WorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    const FrameBuffer& fb = r.image();
    int c = fb.channel("mycolor.r");
    if (c < 0) c = fb.channel("mycolor.R");
    INFO("channels: " << [&] {
        std::string s;
        for (const auto& n : fb.names()) s += n + " ";
        return s;
    }());
    REQUIRE(c >= 0);
    for (int x : {8, 32, 56}) {
        const float* p = fb.pixel(x, 32);
        float weight = (float(x) + 0.5f) / 64.0f;
        CHECK(p[kR] == Approx(weight).margin(0.02));          // Ci = Cs * weight
        CHECK(p[c + 2] == Approx(weight).margin(0.02));       // the AOV's third component
        CHECK(p[c] == Approx(weight).margin(0.02));           // s runs with x as well
    }
}

TEST_CASE("displacement moves the surface: a displaced sphere covers the larger disk",
          "[render][shading][displacement][compat]") {
    ShaderDir dir;
    dir.write("inflate.sl", R"(
        displacement inflate(float amount = 0.1) {
            P += amount * normalize(N);
            N = calculatenormal(P);
        })");
    // The Advanced RenderMan book's displace.h: the same displacement inside a surface shader.
    dir.write("puffy.sl", R"(
        surface puffy(float amount = 0.1) {
            P += amount * normalize(N);
            N = calculatenormal(P);
            Ci = 1;
        })");
    auto coverage = [&](const std::string& shaders) {
        Rendered r = render(orthoCamera(200, 4, dir.option()) + "WorldBegin\n" +
                            "Attribute \"displacementbound\" \"sphere\" [0.15]\n" + shaders +
                            "Sphere 0.5 -0.5 0.5 360\nWorldEnd\n");
        INFO(r.diagnostics);
        CHECK(r.errors == 0);
        return r.sum(kA);
    };
    double plain = coverage("Surface \"constant\"\n"),
           inflated = coverage("Surface \"constant\"\nDisplacement \"inflate\" \"amount\" [0.1]\n"),
           bySurface = coverage("Surface \"puffy\" \"amount\" [0.1]\n");
    // 200 px over [-1, 1]: a disk of radius r covers pi (100 r)^2 pixels.
    CHECK(plain == Approx(reyes::kPi * 50 * 50).epsilon(0.01));
    CHECK(inflated == Approx(reyes::kPi * 60 * 60).epsilon(0.01));
    CHECK(bySurface == Approx(reyes::kPi * 60 * 60).epsilon(0.01));
}

TEST_CASE("a light's parameters are in its own space", "[render][shading][lights]") {
    // A distantlight shining along +z of its space, declared under a 60 degree turn about y
    // (a transform block: an attribute block would turn the light off again): on a plane
    // facing the camera, matte shows Kd * intensity * cos(60).
    Rendered r = render(orthoCamera(32, 2) +
                        "WorldBegin\nTransformBegin\nRotate 60 0 1 0\n"
                        "LightSource \"distantlight\" 1 \"intensity\" [1] "
                        "\"from\" [0 0 0] \"to\" [0 0 1]\nTransformEnd\n"
                        "Surface \"matte\" \"Ka\" [0] \"Kd\" [1]\nColor [1 1 1]\n" +
                        kScreenSquare + "WorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    CHECK(r.image().pixel(16, 16)[kR] == Approx(0.5).epsilon(0.01));
}

TEST_CASE("broken and missing shaders are reported and fall back to defaultsurface",
          "[render][shading][errors]") {
    ShaderDir dir;
    dir.write("broken.sl", "surface broken() {\n    Ci = undefinedthing;\n}\n");
    Rendered r = render(orthoCamera(32, 1, dir.option()) +
                        "WorldBegin\nAttributeBegin\nSurface \"broken\"\n"
                        "Polygon \"P\" [-1 -1 0  0 -1 0  0 1 0  -1 1 0]\nAttributeEnd\n"
                        "Surface \"nosuchshader\"\n"
                        "Polygon \"P\" [0 -1 0  1 -1 0  1 1 0  0 1 0]\nWorldEnd\n");
    INFO(r.diagnostics);
    CHECK(r.diagnostics.find("broken.sl:2:10: error: undeclared variable 'undefinedthing'") !=
          std::string::npos);
    CHECK(r.diagnostics.find("shader \"broken\" does not compile") != std::string::npos);
    CHECK(r.diagnostics.find("shader \"nosuchshader\" not found") != std::string::npos);
    CHECK(r.errors == 2);
    // Both halves still render, with defaultsurface (facing the eye: Ka + Kd = 1).
    CHECK(r.image().pixel(8, 16)[kA] == Approx(1));
    CHECK(r.image().pixel(24, 16)[kR] == Approx(1).epsilon(0.01));
}

TEST_CASE("an atmosphere shader fogs what the surface sends", "[render][shading][volume]") {
    // fog: Ci = mix(Ci, background, 1 - exp(-length(I) / distance)); the plane is 5 away
    // (orthographic: I is (0, 0, z)), so with distance 5 white becomes exp(-1).
    Rendered r = render(orthoCamera(16, 1) +
                        "WorldBegin\nSurface \"constant\"\nColor [1 1 1]\n"
                        "Atmosphere \"fog\" \"distance\" [5] \"background\" [0 0 0]\n" +
                        kScreenSquare + "WorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    CHECK(r.image().pixel(8, 8)[kR] == Approx(std::exp(-1.0)).epsilon(0.01));
    CHECK(r.image().pixel(8, 8)[kA] == Approx(1.0));
}

TEST_CASE("shaders ask the renderer: attribute(), option(), rendererinfo()",
          "[render][shading][messages]") {
    ShaderDir dir;
    dir.write("ask.sl", R"(
        surface ask() {
            uniform float rate = 0, res[3] = {0, 0, 0}, tint = 0, nothing = 7;
            uniform string who = "", name = "";
            float a = attribute("ShadingRate", rate);
            float b = option("Format", res);
            float c = attribute("user:tint", tint);
            float d = attribute("no:such", nothing);
            float e = rendererinfo("renderer", who);
            float f = attribute("identifier:name", name);
            Ci = color (rate * a, comp(color (res[0], res[1], res[2]), 0) * b / 100, tint * c);
            Oi = color (d + (nothing == 7 ? 1 : 0), (who == "reyes" ? e : 0),
                        (name == "thing" ? f : 0));
        })");
    Rendered r = render(orthoCamera(16, 1, dir.option()) +
                        "WorldBegin\nShadingRate 0.5\nAttribute \"user\" \"float tint\" [0.25]\n"
                        "Attribute \"identifier\" \"name\" \"thing\"\nSurface \"ask\"\n" +
                        kScreenSquare + "WorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    const float* p = r.image().pixel(8, 8);
    CHECK(p[kR] == Approx(0.5));    // ShadingRate
    CHECK(p[kG] == Approx(0.16));   // Format: 16 / 100
    CHECK(p[kB] == Approx(0.25));   // user:tint
    // Oi is the alpha's source: unknown names leave variables alone and answer 0; the
    // renderer's name and the identifier come back too (all three components 1: alpha 1).
    CHECK(p[kA] == Approx(1.0));
}

TEST_CASE("message passing: lightsource() in illuminance, surface() in an atmosphere",
          "[render][shading][messages]") {
    ShaderDir dir;
    dir.write("tagged.sl", R"(
        light tagged(float intensity = 1; float tag = 0) {
            solar (vector (0, 0, 1), 0) Cl = intensity;
        })");
    dir.write("readtags.sl", R"(
        surface readtags(output varying color seen = 0) {
            float sum = 0;
            illuminance (P) {
                float tag = -1;
                if (lightsource("tag", tag) == 1) sum += tag;
            }
            seen = color (sum, 0, 0);
            Ci = 0;
            Oi = 1;
        })");
    dir.write("showseen.sl", R"(
        volume showseen() {
            color c = 0;
            if (surface("seen", c) == 1) Ci = c / 10;
        })");
    Rendered r = render(orthoCamera(16, 1, dir.option()) +
                        "WorldBegin\nLightSource \"tagged\" 1 \"tag\" [3]\n"
                        "LightSource \"tagged\" 2 \"tag\" [4]\n"
                        "Surface \"readtags\"\nAtmosphere \"showseen\"\n" +
                        kScreenSquare + "WorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    // Both lights' tags were summed (3 + 4) and the atmosphere read the surface's output.
    CHECK(r.image().pixel(8, 8)[kR] == Approx(0.7));
}

TEST_CASE("illuminance selects lights by category", "[render][shading][lights]") {
    ShaderDir dir;
    dir.write("catlight.sl", R"(
        light catlight(float intensity = 1; string __category = "") {
            solar (vector (0, 0, 1), 0) Cl = intensity;
        })");
    dir.write("bycategory.sl", R"(
        surface bycategory() {
            color rim = 0, key = 0, other = 0;
            illuminance ("rim", P) rim += Cl;
            illuminance ("-rim", P) key += Cl;
            illuminance ("", P) other += Cl;
            Ci = color (comp(rim, 0), comp(key, 0), comp(other, 0)) / 10;
            Oi = 1;
        })");
    Rendered r = render(orthoCamera(8, 1, dir.option()) +
                        "WorldBegin\n"
                        "LightSource \"catlight\" 1 \"intensity\" [1] \"string __category\" [\"rim,back\"]\n"
                        "LightSource \"catlight\" 2 \"intensity\" [2] \"string __category\" [\"key\"]\n"
                        "LightSource \"catlight\" 3 \"intensity\" [4]\n"
                        "Surface \"bycategory\"\n" +
                        kScreenSquare + "WorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    const float* p = r.image().pixel(4, 4);
    CHECK(p[kR] == Approx(0.1));  // the rim light only
    CHECK(p[kG] == Approx(0.6));  // all but the rim light: 2 + 4
    CHECK(p[kB] == Approx(0.7));  // every light
}

TEST_CASE("a varying primitive variable binds point by point to a uniform-by-default parameter",
          "[render][shading][primvars]") {
    ShaderDir dir;
    dir.write("gain.sl", R"(
        surface gain(float g = 1) {
            Ci = Cs * g;
            Oi = 1;
        })");
    Rendered r = render(orthoCamera(64, 2, dir.option()) +
                        "WorldBegin\nSurface \"gain\"\nColor [1 1 1]\n"
                        "Polygon \"P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0] "
                        "\"varying float g\" [0 1 1 0]\nWorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    for (int x : {8, 32, 56})
        CHECK(r.image().pixel(x, 32)[kR] == Approx((float(x) + 0.5f) / 64.0f).margin(0.02));
}

TEST_CASE("an imager shader fills the uncovered pixels", "[render][shading][imager]") {
    // The background imager: Ci += (1 - alpha) * background; alpha = 1.
    Rendered r = render(orthoCamera(16, 2, "Imager \"background\" \"background\" [0 0 1]\n") +
                        "WorldBegin\nSurface \"constant\"\nColor [1 0 0]\n"
                        "Polygon \"P\" [-1 -1 0  0 -1 0  0 1 0  -1 1 0]\nWorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    const float* covered = r.image().pixel(3, 8);
    const float* empty = r.image().pixel(12, 8);
    CHECK(covered[kR] == Approx(1));
    CHECK(covered[kB] == Approx(0));
    CHECK(empty[kR] == Approx(0));
    CHECK(empty[kB] == Approx(1));
    CHECK(empty[kA] == Approx(1));
}

namespace {

// An RGBA EXR of w x h pixels whose red runs with x and green with y (texel centres), or a
// black and white checkerboard of 1-pixel squares, or (stripes > 0) black and white columns
// `stripes` pixels wide.
void writeImage(const std::string& path, int w, int h, bool checker, int stripes = 0) {
    Imf::Header header(w, h);
    header.channels().insert("R", Imf::Channel(Imf::FLOAT));
    header.channels().insert("G", Imf::Channel(Imf::FLOAT));
    header.channels().insert("B", Imf::Channel(Imf::FLOAT));
    std::vector<float> r(size_t(w * h)), g(size_t(w * h)), b(size_t(w * h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            size_t k = size_t(y * w + x);
            if (stripes > 0) {
                r[k] = g[k] = b[k] = float((x / stripes) % 2);
            } else if (checker) {
                r[k] = g[k] = b[k] = float((x + y) % 2);
            } else {
                r[k] = (float(x) + 0.5f) / float(w);
                g[k] = (float(y) + 0.5f) / float(h);
                b[k] = 0.5f;
            }
        }
    Imf::FrameBuffer fb;
    fb.insert("R", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(r.data()), sizeof(float),
                              sizeof(float) * size_t(w)));
    fb.insert("G", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(g.data()), sizeof(float),
                              sizeof(float) * size_t(w)));
    fb.insert("B", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(b.data()), sizeof(float),
                              sizeof(float) * size_t(w)));
    Imf::OutputFile out(path.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(h);
}

}  // namespace

TEST_CASE("MakeTexture and texture(): bilinear where magnified, mip-mapped where minified",
          "[render][shading][texture]") {
    ShaderDir dir;
    writeImage((dir.path / "ramp.exr").string(), 16, 16, false);
    writeImage((dir.path / "checker.exr").string(), 256, 256, true);
    dir.write("textured.sl", R"(
        surface textured(string map = "") {
            Ci = color texture(map, s, t);
            Oi = 1;
        })");
    const std::string tex = (dir.path / "ramp.tex").string(), chk = (dir.path / "checker.tex").string();
    auto scene = [&](const std::string& map, float size) {
        std::ostringstream s;
        s << "MakeTexture \"" << (dir.path / "ramp.exr").string() << "\" \"" << tex
          << "\" \"clamp\" \"clamp\" \"box\" 1 1\n"
          << "MakeTexture \"" << (dir.path / "checker.exr").string() << "\" \"" << chk
          << "\" \"periodic\" \"periodic\" \"box\" 1 1\n"
          << orthoCamera(64, 2, dir.option()) << "WorldBegin\nSurface \"textured\" \"map\" \"" << map
          << "\"\nPolygon \"P\" [" << -size << " " << -size << " 0  " << size << " " << -size
          << " 0  " << size << " " << size << " 0  " << -size << " " << size << " 0] "
          << "\"st\" [0 0  1 0  1 1  0 1]\nWorldEnd\n";
        return render(s.str());
    };
    Rendered ramp = scene(tex, 1);
    INFO(ramp.diagnostics);
    REQUIRE(ramp.errors == 0);
    // Magnified 4x: bilinear between texel centres reproduces the ramp (s and t themselves);
    // raster y runs down while t runs up the polygon.
    for (int x : {10, 32, 50})
        for (int y : {12, 40}) {
            float s = (float(x) + 0.5f) / 64, t = 1 - (float(y) + 0.5f) / 64;
            CHECK(ramp.image().pixel(x, y)[kR] == Approx(s).margin(0.02));
            CHECK(ramp.image().pixel(x, y)[kG] == Approx(t).margin(0.02));
        }
    // 256 texels of checkerboard over 8 pixels: the mip levels average it to grey, where a
    // point sample would give black or white.
    Rendered small = scene(chk, 0.125f);
    REQUIRE(small.errors == 0);
    for (int x = 29; x <= 34; ++x)
        for (int y = 29; y <= 34; ++y) CHECK(small.image().pixel(x, y)[kR] == Approx(0.5).margin(0.1));
    CHECK(fs::exists(tex));
    CHECK(!fs::exists(tex + ".tmp"));

    // textureinfo: what the file holds.
    dir.write("info.sl", R"(
        surface info(string map = "") {
            uniform float res[2] = {0, 0}, channels = 0;
            uniform string kind = "";
            float a = textureinfo(map, "resolution", res);
            float b = textureinfo(map, "channels", channels);
            float c = textureinfo(map, "type", kind);
            float d = textureinfo("missing.tex", "resolution", res);
            float green = float texture(map[1], 0.75, 0.25);  // the G channel: t of the texel
            float beyond = float texture(map[3], 0.5, 0.5, "fill", 0.6);  // no 4th channel
            Ci = color (res[0] / 100, channels / 10, (kind == "texture" ? 1 : 0) * a * b * c);
            Oi = color (1 - d, green, beyond);
        })");
    Rendered info = render(orthoCamera(8, 1, dir.option()) + "WorldBegin\nSurface \"info\" \"map\" \"" +
                           tex + "\"\n" + kScreenSquare + "WorldEnd\n");
    INFO(info.diagnostics);
    REQUIRE(info.errors == 0);
    CHECK(info.image().pixel(4, 4)[kR] == Approx(0.16));  // 16 texels wide
    CHECK(info.image().pixel(4, 4)[kG] == Approx(0.3));   // R, G, B
    CHECK(info.image().pixel(4, 4)[kB] == Approx(1));
    CHECK(info.image().pixel(4, 4)[kA] == Approx((1 + 0.25 + 0.6) / 3).margin(0.01));  // Oi mean
}

TEST_CASE("texture(): anisotropic footprints keep detail across them; filter option; four corners",
          "[render][shading][texture]") {
    ShaderDir dir;
    // Columns 8 texels wide, 2 pixels on screen; t repeats 12 times over the square, so each
    // pixel's footprint is 4 texels across the columns and 48 along them.
    writeImage((dir.path / "stripes.exr").string(), 256, 256, false, 8);
    dir.write("striped.sl", R"(
        surface striped(string map = ""; string filter = "box"; float blur = 0; float corners = 0) {
            float tt = t * 12;
            if (corners == 0) {
                Ci = color texture(map, s, tt, "filter", filter, "blur", blur);
            } else {
                // The same footprint as its four corners, in a patch's order.
                float su = Du(s) * du, tu = Du(tt) * du, sv = Dv(s) * dv, tv = Dv(tt) * dv;
                float s0 = s - su / 2 - sv / 2, t0 = tt - tu / 2 - tv / 2;
                Ci = color texture(map, s0, t0, s0 + su, t0 + tu, s0 + sv, t0 + tv,
                                   s0 + su + sv, t0 + tu + tv, "filter", filter);
            }
            Oi = 1;
        })");
    const std::string tex = (dir.path / "stripes.tex").string();
    auto scene = [&](const std::string& params) {
        std::ostringstream s;
        s << "MakeTexture \"" << (dir.path / "stripes.exr").string() << "\" \"" << tex
          << "\" \"periodic\" \"periodic\" \"box\" 1 1\n"
          << orthoCamera(64, 2, dir.option()) << "WorldBegin\nSurface \"striped\" \"map\" \"" << tex
          << "\" " << params << "\nPolygon \"P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0] "
          << "\"st\" [0 0  1 0  1 1  0 1]\nWorldEnd\n";
        return render(s.str());
    };
    // Contrast along a row: the mean of the brightest and darkest quarter apart.
    auto contrast = [](const Rendered& r, double& mean) {
        std::vector<float> row;
        for (int x = 4; x < 60; ++x) row.push_back(r.image().pixel(x, 32)[kR]);
        std::sort(row.begin(), row.end());
        double lo = 0, hi = 0, all = 0;
        const size_t q = row.size() / 4;
        for (size_t k = 0; k < q; ++k) {
            lo += row[k];
            hi += row[row.size() - 1 - k];
        }
        for (float v : row) all += v;
        mean = all / double(row.size());
        return (hi - lo) / double(q);
    };
    // An isotropic filter sized by the long axis would read the 2x2 level: flat grey. The
    // anisotropic ones keep the columns (a box of 4 texels over 8-texel columns; shading at
    // micropolygon corners, half of which sit on column edges, halves the contrast).
    for (const char* filter : {"box", "gaussian", "triangle", "disk", "radial-bspline"}) {
        Rendered r = scene(std::string("\"filter\" \"") + filter + "\"");
        INFO(filter << ": " << r.diagnostics);
        REQUIRE(r.errors == 0);
        double mean = 0, c = contrast(r, mean);
        CHECK(c > 0.4);
        CHECK(mean == Approx(0.5).margin(0.06));
    }
    // blur = 1/8 of the texture spans four column pairs: grey.
    Rendered blurred = scene("\"blur\" [0.125]");
    double mean = 0;
    CHECK(contrast(blurred, mean) < 0.1);
    CHECK(mean == Approx(0.5).margin(0.05));
    // Four corners give what s, t and their differences give.
    Rendered two = scene(""), four = scene("\"corners\" [1]");
    REQUIRE(four.errors == 0);
    double worst = 0;
    for (int y = 4; y < 60; ++y)
        for (int x = 4; x < 60; ++x)
            worst = std::max(worst, double(std::fabs(two.image().pixel(x, y)[kR] -
                                                     four.image().pixel(x, y)[kR])));
    CHECK(worst < 1e-3);
    // A filter that does not exist: a warning (on stderr), and the box.
    Rendered unknown = scene("\"filter\" \"lanczos\"");
    CHECK(unknown.errors == 0);
    CHECK(unknown.image().pixel(21, 30)[kR] == two.image().pixel(21, 30)[kR]);
}

// The shadow tests' light (a distant light along +z, shadowed by its map), camera (the
// light's view too) and ground at depth 10.
const char* const kShadowLight = R"(
        light shadowlight(float intensity = 1; string shadowname = "") {
            solar (vector (0, 0, 1), 0) {
                Cl = intensity;
                if (shadowname != "") Cl *= 1 - shadow(shadowname, Ps, "samples", 16);
            }
        })";
const char* const kShadowCamera = "Format 32 32 1\nPixelSamples 2 2\nPixelFilter \"box\" 1 1\n"
                                  "ScreenWindow -2 2 -2 2\nProjection \"orthographic\"\n";
const char* const kShadowGround = "Polygon \"P\" [-2 -2 10  2 -2 10  2 2 10  -2 2 10]\n";

TEST_CASE("MakeShadow and shadow(): a depth map from the light's view shadows what it hides",
          "[render][shading][shadow]") {
    ShaderDir dir;
    dir.write("shadowlight.sl", kShadowLight);
    const std::string zfile = (dir.path / "light.z").string(), map = (dir.path / "light.shd").string();
    const std::string camera = kShadowCamera, ground = kShadowGround;
    Rendered r = render(dir.option() +
                        // The light's view (the same as the camera's): the ground at depth 10
                        // and an occluder at depth 5 over the left half.
                        "FrameBegin 1\n" + camera + "Display \"" + zfile + "\" \"zfile\" \"z\"\n" +
                        "WorldBegin\n" + ground +
                        "Polygon \"P\" [-2 -2 5  0 -2 5  0 2 5  -2 2 5]\nWorldEnd\nFrameEnd\n" +
                        "MakeShadow \"" + zfile + "\" \"" + map + "\"\n" +
                        "FrameBegin 2\n" + camera + "Display \"" + (dir.path / "beauty.exr").string() +
                        "\" \"openexr\" \"rgba\"\n" +
                        "WorldBegin\nLightSource \"shadowlight\" 1 \"shadowname\" \"" + map + "\"\n" +
                        "Surface \"matte\" \"Ka\" [0] \"Kd\" [1]\n" + ground + "WorldEnd\nFrameEnd\n",
                        0, true);
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    REQUIRE(r.frames.size() == 2);
    CHECK(fs::exists(map));
    const FrameBuffer& fb = r.frames[1];
    CHECK(fb.pixel(6, 16)[kR] == Approx(0.0).margin(0.01));   // behind the occluder
    CHECK(fb.pixel(26, 16)[kR] == Approx(1.0).margin(0.01));  // in the light
}

TEST_CASE("multipass shadows the PRMan way: a shadow display's map is read by a later frame",
          "[render][shading][shadow][compat]") {
    // No MakeShadow: frame 1 writes "light.shd" through a "shadow" display (and a zfile
    // through a "zfile" one), frame 2 reads them directly.
    ShaderDir dir;
    dir.write("shadowlight.sl", kShadowLight);
    const std::string camera = kShadowCamera, ground = kShadowGround;
    for (const std::string type : {"shadow", "zfile"}) {
        const std::string map = (dir.path / ("light." + type)).string();
        Rendered r = render(dir.option() + "FrameBegin 1\n" + camera + "Display \"" + map +
                                "\" \"" + type + "\" \"z\"\nWorldBegin\n" + ground +
                                "Polygon \"P\" [-2 -2 5  0 -2 5  0 2 5  -2 2 5]\nWorldEnd\nFrameEnd\n"
                                "FrameBegin 2\n" + camera + "Display \"" +
                                (dir.path / "beauty.exr").string() + "\" \"openexr\" \"rgba\"\n" +
                                "WorldBegin\nLightSource \"shadowlight\" 1 \"shadowname\" \"" +
                                map + "\"\nSurface \"matte\" \"Ka\" [0] \"Kd\" [1]\n" + ground +
                                "WorldEnd\nFrameEnd\n",
                            0, true);
        INFO(type << ": " << r.diagnostics);
        REQUIRE(r.errors == 0);
        REQUIRE(r.frames.size() == 2);
        const FrameBuffer& fb = r.frames[1];
        CHECK(fb.pixel(6, 16)[kR] == Approx(0.0).margin(0.01));   // behind the occluder
        CHECK(fb.pixel(26, 16)[kR] == Approx(1.0).margin(0.01));  // in the light
    }
}

TEST_CASE("point primitive variables reach shaders in current space, as P does", "[render][shading][primvars]") {
    // Pref given equal to P (object space) must equal P in the shader (camera space) under
    // any transformation: sticky textures (Aqsis's sticky.rib) depend on it.
    ShaderDir dir;
    dir.write("refdiff.sl", R"(
        surface refdiff(varying point Pref = point (1e9, 0, 0); varying normal Nref = normal (0, 0, 0)) {
            Ci = color (length(Pref - P), 1 - abs(normalize(Nref) . normalize(Ng)), 1);
            Oi = 1;
        })");
    Rendered r = render(orthoCamera(16, 1, dir.option()) +
                        "WorldBegin\nRotate 30 0 1 0\nScale 2 1 1\nSurface \"refdiff\"\n"
                        "Polygon \"P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0] "
                        "\"vertex point Pref\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0] "
                        "\"varying normal Nref\" [0 0 -1  0 0 -1  0 0 -1  0 0 -1]\nWorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    CHECK(r.image().pixel(8, 8)[kB] == Approx(1.0f));
    CHECK(r.image().pixel(8, 8)[kR] == Approx(0.0f).margin(1e-4));
    CHECK(r.image().pixel(8, 8)[kG] == Approx(0.0f).margin(1e-3));
}

TEST_CASE("a shader named in another case is found, with a warning", "[render][shading][compat]") {
    // RIB written on case-blind file systems: Surface "RCglow" for RCGlow.sl.
    ShaderDir dir;
    dir.write("RCGlow.sl", "surface RCGlow() { Ci = color (0.25, 0.5, 1); Oi = 1; }");
    Rendered r = render(orthoCamera(8, 1, dir.option()) + "WorldBegin\nSurface \"RCglow\"\n" +
                        kScreenSquare + "WorldEnd\n");
    INFO(r.diagnostics);
    CHECK(r.errors == 0);
    CHECK(r.diagnostics.find("its name differs in case") != std::string::npos);
    CHECK(r.image().pixel(4, 4)[kG] == Approx(0.5f));
}

TEST_CASE("bumpy changes normals only", "[render][shading][bumpy]") {
    ShaderDir dir;
    writeImage((dir.path / "bumps.exr").string(), 64, 64, true);
    const std::string bumps = (dir.path / "bumps.tex").string();
    auto sphere = [&](const std::string& displacement) {
        Rendered r = render("MakeTexture \"" + (dir.path / "bumps.exr").string() + "\" \"" + bumps +
                            "\" \"periodic\" \"periodic\" \"box\" 1 1\n" + orthoCamera(100, 2) +
                            "WorldBegin\nLightSource \"distantlight\" 1 \"from\" [0 0 0] \"to\" [0 0 1]\n"
                            "Surface \"matte\" \"Ka\" [0]\n" + displacement +
                            "Sphere 0.8 -0.8 0.8 360\nWorldEnd\n");
        INFO(r.diagnostics);
        CHECK(r.errors == 0);
        return r;
    };
    Rendered plain = sphere(""), bumped = sphere("Displacement \"bumpy\" \"Km\" [0.02] \"texturename\" \"" +
                                                 bumps + "\"\n");
    // The silhouette is the same (P does not move) ...
    CHECK(bumped.sum(kA) == Approx(plain.sum(kA)).epsilon(1e-4));
    // ... but the shading is not (the normals do).
    double differ = 0;
    for (int y = 0; y < 100; ++y)
        for (int x = 0; x < 100; ++x)
            differ += std::fabs(bumped.image().pixel(x, y)[kR] - plain.image().pixel(x, y)[kR]);
    CHECK(differ > 50);
}

namespace {
void writeFlat(const std::string& path, int size, float r, float g, float b) {
    Imf::Header header(size, size);
    for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
    std::vector<float> pr(size_t(size * size), r), pg(size_t(size * size), g), pb(size_t(size * size), b);
    Imf::FrameBuffer fb;
    const size_t xs = sizeof(float), ys = sizeof(float) * size_t(size);
    fb.insert("R", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pr.data()), xs, ys));
    fb.insert("G", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pg.data()), xs, ys));
    fb.insert("B", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pb.data()), xs, ys));
    Imf::OutputFile out(path.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(size);
}
}  // namespace

TEST_CASE("MakeCubeFaceEnvironment: each direction sees its face", "[render][shading][texture]") {
    ShaderDir dir;
    const char* names[6] = {"px", "nx", "py", "ny", "pz", "nz"};
    const float colors[6][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {1, 0, 1}, {0, 1, 1}};
    std::string rib = "MakeCubeFaceEnvironment";
    for (int f = 0; f < 6; ++f) {
        std::string file = (dir.path / (std::string(names[f]) + ".exr")).string();
        writeFlat(file, 16, colors[f][0], colors[f][1], colors[f][2]);
        rib += " \"" + file + "\"";
    }
    const std::string env = (dir.path / "cube.env").string();
    rib += " \"" + env + "\" 90 \"box\" 1 1\n";
    // Six columns, each looking down one axis.
    dir.write("look.sl", R"(
        surface look(string map = "") {
            float k = floor(s * 6);
            vector d = k == 0 ? vector (1, 0, 0) : k == 1 ? vector (-1, 0, 0) :
                       k == 2 ? vector (0, 1, 0) : k == 3 ? vector (0, -1, 0) :
                       k == 4 ? vector (0, 0, 1) : vector (0, 0, -1);
            Ci = color environment(map, d);
            Oi = 1;
        })");
    Rendered r = render(rib + orthoCamera(60, 1, dir.option()) + "WorldBegin\nSurface \"look\" \"map\" \"" +
                        env + "\"\nPolygon \"P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0] "
                        "\"st\" [0 0  1 0  1 1  0 1]\nWorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    for (int f = 0; f < 6; ++f) {
        const float* p = r.image().pixel(f * 10 + 5, 30);
        INFO("face " << names[f]);
        CHECK(p[kR] == Approx(colors[f][0]).margin(0.02));
        CHECK(p[kG] == Approx(colors[f][1]).margin(0.02));
        CHECK(p[kB] == Approx(colors[f][2]).margin(0.02));
    }
}

TEST_CASE("MakeTexture reads PNG (sRGB) and TIFF (linear) pictures", "[render][shading][texture]") {
    ShaderDir dir;
    const std::string png = (dir.path / "flat.png").string(), tif = (dir.path / "flat.tif").string();
    // The renderer's own 8-bit outputs of a flat linear colour make the pictures.
    Rendered pictures = render(
        "Format 16 16 1\nPixelSamples 1 1\nPixelFilter \"box\" 1 1\nScreenWindow -1 1 -1 1\n"
        "Projection \"orthographic\"\nQuantize \"rgba\" 255 0 255 0\n"
        "Display \"" + png + "\" \"png\" \"rgba\"\nDisplay \"+" + tif + "\" \"tiff\" \"rgba\"\n"
        "Translate 0 0 5\nWorldBegin\nSurface \"constant\"\nColor [0.5 0.2 0.8]\n" +
        kScreenSquare + "WorldEnd\n", 0, true);
    INFO(pictures.diagnostics);
    REQUIRE(fs::exists(png));
    REQUIRE(fs::exists(tif));
    dir.write("flat.sl", R"(
        surface flat(string map = "") { Ci = color texture(map, 0.5, 0.5); Oi = 1; })");
    for (const std::string& picture : {png, tif}) {
        const std::string tex = picture + ".tex";
        Rendered r = render("MakeTexture \"" + picture + "\" \"" + tex + "\" \"clamp\" \"clamp\" \"box\" 1 1\n" +
                            orthoCamera(8, 1, dir.option()) + "WorldBegin\nSurface \"flat\" \"map\" \"" +
                            tex + "\"\n" + kScreenSquare + "WorldEnd\n");
        INFO(picture << "\n" << r.diagnostics);
        REQUIRE(r.errors == 0);
        const float* p = r.image().pixel(4, 4);
        CHECK(p[kR] == Approx(0.5).margin(0.02));
        CHECK(p[kG] == Approx(0.2).margin(0.02));
        CHECK(p[kB] == Approx(0.8).margin(0.02));
    }
}

TEST_CASE("texture() reads pictures and other tools' textures directly", "[render][shading][texture][compat]") {
    // Without MakeTexture: a PNG, a JPEG, a plain TIFF and a two-level (mip-mapped, as txmake
    // and teqser write) TIFF named .tex, all of the flat colour (0.5, 0.2, 0.8) (8-bit TIFF is
    // linear; PNG and JPEG hold its sRGB encoding).
    ShaderDir dir;
    const unsigned char linear8[3] = {128, 51, 204}, srgb8[3] = {188, 124, 231};
    const int size = 16;
    {
        std::FILE* f = std::fopen((dir.path / "flat.jpg").string().c_str(), "wb");
        REQUIRE(f);
        jpeg_compress_struct c{};
        jpeg_error_mgr err{};
        c.err = jpeg_std_error(&err);
        jpeg_create_compress(&c);
        jpeg_stdio_dest(&c, f);
        c.image_width = c.image_height = size;
        c.input_components = 3;
        c.in_color_space = JCS_RGB;
        jpeg_set_defaults(&c);
        jpeg_set_quality(&c, 100, TRUE);
        jpeg_start_compress(&c, TRUE);
        std::vector<unsigned char> row(size * 3);
        for (int x = 0; x < size; ++x) std::copy(srgb8, srgb8 + 3, &row[size_t(x) * 3]);
        while (c.next_scanline < c.image_height) {
            JSAMPROW rows[1] = {row.data()};
            jpeg_write_scanlines(&c, rows, 1);
        }
        jpeg_finish_compress(&c);
        jpeg_destroy_compress(&c);
        std::fclose(f);
    }
    auto writeTiff = [&](const std::string& name, int levels) {
        TIFF* t = TIFFOpen((dir.path / name).string().c_str(), "w");
        REQUIRE(t);
        for (int level = 0, w = size; level < levels; ++level, w /= 2) {
            TIFFSetField(t, TIFFTAG_IMAGEWIDTH, w);
            TIFFSetField(t, TIFFTAG_IMAGELENGTH, w);
            TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 3);
            TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 8);
            TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_RGB);
            TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
            TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, w);
            std::vector<unsigned char> row(size_t(w) * 3);
            for (int x = 0; x < w; ++x) std::copy(linear8, linear8 + 3, &row[size_t(x) * 3]);
            for (int y = 0; y < w; ++y) TIFFWriteScanline(t, row.data(), uint32_t(y), 0);
            TIFFWriteDirectory(t);
        }
        TIFFClose(t);
    };
    writeTiff("flat.tif", 1);
    writeTiff("flat_mip.tex", 2);
    Rendered png = render("Format 16 16 1\nPixelSamples 1 1\nPixelFilter \"box\" 1 1\n"
                          "ScreenWindow -1 1 -1 1\nProjection \"orthographic\"\n"
                          "Quantize \"rgba\" 255 0 255 0\nDisplay \"" + (dir.path / "flat.png").string() +
                          "\" \"png\" \"rgba\"\nTranslate 0 0 5\nWorldBegin\nSurface \"constant\"\n"
                          "Color [0.5 0.2 0.8]\n" + kScreenSquare + "WorldEnd\n", 0, true);
    INFO(png.diagnostics);
    dir.write("flat.sl", R"(
        surface flat(string map = "") { Ci = color texture(map, 0.5, 0.5); Oi = 1; })");
    for (const std::string picture : {"flat.png", "flat.jpg", "flat.tif", "flat_mip.tex"}) {
        Rendered r = render(orthoCamera(8, 1, dir.option()) +
                            "Option \"searchpath\" \"texture\" [\"" + dir.path.string() + "\"]\n" +
                            "WorldBegin\nSurface \"flat\" \"map\" \"" + picture + "\"\n" +
                            kScreenSquare + "WorldEnd\n");
        INFO(picture << "\n" << r.diagnostics);
        CHECK(r.errors == 0);
        const float* p = r.image().pixel(4, 4);
        CHECK(p[kR] == Approx(0.5).margin(0.02));
        CHECK(p[kG] == Approx(0.2).margin(0.02));
        CHECK(p[kB] == Approx(0.8).margin(0.02));
    }
}

TEST_CASE("raster and NDC spaces; displacement() messages", "[render][shading][spaces]") {
    ShaderDir dir;
    dir.write("where.sl", R"(
        surface where() {
            point r = transform("raster", P), n = transform("NDC", P);
            float amount = 0;
            float got = displacement("amount", amount);
            Ci = color (xcomp(r) / 64, ycomp(n), amount * got);
            Oi = 1;
        })");
    dir.write("tagamount.sl", R"(
        displacement tagamount(output uniform float amount = 0.25) { N = N; })");
    Rendered r = render(orthoCamera(64, 1, dir.option()) +
                        "WorldBegin\nDisplacement \"tagamount\"\nSurface \"where\"\n" +
                        kScreenSquare + "WorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    for (int x : {5, 30, 60})
        for (int y : {7, 40}) {
            const float* p = r.image().pixel(x, y);
            CHECK(p[kR] == Approx((float(x) + 0.5f) / 64).margin(0.01));  // raster x
            CHECK(p[kG] == Approx((float(y) + 0.5f) / 64).margin(0.01));  // NDC y runs down
            CHECK(p[kB] == Approx(0.25));
        }
    // In perspective too (the singular projection gave NaN there): a plane at depth 5 seen
    // through a 90 degree lens, screen depth 10 (5 - 1) / (9 * 5) between Clipping 1 and 10.
    dir.write("depth.sl", R"(
        surface depth() {
            point r = transform("raster", P), n = transform("NDC", P), s = transform("screen", P);
            Ci = color (xcomp(r) / 64, ycomp(n), zcomp(s));
            Oi = 1;
        })");
    Rendered persp = render(dir.option() +
                            "Format 64 64 1\nPixelSamples 1 1\n"
                            "PixelFilter \"box\" 1 1\nProjection \"perspective\" \"fov\" [90]\n"
                            "Clipping 1 10\nWorldBegin\nSurface \"depth\"\n"
                            "Polygon \"P\" [-9 -9 5  9 -9 5  9 9 5  -9 9 5]\nWorldEnd\n");
    INFO(persp.diagnostics);
    REQUIRE(persp.errors == 0);
    for (int x : {5, 30, 60})
        for (int y : {7, 40}) {
            const float* p = persp.image().pixel(x, y);
            CHECK(p[kR] == Approx((float(x) + 0.5f) / 64).margin(0.01));
            CHECK(p[kG] == Approx((float(y) + 0.5f) / 64).margin(0.01));
            CHECK(p[kB] == Approx(10.0 * 4 / (9 * 5)).margin(1e-3));
        }
}

TEST_CASE("CoordinateSystem spaces under a camera transformation", "[render][shading][spaces]") {
    // A named space declared at (1, 2, 3) in a world the camera looks at from elsewhere: its
    // origin is (1, 2, 3) in world space whatever the camera's own transformation.
    ShaderDir dir;
    dir.write("origin.sl", R"(
        surface origin() {
            Ci = color transform("here", "world", point (0, 0, 0));
            Oi = 1;
        })");
    Rendered r = render(orthoCamera(16, 1, dir.option()) + "Translate 0.5 -0.25 4\nRotate 20 0 1 0\n"
                        "WorldBegin\nAttributeBegin\nTranslate 1 2 3\nCoordinateSystem \"here\"\n"
                        "AttributeEnd\nSurface \"origin\"\n"
                        "Polygon \"P\" [-9 -9 0  9 -9 0  9 9 0  -9 9 0]\nWorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    const float* p = r.image().pixel(8, 8);
    CHECK(p[kR] == Approx(1).margin(1e-4));
    CHECK(p[kG] == Approx(2).margin(1e-4));
    CHECK(p[kB] == Approx(3).margin(1e-4));
}

TEST_CASE("shader layers run in turn, outputs connected to later layers' inputs",
          "[render][shading][layers]") {
    // PRMan's ShaderLayer / ConnectShaderLayers (Aqsis's layered example): a pattern layer's
    // output colour becomes the next layer's Cs, and a float output one of its parameters.
    ShaderDir dir;
    dir.write("pattern.sl", "surface pattern(output varying color Cout = 0; output float Kout = 0) {\n"
                            "    Cout = color(0.25, 0.5, 0.75); Kout = 0.5;\n}\n");
    dir.write("tint.sl", "surface tint(float Kd = 1) { Oi = 1; Ci = Kd * Cs; }\n");
    auto scene = [&](const std::string& connections) {
        return dir.option() + orthoCamera(8, 1) + "WorldBegin\nColor [1 1 1]\n"
               "ShaderLayer \"surface\" \"pattern\" \"base\"\n"
               "ShaderLayer \"surface\" \"tint\" \"top\"\n" + connections + kScreenSquare + "WorldEnd\n";
    };
    Rendered both = render(scene("ConnectShaderLayers \"surface\" \"base\" \"Cout\" \"top\" \"Cs\"\n"
                                 "ConnectShaderLayers \"surface\" \"base\" \"Kout\" \"top\" \"Kd\"\n"));
    REQUIRE(both.errors == 0);
    CHECK(both.channel(0, 4, 4, kR) == Approx(0.125));
    CHECK(both.channel(0, 4, 4, kG) == Approx(0.25));
    CHECK(both.channel(0, 4, 4, kB) == Approx(0.375));
    // Unconnected, the last layer sees the attributes' Cs and its own Kd.
    Rendered none = render(scene(""));
    REQUIRE(none.errors == 0);
    CHECK(none.channel(0, 4, 4, kR) == Approx(1));
    // A connection naming a layer the group does not have is an error; the rest renders.
    Rendered bad = render(scene("ConnectShaderLayers \"surface\" \"base\" \"Cout\" \"nosuch\" \"Cs\"\n"));
    CHECK(bad.errors == 1);
    CHECK(bad.diagnostics.find("no \"surface\" layer \"nosuch\"") != std::string::npos);
    CHECK(bad.channel(0, 4, 4, kR) == Approx(1));
    // A plain Surface afterwards replaces the group.
    Rendered replaced = render(dir.option() + orthoCamera(8, 1) + "WorldBegin\n"
                               "ShaderLayer \"surface\" \"pattern\" \"base\"\n"
                               "Surface \"constant\"\nColor [0.5 0.5 0.5]\n" + kScreenSquare + "WorldEnd\n");
    CHECK(replaced.channel(0, 4, 4, kR) == Approx(0.5));
}
