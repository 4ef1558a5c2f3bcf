// The compiler and the grid interpreter: values on known grids, masked control flow against a
// per-point C++ reference, built-ins against their RISpec definitions, and the standard shaders
// against analytic lighting.
#include "shading/vm.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>

#include "shading/compiler.h"
#include "shading/shading.h"
#include "shading/vm_test_support.h"
#include "util/diagnostics.h"

using namespace reyes;
using namespace reyes::test;

namespace {

std::string compileError(const std::string& source) {
    Diagnostics diag{Collect{}};
    compileShaderSource(source, "t.sl", {}, diag);
    return diag.lines().empty() ? std::string() : diag.lines().front();
}

}  // namespace

TEST_CASE("expressions run over the whole grid", "[shading][vm]") {
    ShadingGrid g = shade(R"(
        surface t(float k = 2; color tint = color (0.5, 0.25, 1)) {
            float a = s * k + t;
            point p = P + vector (1, 2, 3);
            Ci = color (a, zcomp(p), N . (0, 0, -1)) * tint;
            Oi = (s > 0.5) ? 1 : 0.25;
        })",
                          {{"k", {3.0f}, {}}});
    for (size_t i = 0; i < g.count(); ++i) {
        float a = g.s[i] * 3 + g.t[i];
        CHECK(g.Ci[i].x == Approx(a * 0.5f));
        CHECK(g.Ci[i].y == Approx(8 * 0.25f));
        CHECK(g.Ci[i].z == Approx(1));
        CHECK(g.Oi[i].x == Approx(g.s[i] > 0.5f ? 1 : 0.25f));
    }
}

TEST_CASE("varying control flow runs each point its own way", "[shading][vm][masks]") {
    // Nested varying if/while/for with break, continue and a function returning early.
    ShadingGrid g = shade(R"(
        float steps(float x) {
            if (x > 0.8) return -1;
            float n = 0;
            while (x < 1) { x += 0.15; n += 1; if (n > 4) break; }
            return n;
        }
        surface t() {
            float acc = 0, i;
            for (i = 0; i < 8; i += 1) {
                if (i == 2) continue;
                if (i > 6 * s) break;
                acc += i;
                float j = 0;
                while (j < 3) { j += 1; if (t > 0.5 && j == 2) break 2; }
            }
            Ci = color (acc, steps(t), i);
        })");
    auto steps = [](float x) {
        if (x > 0.8f) return -1.0f;
        float n = 0;
        while (x < 1) {
            x += 0.15f;
            n += 1;
            if (n > 4) break;
        }
        return n;
    };
    for (size_t k = 0; k < g.count(); ++k) {
        float acc = 0, i;
        bool out = false;
        for (i = 0; i < 8 && !out; i += 1) {
            if (i == 2) continue;
            if (i > 6 * g.s[k]) break;
            acc += i;
            float j = 0;
            while (j < 3) {
                j += 1;
                if (g.t[k] > 0.5f && j == 2) {
                    out = true;
                    break;
                }
            }
            if (out) break;
        }
        INFO("point " << k << " s " << g.s[k] << " t " << g.t[k]);
        CHECK(g.Ci[k].x == Approx(acc));
        CHECK(g.Ci[k].y == Approx(steps(g.t[k])));
        CHECK(g.Ci[k].z == Approx(i));
    }
}

TEST_CASE("an endless loop stops at the iteration limit with a warning", "[shading][vm][masks]") {
    // The smoke march of the Advanced RenderMan book with min(max()) clamping: a step of 0
    // forever for the points that reached the end. Here half the grid loops without end.
    Diagnostics diag{Collect{}};
    RuntimeDiagnosticsScope scope(diag);
    ShadingGrid g = shade(R"(
        surface t() {
            float d = 0, n = 0;
            while (d <= 1) { d += (s > 0.5) ? 0 : 0.25; n += 1; }
            Ci = color (n, d, 1);
        })");
    size_t endless = 0;
    for (size_t k = 0; k < g.count(); ++k) {
        if (g.s[k] > 0.5f) {
            ++endless;
            CHECK(g.Ci[k].x == Approx(double(sl::kMaxLoopIterations)));
        } else {
            CHECK(g.Ci[k].x == Approx(5));
        }
        CHECK(g.Ci[k].z == 1);
    }
    CHECK(endless > 0);
    REQUIRE(diag.lines().size() == 1);
    CHECK(diag.lines().front().find("without ending") != std::string::npos);
}

