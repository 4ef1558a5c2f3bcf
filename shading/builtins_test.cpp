// Built-in functions against their RISpec 3.2 §15 definitions, as tables: each row an
// expression over the grid's s and t and the same definition written in C++, compared at every
// point of a 8 x 6 grid. Lighting built-ins against the sums they are defined as, under a
// known distant and ambient light.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <glm/gtc/matrix_transform.hpp>

#include "shading/compiler.h"
#include "shading/shading.h"
#include "shading/vm_test_support.h"

using namespace reyes;
using namespace reyes::test;

namespace {

struct Row {
    const char* prelude;  // statements before the value (may be "")
    const char* value;    // a float expression
    std::function<float(float s, float t)> reference;
};

using V = glm::vec3;

float refractY(float s) {
    // RISpec: IdotN = I.N, k = 1 - eta^2 (1 - IdotN^2), T = eta I - (eta IdotN + sqrt k) N.
    V I = glm::normalize(V(s - 0.5f, -1, 0)), N(0, 1, 0);
    float eta = 1 / 1.5f, IdotN = glm::dot(I, N), k = 1 - eta * eta * (1 - IdotN * IdotN);
    return k < 0 ? 0.0f : (eta * I - (eta * IdotN + std::sqrt(k)) * N).y;
}

float specularBrdf(float s, float t) {
    V L = glm::normalize(V(s, 0, -1)), N(0, 0, -1), Vv = glm::normalize(V(0, t, -1));
    V H = glm::normalize(L + Vv);
    return std::pow(std::max(0.0f, glm::dot(N, H)), 8 / 0.2f);  // PRMan's 8 / roughness
}

void checkRows(const std::vector<Row>& rows, const glm::mat4& shaderToCurrent = glm::mat4(1.0f),
               const Lights& lights = Lights()) {
    for (const Row& row : rows) {
        const std::string source = std::string("surface t() {\n") + row.prelude +
                                   "\n    float value = " + row.value +
                                   ";\n    Ci = color(value, 0, 0);\n    Oi = 1;\n}\n";
        ShadingGrid g = planeGrid();
        Diagnostics diag{Collect{}};
        auto shader = bindShader(compile(source), {}, &diag, &shaderToCurrent);
        shader->run(g, lights);
        INFO(row.prelude << " " << row.value);
        for (size_t k = 0; k < g.count(); ++k) {
            INFO("s " << g.s[k] << " t " << g.t[k]);
            CHECK(g.Ci[k].x == Approx(row.reference(g.s[k], g.t[k])).margin(1e-5).epsilon(1e-5));
        }
    }
}

}  // namespace

TEST_CASE("math built-ins: the RISpec 3.2 §15.1 table", "[shading][builtins]") {
    const float pi = kPi;
    checkRows({
        {"", "PI", [&](float, float) { return pi; }},
        {"", "radians(s * 90)", [&](float s, float) { return s * 90 * pi / 180; }},
        {"", "degrees(s)", [&](float s, float) { return s * 180 / pi; }},
        {"", "sin(s * 3)", [](float s, float) { return std::sin(s * 3); }},
        {"", "cos(s * 3)", [](float s, float) { return std::cos(s * 3); }},
        {"", "tan(s)", [](float s, float) { return std::tan(s); }},
        {"", "asin(s * 2 - 1)", [](float s, float) { return std::asin(s * 2 - 1); }},
        {"", "acos(t * 2 - 1)", [](float, float t) { return std::acos(t * 2 - 1); }},
        {"", "atan(s - 0.5)", [](float s, float) { return std::atan(s - 0.5f); }},
        {"", "atan(s - 0.5, t - 0.4)",
         [](float s, float t) { return std::atan2(s - 0.5f, t - 0.4f); }},
        {"", "pow(s + 0.5, t * 3)", [](float s, float t) { return std::pow(s + 0.5f, t * 3); }},
        {"", "exp(s * 2)", [](float s, float) { return std::exp(s * 2); }},
        {"", "sqrt(t)", [](float, float t) { return std::sqrt(t); }},
        {"", "inversesqrt(s + 0.5)", [](float s, float) { return 1 / std::sqrt(s + 0.5f); }},
        {"", "log(s + 0.1)", [](float s, float) { return std::log(s + 0.1f); }},
        {"", "log(s + 0.1, 2)", [](float s, float) { return std::log(s + 0.1f) / std::log(2.0f); }},
        {"", "mod(s * 5 - 2, 1.5)",
         [](float s, float) {
             float a = s * 5 - 2;
             return a - 1.5f * std::floor(a / 1.5f);
         }},
        {"", "abs(s - 0.5)", [](float s, float) { return std::fabs(s - 0.5f); }},
        {"", "sign(s - 0.5)",
         [](float s, float) { return s > 0.5f   ? 1.0f
                                     : s < 0.5f ? -1.0f
                                                : 0.0f; }},
        {"", "floor(s * 3 - 1)", [](float s, float) { return std::floor(s * 3 - 1); }},
        {"", "ceil(s * 3 - 1)", [](float s, float) { return std::ceil(s * 3 - 1); }},
        {"", "round(s * 5 - 2.3)", [](float s, float) { return std::round(s * 5 - 2.3f); }},
        {"", "min(s, t)", [](float s, float t) { return std::min(s, t); }},
        {"", "max(s, t)", [](float s, float t) { return std::max(s, t); }},
        {"", "clamp(s * 2 - 0.5, 0, 1)",
         [](float s, float) { return std::clamp(s * 2 - 0.5f, 0.0f, 1.0f); }},
        // RISpec's order of tests when min > max: min below min, else max (PRMan, Aqsis).
        {"", "clamp(s - 0.5, 0.005, 0)",
         [](float s, float) { return s - 0.5f < 0.005f ? 0.005f : 0.0f; }},
        {"", "mix(1, 3, s)", [](float s, float) { return 1 + 2 * s; }},
        {"", "step(0.5, s)", [](float s, float) { return s < 0.5f ? 0.0f : 1.0f; }},
        {"", "smoothstep(0.2, 0.8, s)",
         [](float s, float) {
             if (s < 0.2f) return 0.0f;
             if (s >= 0.8f) return 1.0f;
             float x = (s - 0.2f) / 0.6f;
             return x * x * (3 - 2 * x);
         }},
        {"", "comp(max(color(s, 1 - s, 0.5), color(0.5)), 1)",
         [](float s, float) { return std::max(1 - s, 0.5f); }},
        {"", "comp(mix(color(0), color(2, 4, 6), color(s, t, 1)), 1)",
         [](float, float t) { return 4 * t; }},
    });
}

