// What real shaders write that the PRMan, BMRT and Aqsis compilers accept (issue 19's shading
// language points): functions and uniform variables under varying conditions, the writable
// globals of each shader type, illuminance in volumes, untyped texture() from its context,
// PRMan's ray queries, #include search.
#include <cmath>
#include <fstream>

#include "shading/vm_test_support.h"

using namespace reyes;
using namespace reyes::test;

namespace {

std::string compileError(const std::string& source) {
    Diagnostics diag{Collect{}};
    auto s = compileShaderSource(source, "t.sl", {}, diag);
    std::string text = s ? std::string() : diag.text();
    while (!text.empty() && text.back() == '\n') text.pop_back();
    return text;
}

Lights oneDistantLight() {
    Lights lights;
    lights.lights.push_back(bindLightShader(
        library("distantlight"),
        {{"from", {0, 0, 0}, {}}, {"to", {0, 0, 1}, {}}, {"intensity", {0.5f}, {}}}));
    return lights;
}

}  // namespace

TEST_CASE("a function called under a varying condition owns its parameters",
          "[shading][compat][functions]") {
    // Assigning the callee's parameter is not an assignment to a uniform of the caller.
    ShadingGrid g = shade(R"(
        float twice(float a) { a = a * 2; return a; }
        float scaled(float a) { a = a * s; return a; }
        surface t(uniform float k = 3) {
            float x = 0, y = 0;
            if (s > 0.5) { x = twice(k); y = scaled(k); }
            Ci = color (x, y, 0);
        })");
    for (size_t i = 0; i < g.count(); ++i) {
        INFO("point " << i << " s " << g.s[i]);
        CHECK(g.Ci[i].x == Approx(g.s[i] > 0.5f ? 6.0f : 0.0f));
        CHECK(g.Ci[i].y == Approx(g.s[i] > 0.5f ? 3.0f * g.s[i] : 0.0f));
    }
}

TEST_CASE("a function's body leaves the caller's pending values alone",
          "[shading][compat][functions]") {
    // The third call in one expression once took the running sum of the first two as its
    // scratch register (a body's statements released the caller's temporaries): a
    // rectangle's form factor built of four corner() calls came out half of what it is.
    ShadingGrid g = shade(R"(
        float corner(float X; float Y; float h) {
            float x = X / h, y = Y / h;
            float a = sqrt(x * x + 1), b = sqrt(y * y + 1);
            return 0.5 * (x / a * atan(y / a) + y / b * atan(x / b));
        }
        surface t() {
            float three = corner(s, t, 1) + corner(s, t, 1) + corner(s, t, 1);
            float four = corner(s, t, 1) - corner(-s, t, 1) - corner(s, -t, 1) + corner(-s, -t, 1);
            Ci = color(three, four, 0);
        })");
    for (size_t i = 0; i < g.count(); ++i) {
        const float x = g.s[i], y = g.t[i];
        const float a = std::sqrt(x * x + 1), b = std::sqrt(y * y + 1);
        const float corner = 0.5f * (x / a * std::atan(y / a) + y / b * std::atan(x / b));
        INFO("point " << i << " s " << x << " t " << y);
        CHECK(g.Ci[i].x == Approx(3 * corner).margin(1e-5));
        CHECK(g.Ci[i].y == Approx(4 * corner).margin(1e-5));
    }
}

TEST_CASE("fBm with a uniform octaves parameter, called inside a varying if",
          "[shading][compat][functions]") {
    const char* fbm = R"(
        float fbm(point p; uniform float octaves) {
            float sum = 0, amp = 1;
            uniform float i;
            point pp = p;
            for (i = 0; i < octaves; i += 1) { sum += amp * noise(pp); amp *= 0.5; pp *= 2; }
            return sum;
        }
    )";
    ShadingGrid plain = shade(std::string(fbm) + R"(
        surface t(uniform float octaves = 4) { Ci = fbm(P * 3, octaves); })");
    ShadingGrid masked = shade(std::string(fbm) + R"(
        surface t(uniform float octaves = 4) {
            float f = -1;
            if (t > 0.3) f = fbm(P * 3, octaves);
            Ci = f;
        })");
    for (size_t i = 0; i < plain.count(); ++i) {
        INFO("point " << i);
        CHECK(masked.Ci[i].x == Approx(plain.t[i] > 0.3f ? plain.Ci[i].x : -1.0f));
    }
}