TEST_CASE("built-ins follow their RISpec definitions", "[shading][vm][builtins]") {
    ShadingGrid g = shade(R"(
        surface t() {
            float x = s * 4 - 2;
            color hsv = ctransform("hsv", color (0.25, 0.5, 1));
            Ci = color (mod(x, 1.5), smoothstep(-1, 1, x), clamp(x, -0.5, 0.5));
            Oi = color (mix(2, 4, t), step(0, x), pow(2, x)) + hsv * 0;
            color back = ctransform("hsv", "rgb", hsv);
            if (abs(comp(back, 0) - 0.25) + abs(comp(back, 2) - 1) > 1e-5) Oi = -1;
        })");
    for (size_t k = 0; k < g.count(); ++k) {
        float x = g.s[k] * 4 - 2;
        float t = std::clamp((x + 1) / 2, 0.0f, 1.0f);
        CHECK(g.Ci[k].x == Approx(x - 1.5f * std::floor(x / 1.5f)));
        CHECK(g.Ci[k].y == Approx(t * t * (3 - 2 * t)));
        CHECK(g.Ci[k].z == Approx(std::clamp(x, -0.5f, 0.5f)));
        CHECK(g.Oi[k].x == Approx(2 + 2 * g.t[k]));
        CHECK(g.Oi[k].y == Approx(x < 0 ? 0 : 1));
        CHECK(g.Oi[k].z == Approx(std::pow(2.0f, x)));
    }
}

TEST_CASE("derivatives on a known grid", "[shading][vm][derivatives]") {
    // s = u, so Du(s*s) = 2u (centred differences are exact for a quadratic inside the grid).
    ShadingGrid g = shade(R"(
        surface t() {
            float f = s * s + 3 * t;
            Ci = color (Du(f), Dv(f), area(P));
            normal n = calculatenormal(P);
            Oi = color (xcomp(n), ycomp(n), zcomp(n));
        })");
    for (int j = 0; j <= g.nv; ++j)
        for (int i = 1; i < g.nu; ++i) {
            size_t k = g.index(i, j);
            CHECK(g.Ci[k].x == Approx(2 * g.u[k]).margin(1e-4));
            CHECK(g.Ci[k].y == Approx(3).margin(1e-4));
            CHECK(g.Ci[k].z == Approx(g.du * g.dv).margin(1e-5));
            CHECK(std::fabs(g.Oi[k].z) == Approx(1).margin(1e-4));
        }
}

TEST_CASE("matte under a distantlight: Kd * intensity * max(0, N.L)", "[shading][vm][stdlib]") {
    Lights lights;
    lights.lights.push_back(bindLightShader(
        library("distantlight"),
        {{"intensity", {0.8f}, {}}, {"from", {0, 0, 0}, {}}, {"to", {0.6f, 0, 0.8f}, {}}}));
    lights.lights.push_back(bindLightShader(library("ambientlight"), {{"intensity", {0.1f}, {}}}));
    ShadingGrid g = planeGrid();
    bindShader(library("matte"), {{"Kd", {0.7f}, {}}, {"Ka", {1.0f}, {}}})->run(g, lights);
    // The light travels along (0.6, 0, 0.8); towards it is (-0.6, 0, -0.8); N faces (0, 0, -1).
    float expected = 0.7f * 0.8f * 0.8f + 0.1f;
    for (size_t k = 0; k < g.count(); ++k) CHECK(g.Ci[k].x == Approx(expected).epsilon(0.01));
}

TEST_CASE("plastic's highlight sits where the mirror direction meets the light",
          "[shading][vm][stdlib]") {
    // A pointlight at the eye (0, 0, 0): the highlight of the plane z = 5 is at the point
    // nearest the eye, the grid's corner (0, 0); it falls off with the angle.
    Lights lights;
    lights.lights.push_back(bindLightShader(library("pointlight"), {{"intensity", {25.0f}, {}}}));
    ShadingGrid g = planeGrid();
    bindShader(library("plastic"), {{"Kd", {0.0f}, {}}, {"Ks", {1.0f}, {}}, {"Ka", {0.0f}, {}},
                                    {"roughness", {0.1f}, {}}})
        ->run(g, lights);
    size_t corner = g.index(0, 0), mid = g.index(3, 0), far = g.index(g.nu, g.nv);
    CHECK(g.Ci[corner].x == Approx(1.0f).epsilon(0.01));  // intensity 25 / 5^2, N.H = 1
    CHECK(g.Ci[corner].x > g.Ci[mid].x);
    CHECK(g.Ci[mid].x > g.Ci[far].x);
    // Width: at each point N.H, H halfway between the eye and the light (both at the origin:
    // H = -normalize(P)), raised to 8/roughness (PRMan's), times the light's 1/d^2.
    for (size_t k : {mid, far}) {
        ShadeVec toEye = glm::normalize(-g.P[k]);
        float nh = glm::dot(ShadeVec(0, 0, -1), toEye);
        float fall = 25.0f / glm::dot(g.P[k], g.P[k]);
        CHECK(g.Ci[k].x == Approx(fall * std::pow(nh, 80.0f)).epsilon(0.01));
    }
}

