// Test helpers for the interpreter's tests: a known grid, lights as services, compiling and
// running a surface shader on it.
#pragma once

#include <catch2/catch.hpp>
#include <filesystem>

#include "shading/compiler.h"
#include "shading/shading.h"
#include "util/constants.h"

namespace reyes::test {

namespace fs = std::filesystem;

// An nu x nv grid on the plane z = 5 facing the camera: u, v, s, t over [0, 1], P = (u, v, 5),
// N = (0, 0, -1), I = P, Cs = 1, Os = 1.
inline ShadingGrid planeGrid(int nu = 7, int nv = 5) {
    ShadingGrid g;
    g.nu = nu;
    g.nv = nv;
    g.du = 1.0f / float(nu);
    g.dv = 1.0f / float(nv);
    size_t n = g.count();
    g.P.resize(n);
    g.N.assign(n, ShadeVec(0, 0, -1));
    g.Ng = g.N;
    g.I.resize(n);
    g.dPdu.assign(n, ShadeVec(1, 0, 0));
    g.dPdv.assign(n, ShadeVec(0, 1, 0));
    g.u.resize(n);
    g.v.resize(n);
    g.s.resize(n);
    g.t.resize(n);
    g.Cs.assign(n, ShadeVec(1.0f));
    g.Os.assign(n, ShadeVec(1.0f));
    for (int j = 0; j <= nv; ++j)
        for (int i = 0; i <= nu; ++i) {
            size_t k = g.index(i, j);
            float u = float(i) * g.du, v = float(j) * g.dv;
            g.u[k] = g.s[k] = u;
            g.v[k] = g.t[k] = v;
            g.P[k] = ShadeVec(u, v, 5);
            g.I[k] = g.P[k];
        }
    return g;
}

struct Lights : ShadingServices {
    std::vector<std::shared_ptr<const LightShader>> lights;
    float hither = 0, yon = 0;  // Clipping, when yon > hither
    size_t lightCount() const override { return lights.size(); }
    bool option(const std::string& name, ShaderValue& out) const override {
        if (name != "Clipping" || !(yon > hither)) return false;
        out.floats = {hither, yon};
        return true;
    }
    void illuminate(size_t index, const ShadingGrid& grid, LightSample& out) const override {
        lights[index]->illuminate(grid, out);
    }
};

inline std::shared_ptr<const CompiledShader> compile(const std::string& source) {
    Diagnostics diag{Collect{}};
    auto s = compileShaderSource(source, "test.sl", {}, diag);
    INFO(diag.text());
    REQUIRE(s);
    return s;
}

inline std::shared_ptr<const CompiledShader> library(const std::string& name) {
    Diagnostics diag{Collect{}};
    auto s = compileShaderFile(
        (fs::path(REYES_SOURCE_DIR) / "shading" / "shaders" / (name + ".sl")).string(), {}, diag);
    INFO(diag.text());
    REQUIRE(s);
    return s;
}

// Runs a surface shader and returns the grid.
inline ShadingGrid shade(const std::string& source, const std::vector<ShaderArgument>& args = {},
                  const Lights& lights = Lights()) {
    ShadingGrid g = planeGrid();
    auto shader = bindShader(compile(source), args);
    shader->run(g, lights);
    return g;
}

}  // namespace reyes::test