TEST_CASE("a uniform value may go into a uniform variable under a varying condition",
          "[shading][compat][uniform]") {
    ShadingGrid g = shade(R"(
        surface t(uniform float n = 4) {
            uniform float i;
            float acc = 0;
            if (s > .5)
                for (i = 0; i < n; i += 1) acc += 1;
            Ci = acc;
        })");
    for (size_t i = 0; i < g.count(); ++i) CHECK(g.Ci[i].x == Approx(g.s[i] > 0.5f ? 4.0f : 0.0f));
    // A varying value into a uniform stays an error, under any condition.
    CHECK(compileError("surface t() { uniform float k = 0; if (s > 0.5) k = s; }") ==
          "t.sl:1:51: error: cannot assign a varying value to uniform 'k'");
}

TEST_CASE("surface shaders may move P and N; lights may set their own N",
          "[shading][compat][globals]") {
    ShadingGrid g = shade(R"(
        surface t() {
            P += N * 0.5;
            setycomp(P, ycomp(P) + 1);
            N = -N;
            Ci = color (xcomp(P), ycomp(P), zcomp(P));
        })");
    ShadingGrid before = planeGrid();
    for (size_t i = 0; i < g.count(); ++i) {
        CHECK(g.P[i].x == Approx(before.P[i].x));
        CHECK(g.P[i].y == Approx(before.P[i].y + 1));
        CHECK(g.P[i].z == Approx(4.5f));
        CHECK(g.Ci[i].z == Approx(4.5f));
        CHECK(g.N[i].z == Approx(1.0f));
    }
    // A light that writes N (Pixie's arealight normalises it) works on its own copy: the lit
    // surface's normals are unchanged, and the light sees the surface's N.
    Diagnostics diag{Collect{}};
    auto light = compileShaderSource(R"(
        light flipper() {
            N = normalize(-N);
            solar() { Cl = color (zcomp(N), 1, 1); }
        })",
                                     "l.sl", {}, diag);
    INFO(diag.text());
    REQUIRE(light);
    Lights lights;
    lights.lights.push_back(bindLightShader(light, {}));
    ShadingGrid lit =
        shade("surface t() { color c = 0; illuminance (P) { c += Cl; } Ci = c; }", {}, lights);
    for (size_t i = 0; i < lit.count(); ++i) {
        CHECK(lit.Ci[i].x == Approx(1.0f));  // the light saw N = (0, 0, -1) and flipped it
        CHECK(lit.N[i].z == Approx(-1.0f));  // the surface's N as it was
    }
}

TEST_CASE("illuminance in a volume shader sees Cl and L", "[shading][compat][volume]") {
    ShadingGrid g = planeGrid();
    g.Ci.assign(g.count(), ShadeVec(0.25f));
    g.Oi.assign(g.count(), ShadeVec(1.0f));
    auto smoke = bindShader(compile(R"(
        volume smokey(float density = 2) {
            color li = 0;
            illuminance (P) { li += Cl * (0.5 + 0.5 * (normalize(L) . normalize(I))); }
            Ci += density * li;
        })"),
                            {});
    smoke->run(g, oneDistantLight());
    // The distant light shines along +z, as I does (P on z = 5 seen from the origin); inside
    // illuminance L points from the point to the light, so L . I = -cos(I, z).
    for (size_t i = 0; i < g.count(); ++i) {
        float cosine = glm::dot(glm::normalize(g.I[i]), ShadeVec(0, 0, 1));
        CHECK(g.Ci[i].x == Approx(0.25f + 2 * 0.5f * (0.5f - 0.5f * cosine)).margin(1e-5));
    }
}