TEST_CASE("spotlight cone: full inside, smoothstep across the edge, none outside",
          "[shading][vm][stdlib]") {
    Lights lights;
    const float cone = 0.1f, delta = 0.05f;
    lights.lights.push_back(bindLightShader(
        library("spotlight"), {{"from", {0, 0, 0}, {}},
                               {"to", {0, 0, 1}, {}},
                               {"coneangle", {cone}, {}},
                               {"conedeltaangle", {delta}, {}},
                               {"beamdistribution", {0.0f}, {}},
                               {"intensity", {25.0f}, {}}}));
    ShadingGrid g = planeGrid(20, 1);
    bindShader(library("matte"), {{"Kd", {1.0f}, {}}, {"Ka", {0.0f}, {}}})->run(g, lights);
    for (int i = 0; i <= g.nu; ++i) {
        size_t k = g.index(i, 0);
        float d2 = glm::dot(g.P[k], g.P[k]);
        float angle = std::acos(5.0f / std::sqrt(d2));
        float x = std::cos(angle), lo = std::cos(cone), hi = std::cos(cone - delta);
        float edge = x < lo ? 0 : x >= hi ? 1 : ((x - lo) / (hi - lo)) * ((x - lo) / (hi - lo)) *
                                                    (3 - 2 * (x - lo) / (hi - lo));
        float cosine = 5.0f / std::sqrt(d2);  // N . L
        INFO("point " << i << " angle " << angle);
        CHECK(g.Ci[k].x == Approx(25.0f / d2 * edge * cosine).margin(1e-4));
    }
}

TEST_CASE("compile errors name the place and what is wrong", "[shading][vm][errors]") {
    CHECK(compileError("surface t() { Ci = nosuch; }") ==
          "t.sl:1:20: error: undeclared variable 'nosuch'");
    CHECK(compileError("surface t() { Ci = frobnicate(1); }") ==
          "t.sl:1:20: error: unknown function 'frobnicate'");
    CHECK(compileError("surface t() { Ci = normalize(\"x\"); }") ==
          "t.sl:1:20: error: no version of 'normalize' takes (string)");
    CHECK(compileError("surface t(uniform float k = 1) { k = s; }") ==
          "t.sl:1:36: error: cannot assign a varying value to uniform 'k'");
    CHECK(compileError("surface t() { color c = N; }") ==
          "t.sl:1:25: error: cannot use a normal as a color");
    CHECK(compileError("surface t() { break; }") == "t.sl:1:15: error: break outside a loop");
    CHECK(compileError("surface t() { Ng = 0; }") ==
          "t.sl:1:15: error: 'Ng' cannot be assigned in a surface shader");
    CHECK(compileError("float f(float x) { return f(x); } surface t() { Ci = f(1); }") ==
          "t.sl:1:27: error: 'f' calls itself (shading-language functions cannot recurse)");
    CHECK(compileError("light l() { illuminance (P) { Cl = 1; } }") ==
          "t.sl:1:13: error: illuminance is for surface and volume shaders");
    CHECK(compileError("surface t(float k) { }") ==
          "t.sl:1:17: error: parameter 'k' needs a default value");
}

TEST_CASE("the whole standard library compiles", "[shading][vm][stdlib]") {
    fs::path dir = fs::path(REYES_SOURCE_DIR) / "shading" / "shaders";
    int count = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
        if (entry.path().extension() != ".sl") continue;
        Diagnostics diag{Collect{}};
        auto s = compileShaderFile(entry.path().string(), {}, diag);
        INFO(entry.path().string() << "\n" << diag.text());
        CHECK(s);
        ++count;
    }
    CHECK(count == 33);  // shading/shaders/README.md lists them
}