TEST_CASE("geometric built-ins: the RISpec 3.2 §15.2 table", "[shading][builtins]") {
    // The shader's own space: scaled by (2, 3, 4), then moved to (10, 20, 30).
    const glm::mat4 shaderToCurrent =
        glm::scale(glm::translate(glm::mat4(1.0f), glm::vec3(10, 20, 30)), glm::vec3(2, 3, 4));
    checkRows(
        {
            {"", "xcomp(point(s, t, 2))", [](float s, float) { return s; }},
            {"", "length(vector(s, t, 2))", [](float s, float t) { return std::sqrt(s * s + t * t + 4); }},
            {"", "distance(point(s, 0, 0), point(0, t, 0))", [](float s, float t) { return std::hypot(s, t); }},
            {"", "xcomp(normalize(vector(s + 1, t, 2)))",
             [](float s, float t) { return (s + 1) / std::sqrt((s + 1) * (s + 1) + t * t + 4); }},
            {"", "xcomp(reflect(vector(s, -1, 0), normal(0, 1, 0)))", [](float s, float) { return s; }},
            {"", "ycomp(reflect(vector(s, -1, 0), normal(0, 1, 0)))", [](float, float) { return 1.0f; }},
            {"", "ycomp(refract(normalize(vector(s - 0.5, -1, 0)), normal(0, 1, 0), 1 / 1.5))",
             [](float s, float) { return refractY(s); }},
            {"", "zcomp(faceforward(normal(0, 0, 1), vector(s, t, 1)))", [](float, float) { return -1.0f; }},
            {"", "zcomp(faceforward(normal(0, 0, 1), vector(s, t, -1)))", [](float, float) { return 1.0f; }},
            {"point p = point(1, 2, 3);\n    setxcomp(p, s);\n    setzcomp(p, t);",
             "xcomp(p) + 10 * ycomp(p) + 100 * zcomp(p)", [](float s, float t) { return s + 20 + 100 * t; }},
            {"", "ycomp(transform(\"shader\", \"current\", point(1, s, 0)))", [](float s, float) { return 20 + 3 * s; }},
            {"", "ycomp(vtransform(\"shader\", \"current\", vector(1, s, 0)))", [](float s, float) { return 3 * s; }},
            // Normals by the inverse transpose: (1, s, 0) scaled by (1/2, 1/3, 1/4).
            {"", "ycomp(ntransform(\"shader\", \"current\", normal(1, s, 0)))", [](float s, float) { return s / 3; }},
            {"", "xcomp(transform(\"current\", \"shader\", point(10 + s, 20, 30)))", [](float s, float) { return s / 2; }},
            {"", "depth(point(0, 0, 1 + 10 * t))", [](float, float t) { return t; }},
            {"", "Deriv(3 * s + 2 * t, s)", [](float, float) { return 3.0f; }},
            {"", "Du(s * 4) * du", [](float, float) { return 4.0f / 7; }},
            {"", "area(P)", [](float, float) { return 1.0f / 35; }},
            {"", "comp(specularbrdf(normalize(vector(s, 0, -1)), normal(0, 0, -1), normalize(vector(0, t, -1)), 0.2), 0)",
             [](float s, float t) { return specularBrdf(s, t); }},
            // Matrices: row-major for row vectors (the translation in row 3); translate,
            // rotate and scale apply before the matrix, as the RI calls do.
            {"", "comp(translate(matrix 1, vector(s, 2, 3)), 3, 0)", [](float s, float) { return s; }},
            {"", "ycomp(transform(rotate(matrix 1, PI / 2, vector(0, 0, 1)), point(s + 1, 0, 0)))",
             [](float s, float) { return s + 1; }},
            {"", "xcomp(transform(scale(translate(matrix 1, vector(10, 0, 0)), point(2, 2, 2)), point(s, 0, 0)))",
             [](float s, float) { return 2 * s + 10; }},
            {"matrix m = 1;\n    setcomp(m, 3, 1, s);", "ycomp(transform(m, point(0, 0, 0)))",
             [](float s, float) { return s; }},
            {"", "determinant(scale(matrix 1, point(s + 1, 2, 3)))", [](float s, float) { return 6 * (s + 1); }},
            {"", "ptlined(point(0, 0, 0), point(1, 0, 0), point(s * 2, t, 0))",
             [](float s, float t) { return s * 2 > 1 ? std::hypot(s * 2 - 1, t) : t; }},
        },
        shaderToCurrent, [] {
            Lights l;
            l.hither = 1;
            l.yon = 11;
            return l;
        }());
}