TEST_CASE("untyped texture() takes its type from the expression around it",
          "[shading][compat][texture]") {
    // Km * texture() * N can only be a float texture; Cs * texture() a colour one.
    CHECK(compileError(R"(
        displacement d(float Km = 0.1; string n = "bump.tex") {
            P -= Km * texture(n, s, t) * N;
            N = calculatenormal(P);
        })") == "");
    CHECK(compileError(R"(surface t(string n = "x.tex") { Ci = Cs * texture(n) * 0.5; })") == "");
    CHECK(compileError(R"(surface t(string n = "x.tex") {
        float f = 1 - 0.5 * texture(n);
        point p = P + texture(n) * normalize(N);
        Ci = f * -texture(n);
    })") == "");
    // The float version is the one chosen beside a normal: the missing texture reads as 0, so
    // P stays (a colour version would not have compiled at all).
    ShadingGrid g = shade(R"(surface t() { P += 2 * texture("missing.tex") * N; })");
    ShadingGrid before = planeGrid();
    for (size_t i = 0; i < g.count(); ++i) CHECK(g.P[i].z == Approx(before.P[i].z));
}

TEST_CASE("PRMan's ray queries and photon calls", "[shading][compat][rays]") {
    ShadingGrid g = shade(R"(
        surface t() {
            uniform float depth = -1;
            uniform string kind = "";
            float ok = rayinfo("depth", depth);
            float known = rayinfo("type", kind);
            color ph = photonmap("global.map", P, N, "estimator", 50) + caustic(P, N);
            Ci = color (depth + raylevel() + isshadowray(), ok + known, comp(ph, 0));
            Oi = rayinfo("nosuchthing", depth);
        })");
    for (size_t i = 0; i < g.count(); ++i) {
        CHECK(g.Ci[i].x == 0.0f);  // camera rays are 0 deep
        CHECK(g.Ci[i].y == 2.0f);
        CHECK(g.Ci[i].z == 0.0f);  // no photon maps: black
        CHECK(g.Oi[i].x == 0.0f);
    }
    CHECK(compileError("surface t() { Ci = frobnicate(P); }") ==
          "t.sl:1:20: error: unknown function 'frobnicate'");
}

TEST_CASE("#include finds files in -I folders and beside the shader, for both forms",
          "[shading][compat][include]") {
    fs::path dir = fs::temp_directory_path() / "reyes_sl_include_test";
    fs::remove_all(dir);
    fs::create_directories(dir / "headers");
    fs::create_directories(dir / "shaders");
    std::ofstream(dir / "headers" / "patterns.h") << "#define STRIPE(x) mod(floor(x * 4), 2)\n";
    std::ofstream(dir / "shaders" / "local.h") << "float half(float x) { return x / 2; }\n";
    std::ofstream(dir / "shaders" / "striped.sl")
        << "#include \"patterns.h\"\n#include <local.h>\n"
           "surface striped() { Ci = half(STRIPE(s)); }\n";
    SlCompileOptions options;
    options.includePath.push_back((dir / "headers").string());
    Diagnostics diag{Collect{}};
    auto s = compileShaderFile((dir / "shaders" / "striped.sl").string(), options, diag);
    INFO(diag.text());
    CHECK(s);
    Diagnostics without{Collect{}};
    CHECK_FALSE(compileShaderFile((dir / "shaders" / "striped.sl").string(), {}, without));
    CHECK(without.text().find("cannot find \"patterns.h\"") != std::string::npos);
    fs::remove_all(dir);
}

TEST_CASE("what the Aqsis and PRMan compilers also take", "[shading][compat][extensions]") {
    ShadingGrid g = shade(R"(
        surface t(string mode = "b") {
            uniform color c = color (random(), random(), random());  // one colour per grid
            string m = mode == "a" ? "first" : "second";
            float w = filterwidth(s);
            color p = pow(color (4, 9, 16), 0.5);
            float baked = bake3d("x.ptc", "", P, N, "_area", 1) + texture3d("x.ptc", P, N);
            Ci = color (comp(c, 0), w, comp(p, 1)) + baked + (m == "second" ? 0 : 10);
            Oi = 0.5f;
        })");
    const float first = g.Ci[0].x;
    for (size_t i = 0; i < g.count(); ++i) {
        CHECK(g.Ci[i].x == first);                              // uniform random
        CHECK(g.Ci[i].y == Approx(1.0f / 7.0f).epsilon(1e-4));  // s changes 1/7 per step
        CHECK(g.Ci[i].z == Approx(3.0f));
        CHECK(g.Oi[i].x == 0.5f);
    }
    CHECK(first >= 0.0f);
    CHECK(first < 1.0f);
    // A varying random() still differs from point to point.
    ShadingGrid v = shade("surface t() { Ci = random(); }");
    CHECK(v.Ci[0].x != v.Ci[1].x);
    // Lights see the lit surface's normal as Ns; imagers see s and t; occlusion from a map
    // name is ray traced (no maps here).
    CHECK(compileError(R"(light l() { Cl = Ns . Ns; })") == "");
    CHECK(compileError(R"(imager i() { Ci *= 1 - 0.1 * noise(s * 10, t * 10); })") == "");
    CHECK(compileError(
              R"(surface o() { Ci = 1 - occlusion("occl.map", P, N, 0, "samples", 8); })") == "");
    CHECK(compileError(R"(surface t() { string x = s > 0.5 ? "a" : "b"; })") ==
          "t.sl:1:34: error: '?:' on strings needs a uniform condition (strings are uniform)");
}

TEST_CASE("more of what shader collections write", "[shading][compat][extensions]") {
    // A body local named like a parameter hides it (K-3D's mondometal); an empty declaration
    // in the parameter list (a macro ending in ';'); I in light shaders (Pixie's).
    Diagnostics diag{Collect{}};
    auto s = compileShaderSource(
        "surface t(float roughness = 0.5;;) { float roughness = 2; Ci = roughness; }", "t.sl", {},
        diag);
    INFO(diag.text());
    REQUIRE(s);
    CHECK(diag.text().find("warning: 'roughness' hides the shader parameter") != std::string::npos);
    ShadingGrid g = planeGrid();
    bindShader(s, {{"roughness", {0.25f}, {}}})->run(g, Lights());
    CHECK(g.Ci[0].x == 2.0f);
    CHECK(compileError("surface t() { float a = 1; float a = 2; }") ==
          "t.sl:1:34: error: 'a' is already declared in this scope");
    CHECK(compileError("light l() { Cl = -normalize(I) . normalize(Ns); }") == "");
    // A NaN into spline() reads as 0 (it crashed: a negative segment).
    ShadingGrid n =
        shade("surface t() { float x = s * 1e38 * 1e38; x = x - x; Ci = spline(x, 0, 1, 2, 3); }");
    for (size_t i = 1; i < n.count(); ++i) CHECK(n.Ci[i].x == Approx(1.0f));
}

TEST_CASE("shader-type words name variables inside a shader", "[shading][compat][parser]") {
    // IDscartissue.sl: `color light = ...` (the word starts definitions only at the top).
    ShadingGrid g = shade(R"(
        surface t() {
            color light = color (0.25, 0.5, 1);
            float volume = 2;
            Ci = light * volume;
        })");
    CHECK(g.Ci[0].x == Approx(0.5f));
    CHECK(g.Ci[0].z == Approx(2.0f));
}

TEST_CASE("Pixie's: I normalised by a surface shader, visibility()", "[shading][compat][pixie]") {
    // mirror.sl sets I = normalize(I): the shader's own copy, so that the atmosphere run
    // after it still sees the eye-to-surface vector.
    ShadingGrid g = shade("surface t() { I = normalize(I); Ci = color (length(I), 0, 0); }");
    ShadingGrid before = planeGrid();
    for (size_t i = 0; i < g.count(); ++i) {
        CHECK(g.Ci[i].x == Approx(1.0f));
        CHECK(glm::length(g.I[i]) == Approx(glm::length(before.I[i])));
    }
    // visibility(P1, P2): transmission under its Pixie name (1 without a trace scene).
    ShadingGrid v = shade("surface t() { Ci = visibility(P, P + vector (0, 0, -1)); }");
    CHECK(v.Ci[0].x == 1.0f);
}

TEST_CASE("a colour's or point's components by index, and shadingnormal()", "[shading][compat]") {
    // PRMan's RSL (a student's caustics scene: bb8.sl's Ci[0] * texture_color[0], Pixar's
    // causticlight.sl's shadingnormal(N)): c[i] reads comp(c, i); shadingnormal(N) is
    // faceforward(normalize(N), I).
    ShadingGrid g = shade(R"(
        surface t() {
            color c = color(s, t, 0.25);
            point p = point(1, 2, 3);
            normal n = shadingnormal(N);
            float i = s > 0.5 ? 1 : 0;
            Ci = color(c[0] * 2, c[i] + p[2], n . normalize(N) * (I . N > 0 ? -1 : 1));
        })");
    for (size_t k = 0; k < g.count(); ++k) {
        INFO("point " << k << " s " << g.s[k] << " t " << g.t[k]);
        CHECK(g.Ci[k].x == Approx(2 * g.s[k]));
        CHECK(g.Ci[k].y == Approx((g.s[k] > 0.5f ? g.t[k] : g.s[k]) + 3));
        CHECK(g.Ci[k].z == Approx(1.0f));
    }
}