TEST_CASE("noise, pnoise and cellnoise", "[shading][vm][noise]") {
    ShadingGrid g = planeGrid(40, 40);
    auto shader = bindShader(compile(R"(
        surface t() {
            point p = point (s * 7.3, t * 5.1, 0.37);
            float n = noise(p);
            float lattice = noise(point (floor(s * 7), floor(t * 5), 2));
            float periodic = pnoise(s * 8, 4) - pnoise(s * 8 + 4, 4);
            color cn = color noise(p);
            Ci = color (n, lattice, periodic);
            Oi = color (cellnoise(floor(s * 4) + 0.25) - cellnoise(floor(s * 4) + 0.75),
                        cellnoise(s * 4), comp(cn, 0) - comp(cn, 1));
        })"),
                             {});
    shader->run(g, Lights());
    double sum = 0, sumSq = 0;
    float lo = 1, hi = 0;
    bool componentsDiffer = false;
    for (size_t k = 0; k < g.count(); ++k) {
        float n = g.Ci[k].x;
        lo = std::min(lo, n);
        hi = std::max(hi, n);
        sum += n;
        sumSq += n * n;
        CHECK(g.Ci[k].y == Approx(0.5f).margin(1e-6));  // gradient noise is 0.5 on the lattice
        CHECK(g.Ci[k].z == Approx(0.0f).margin(1e-6));  // period 4: the same 4 further on
        CHECK(g.Oi[k].x == Approx(0.0f).margin(1e-6));  // cellnoise: constant inside a cell
        CHECK(g.Oi[k].y >= 0.0f);
        CHECK(g.Oi[k].y < 1.0f);
        componentsDiffer = componentsDiffer || std::fabs(g.Oi[k].z) > 1e-3f;
    }
    double mean = sum / double(g.count()), var = sumSq / double(g.count()) - mean * mean;
    CHECK(lo >= 0.0f);
    CHECK(hi <= 1.0f);
    CHECK(mean == Approx(0.5).margin(0.05));
    CHECK(var > 0.002);  // it varies
    CHECK(componentsDiffer);
    // Continuity: neighbours 0.18 noise units apart differ by far less than the range.
    for (int j = 0; j <= g.nv; ++j)
        for (int i = 0; i < g.nu; ++i)
            CHECK(std::fabs(g.Ci[g.index(i + 1, j)].x - g.Ci[g.index(i, j)].x) < 0.25f);
}

TEST_CASE("string functions: format, concat, match", "[shading][vm][strings]") {
    ShadingGrid g = shade(R"(
        surface t(string name = "brick") {
            string s = format("%s-%03d.%g", name, 7, 0.5);
            string c = concat(s, ".tx");
            Ci = color (match("^brick-007\\.0\\.5\\.tx$", c), match("stone", c), 0);
        })");
    CHECK(g.Ci[0].x == 1.0f);
    CHECK(g.Ci[0].y == 0.0f);
}

TEST_CASE("spline: catmull-rom through its control values, other bases", "[shading][vm][spline]") {
    ShadingGrid g = shade(R"(
        surface t() {
            // Catmull-rom over 0, 1, 4, 9, 16, 25: n - 3 = 3 segments, 1..4, 4..9, 9..16.
            float cr = spline(s, 0, 1, 4, 9, 16, 25);
            float lin = spline("linear", s, 0, 10, 30);
            color c = spline("bezier", t, color 0, color 1, color 1, color 0);
            float knots[6] = {0, 1, 4, 9, 16, 25};
            float fromArray = spline(s, knots);
            Ci = color (cr, lin, comp(c, 1));
            Oi = color (fromArray - cr, 0, 0);
        })");
    for (size_t k = 0; k < g.count(); ++k) {
        float s = g.s[k], t = g.t[k];
        // Catmull-rom reproduces quadratics: the control values are x^2 at x = 0..5 and the
        // curve runs from x = 1 to 4, so the value at s is (1 + 3 s)^2.
        CHECK(g.Ci[k].x == Approx((1 + 3 * s) * (1 + 3 * s)).margin(1e-3));
        CHECK(g.Ci[k].y == Approx(s < 0.5f ? 20 * s : 10 + 40 * (s - 0.5f)).margin(1e-4));
        // A bezier 0, 1, 1, 0 is 3 t (1 - t).
        CHECK(g.Ci[k].z == Approx(3 * t * (1 - t)).margin(1e-5));
        CHECK(g.Oi[k].x == Approx(0).margin(1e-6));  // the array form gives the same curve
    }
}