TEST_CASE("lighting built-ins are the sums over the lights they are defined as",
          "[shading][builtins][lights]") {
    // An ambient light of 0.3 and a distant light of 0.8 shining down +z (towards the grid,
    // whose N is (0, 0, -1)); the normal tilts with s.
    Lights lights;
    Diagnostics diag{Collect{}};
    lights.lights.push_back(bindLightShader(library("ambientlight"), {{"intensity", {0.3f}, {}}}));
    lights.lights.push_back(bindLightShader(library("distantlight"),
                                            {{"intensity", {0.8f}, {}}, {"from", {0, 0, 0}, {}}, {"to", {0, 0, 1}, {}}}));
    const V L(0, 0, -1);  // surface to light
    auto Nof = [](float s) { return glm::normalize(V(s - 0.5f, 0, -1)); };
    auto Vof = [](float s, float t) { return -glm::normalize(V(s, t, 5)); };  // -I normalised
    const char* prelude = "normal Nn = normalize(normal(s - 0.5, 0, -1));\n    vector Vn = -normalize(I);";
    checkRows(
        {
            {prelude, "comp(ambient(), 0)", [](float, float) { return 0.3f; }},
            {prelude, "comp(diffuse(Nn), 0)", [&](float s, float) { return 0.8f * std::max(0.0f, glm::dot(Nof(s), L)); }},
            {prelude, "comp(specular(Nn, Vn, 0.25), 0)",
             [&](float s, float t) {
                 V H = glm::normalize(L + Vof(s, t));
                 return 0.8f * std::pow(std::max(0.0f, glm::dot(Nof(s), H)), 8 / 0.25f);
             }},
            {prelude, "comp(phong(Nn, Vn, 12), 0)",
             [&](float s, float t) {
                 V v = Vof(s, t), n = Nof(s), R = -v - 2 * glm::dot(-v, n) * n;
                 return 0.8f * std::pow(std::max(0.0f, glm::dot(R, L)), 12.0f);
             }},
            // Without a trace scene the ray-traced calls give their neutral values.
            {prelude, "occlusion(P, Nn, 16)", [](float, float) { return 0.0f; }},
            {prelude, "comp(transmission(P, P + vector(0, 0, -1)), 0)", [](float, float) { return 1.0f; }},
            {prelude, "comp(trace(P, Vn), 0)", [](float, float) { return 0.0f; }},
        },
        glm::mat4(1.0f), lights);
}

TEST_CASE("random() stays in [0, 1), differs from point to point and from call to call",
          "[shading][builtins]") {
    ShadingGrid g = shade(R"(
        surface t() {
            float a = random(), b = random();
            color c = random();
            Ci = color(a, b, comp(c, 1));
            Oi = 1;
        })");
    double sum = 0;
    int same = 0;
    for (size_t k = 0; k < g.count(); ++k) {
        for (int c = 0; c < 3; ++c) {
            CHECK(g.Ci[k][c] >= 0);
            CHECK(g.Ci[k][c] < 1);
            sum += g.Ci[k][c];
        }
        if (g.Ci[k].x == g.Ci[k].y) ++same;
        if (k > 0 && g.Ci[k].x == g.Ci[k - 1].x) ++same;
    }
    CHECK(same == 0);
    // The mean of 3 x 48 uniform numbers: 0.5 within 4 standard deviations (0.024 each).
    CHECK(sum / double(3 * g.count()) == Approx(0.5).margin(0.1));
}