TEST_CASE("arrays with varying indices", "[shading][vm][arrays]") {
    ShadingGrid g = shade(R"(
        surface t() {
            float a[4] = {1, 2, 3, 4};
            float i = floor(s * 3.99);
            a[i] = a[i] * 10;
            Ci = color (a[0], a[1], a[i]);
        })");
    for (size_t k = 0; k < g.count(); ++k) {
        int i = int(std::floor(g.s[k] * 3.99f));
        CHECK(g.Ci[k].x == Approx(i == 0 ? 10 : 1));
        CHECK(g.Ci[k].y == Approx(i == 1 ? 20 : 2));
        CHECK(g.Ci[k].z == Approx(float(i + 1) * 10));
    }
}

TEST_CASE("fresnel, setcomp, ptlined, rotate, determinant", "[shading][vm][builtins]") {
    ShadingGrid g = shade(R"(
        surface t() {
            float kr, kt;
            vector R, T;
            vector dir = normalize(vector (s - 0.5, 0, 1));
            fresnel(dir, normal (0, 0, -1), 1 / 1.5, kr, kt, R, T);
            point p = point (1, 2, 3);
            setycomp(p, 7);
            setcomp(p, 2, s);
            float d = ptlined(point (0, 0, 0), point (2, 0, 0), point (1, t, 0));
            point r = rotate(point (1, 0, 0), PI / 2, point (0, 0, 0), point (0, 0, 1));
            float det = determinant(matrix (2, 0, 0, 0,  0, 3, 0, 0,  0, 0, 4, 0,  0, 0, 0, 1));
            Ci = color (kr + kt, kr, ycomp(p) + zcomp(p));
            Oi = color (d, ycomp(r), det);
        })");
    for (size_t k = 0; k < g.count(); ++k) {
        CHECK(g.Ci[k].x == Approx(1));  // energy is kept
        // At normal incidence ((n1 - n2) / (n1 + n2))^2 = 0.04 for glass; more at grazing.
        if (std::fabs(g.s[k] - 0.5f) < 1e-6f) CHECK(g.Ci[k].y == Approx(0.04).epsilon(0.01));
        CHECK(g.Ci[k].y >= 0.039f);
        CHECK(g.Ci[k].z == Approx(7 + g.s[k]));
        CHECK(g.Oi[k].x == Approx(g.t[k]).margin(1e-6));
        CHECK(g.Oi[k].y == Approx(1).margin(1e-6));
        CHECK(g.Oi[k].z == Approx(24));
    }
}

TEST_CASE("metal, shinymetal and paintedplastic follow their definitions", "[shading][vm][stdlib]") {
    Lights lights;
    lights.lights.push_back(bindLightShader(library("pointlight"), {{"intensity", {25.0f}, {}}}));
    lights.lights.push_back(bindLightShader(library("ambientlight"), {{"intensity", {0.2f}, {}}}));
    auto run = [&](const std::string& name, std::vector<ShaderArgument> args) {
        ShadingGrid g = planeGrid();
        g.Cs.assign(g.count(), ShadeVec(0.8f, 0.6f, 0.4f));
        bindShader(library(name), args)->run(g, lights);
        return g;
    };
    // metal: Cs (Ka ambient + Ks specular); the pointlight at the eye lights (0, 0) head on.
    ShadingGrid metal = run("metal", {{"Ks", {1.0f}, {}}, {"Ka", {1.0f}, {}}, {"roughness", {0.1f}, {}}});
    size_t k = metal.index(0, 0);
    CHECK(metal.Ci[k].x == Approx(0.8f * (0.2f + 1.0f)).epsilon(0.01));
    CHECK(metal.Ci[k].z == Approx(0.4f * (0.2f + 1.0f)).epsilon(0.01));
    // shinymetal with no map is metal; paintedplastic with no map is plastic.
    ShadingGrid shiny = run("shinymetal", {{"Ks", {1.0f}, {}}, {"Ka", {1.0f}, {}}, {"roughness", {0.1f}, {}}});
    ShadingGrid painted = run("paintedplastic", {});
    ShadingGrid plastic = run("plastic", {});
    for (size_t i = 0; i < metal.count(); ++i) {
        CHECK(shiny.Ci[i].x == Approx(metal.Ci[i].x));
        CHECK(painted.Ci[i].y == Approx(plastic.Ci[i].y));
    }
}

TEST_CASE("depthcue blends by depth between the clipping planes", "[shading][vm][stdlib]") {
    Lights lights;
    lights.hither = 0;
    lights.yon = 10;  // the plane at z = 5 is at depth 0.5
    ShadingGrid g = planeGrid();
    g.Ci.assign(g.count(), ShadeVec(1.0f));
    g.Oi.assign(g.count(), ShadeVec(1.0f));
    bindShader(library("depthcue"), {{"mindistance", {0.0f}, {}}, {"maxdistance", {1.0f}, {}},
                                     {"background", {0, 0, 0}, {}}})
        ->run(g, lights);
    for (size_t i = 0; i < g.count(); ++i) CHECK(g.Ci[i].x == Approx(0.5f));
}

TEST_CASE("filterstep: the step box-filtered over a range or the point's footprint",
          "[shading][vm][builtins]") {
    ShadingGrid g = shade(R"(
        surface t() {
            Ci = color (filterstep(0.5, s - 0.1, s + 0.1), filterstep(0.45, s),
                        filterstep(0.45, s, "width", 2));
        })");
    const float w = 1.0f / 7.0f;  // s changes by 1/7 per micropolygon across, not at all down
    for (size_t k = 0; k < g.count(); ++k) {
        float s = g.s[k];
        CHECK(g.Ci[k].x == Approx(std::clamp((s + 0.1f - 0.5f) / 0.2f, 0.0f, 1.0f)).margin(1e-5));
        CHECK(g.Ci[k].y == Approx(std::clamp((s + w / 2 - 0.45f) / w, 0.0f, 1.0f)).margin(1e-4));
        CHECK(g.Ci[k].z == Approx(std::clamp((s + w - 0.45f) / (2 * w), 0.0f, 1.0f)).margin(1e-4));
    }
}

TEST_CASE("gather's outputs are checked when it compiles", "[shading][vm][gather]") {
    CHECK(compileError("surface t() { color c = 0; gather(\"\", P, N, 1, 4, \"surface:Cx\", c) "
                       "{ Ci = c; } }")
              .find("gather knows the outputs") != std::string::npos);
    CHECK(compileError("surface t() { uniform float l = 0; gather(\"\", P, N, 1, 4, "
                       "\"ray:length\", l) { Ci = l; } }")
              .find("needs a varying float variable") != std::string::npos);
    CHECK(compileError("surface t() { gather(\"\", P, N, 1) { Ci = 1; } }")
              .find("gather takes") != std::string::npos);
    // Without a renderer's rays every ray misses: the else branch runs once per sample.
    ShadingGrid g = shade("surface t() { float hits = 0, misses = 0; vector d = 0;\n"
                          "  gather(\"\", P, N, PI / 2, 8, \"ray:direction\", d) { hits += 1; }\n"
                          "  else { misses += 1; }\n"
                          "  Ci = color(hits, misses, length(d)); }");
    CHECK(g.Ci[0].x == 0.0f);
    CHECK(g.Ci[0].y == 8.0f);
    CHECK(g.Ci[0].z == Approx(1.0f));
}

TEST_CASE("matrix \"space\" casts: the matrix, then that space to current", "[shading][vm][spaces]") {
    // The shader's space sits at (10, 20, 30) in current space.
    const glm::mat4 shaderToCurrent = glm::translate(glm::mat4(1.0f), glm::vec3(10, 20, 30));
    ShadingGrid g = planeGrid();
    Diagnostics diag{Collect{}};
    auto shader = bindShader(compile(R"(
        surface t() {
            matrix m = matrix "shader" 1;
            matrix scaled = matrix "shader" (2, 0, 0, 0,  0, 2, 0, 0,  0, 0, 2, 0,  0, 0, 0, 1);
            point a = transform(m, point (1, 2, 3));
            point b = transform("shader", "current", point (1, 2, 3));
            Ci = color a;
            Oi = color transform(scaled, point (s, 2, 3));
            if (distance(a, b) > 1e-5) Oi = -1;
            if (comp(matrix "current" 1, 3, 0) != 0) Oi = -2;
        })"), {}, &diag, &shaderToCurrent);
    shader->run(g, Lights());
    for (size_t k = 0; k < g.count(); ++k) {
        CHECK(g.Ci[k].x == Approx(11));
        CHECK(g.Ci[k].y == Approx(22));
        CHECK(g.Ci[k].z == Approx(33));
        CHECK(g.Oi[k].x == Approx(10 + 2 * g.s[k]));
        CHECK(g.Oi[k].y == Approx(24));
        CHECK(g.Oi[k].z == Approx(36));
    }
}
