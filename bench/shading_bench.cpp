// Shading-language throughput: the shipped plastic shader with a distantlight and a
// pointlight (also shading-language shaders) over 1M points in grids of 16 x 16, against the
// same shading written by hand in C++ over the same grids, side by side; and the compile time
// of the whole standard library.
//
//   shading_bench [--points N] [--repeat R]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "shading/compiler.h"
#include "shading/shading.h"

using namespace reyes;
namespace fs = std::filesystem;

namespace {

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

// A 16 x 16 grid (17 x 17 points) on a bumpy patch in front of the camera.
ShadingGrid makeGrid(int index) {
    ShadingGrid g;
    g.nu = g.nv = 16;
    g.du = g.dv = 1.0f / 16;
    size_t n = g.count();
    g.P.resize(n);
    g.N.resize(n);
    g.Ng.resize(n);
    g.I.resize(n);
    g.dPdu.assign(n, ShadeVec(1, 0, 0));
    g.dPdv.assign(n, ShadeVec(0, 1, 0));
    g.u.resize(n);
    g.v.resize(n);
    g.s.resize(n);
    g.t.resize(n);
    g.Cs.assign(n, ShadeVec(0.8f, 0.5f, 0.3f));
    g.Os.assign(n, ShadeVec(1.0f));
    for (int j = 0; j <= 16; ++j)
        for (int i = 0; i <= 16; ++i) {
            size_t k = g.index(i, j);
            float u = float(i) / 16, v = float(j) / 16;
            float x = float(index % 64) + u - 32, y = float(index / 64 % 64) + v - 32;
            g.P[k] = ShadeVec(x * 0.1f, y * 0.1f, 10 + 0.3f * std::sin(x + y));
            ShadeVec nn(0.3f * std::cos(x + y), 0.3f * std::cos(x + y), -1);
            g.N[k] = g.Ng[k] = nn / std::sqrt(glm::dot(nn, nn));
            g.I[k] = g.P[k];
            g.u[k] = g.s[k] = u;
            g.v[k] = g.t[k] = v;
        }
    return g;
}

struct Lights : ShadingServices {
    std::vector<std::shared_ptr<const LightShader>> lights;
    size_t lightCount() const override { return lights.size(); }
    void illuminate(size_t i, const ShadingGrid& g, LightSample& out) const override {
        lights[i]->illuminate(g, out);
    }
};

// The same shaders by hand: plastic (Ka 1, Kd .5, Ks .5, roughness .1), a distantlight from
// (0, 0, 0) to (1, -1, 1) of intensity 0.8 and a pointlight at (2, 2, 5) of intensity 20.
void handPlastic(ShadingGrid& g) {
    const size_t n = g.count();
    g.Ci.resize(n);
    g.Oi.resize(n);
    const ShadeVec distantDir = glm::normalize(ShadeVec(1, -1, 1));
    const ShadeVec lightPos(2, 2, 5);
    const float exponent = 8.0f / 0.1f;  // PRMan's specular
    for (size_t i = 0; i < n; ++i) {
        ShadeVec Nn = glm::normalize(g.N[i]);
        ShadeVec Nf = glm::dot(g.I[i], Nn) > 0 ? -Nn : Nn;
        ShadeVec V = -glm::normalize(g.I[i]);
        ShadeVec diffuse(0.0f), specular(0.0f);
        auto add = [&](const ShadeVec& Cl, const ShadeVec& toLight) {
            ShadeVec Ln = glm::normalize(toLight);
            float c = glm::dot(Nf, Ln);
            if (c <= 0) return;
            diffuse += Cl * c;
            ShadeVec H = glm::normalize(Ln + V);
            specular += Cl * std::pow(std::max(0.0f, glm::dot(Nf, H)), exponent);
        };
        add(ShadeVec(0.8f), -distantDir);
        ShadeVec d = lightPos - g.P[i];
        add(ShadeVec(20.0f / glm::dot(d, d)), d);
        g.Oi[i] = g.Os[i];
        g.Ci[i] = g.Os[i] * (g.Cs[i] * (1.0f * ShadeVec(0.0f) + 0.5f * diffuse) +
                             ShadeVec(1.0f) * 0.5f * specular);
    }
}

}  // namespace

int main(int argc, char** argv) {
    long points = 1000000;
    int repeat = 3;
    for (int i = 1; i + 1 < argc; ++i) {
        if (!std::strcmp(argv[i], "--points")) points = std::atol(argv[++i]);
        if (!std::strcmp(argv[i], "--repeat")) repeat = std::atoi(argv[++i]);
    }
    fs::path dir = fs::path(REYES_SOURCE_DIR) / "shading" / "shaders";

    // Compile time of the whole standard library.
    double best = 1e30;
    int files = 0;
    for (int r = 0; r < 5; ++r) {
        double t0 = now();
        files = 0;
        for (const auto& e : fs::directory_iterator(dir)) {
            if (e.path().extension() != ".sl") continue;
            Diagnostics diag{Collect{}};
            if (!compileShaderFile(e.path().string(), {}, diag)) {
                std::fprintf(stderr, "%s", diag.text().c_str());
                return 1;
            }
            ++files;
        }
        best = std::min(best, now() - t0);
    }
    std::printf("standard library: %d shaders compiled in %.1f ms (best of 5)\n", files,
                best * 1e3);

    Diagnostics diag{Collect{}};
    auto plastic = compileShaderFile((dir / "plastic.sl").string(), {}, diag);
    auto distant = compileShaderFile((dir / "distantlight.sl").string(), {}, diag);
    auto point = compileShaderFile((dir / "pointlight.sl").string(), {}, diag);
    if (!plastic || !distant || !point) {
        std::fprintf(stderr, "%s", diag.text().c_str());
        return 1;
    }
    Lights lights;
    lights.lights.push_back(bindLightShader(
        distant, {{"intensity", {0.8f}, {}}, {"from", {0, 0, 0}, {}}, {"to", {1, -1, 1}, {}}}));
    lights.lights.push_back(
        bindLightShader(point, {{"intensity", {20.0f}, {}}, {"from", {2, 2, 5}, {}}}));
    auto surface = bindShader(plastic, {});

    const int gridPoints = 17 * 17;
    int grids = int((points + gridPoints - 1) / gridPoints);
    std::vector<ShadingGrid> base;
    for (int k = 0; k < grids; ++k) base.push_back(makeGrid(k));
    std::vector<ShadingGrid> a = base, b = base;

    double vmBest = 1e30, handBest = 1e30;
    for (int r = 0; r < repeat; ++r) {
        double t0 = now();
        for (ShadingGrid& g : a) surface->run(g, lights);
        double t1 = now();
        for (ShadingGrid& g : b) handPlastic(g);
        double t2 = now();
        vmBest = std::min(vmBest, t1 - t0);
        handBest = std::min(handBest, t2 - t1);
    }
    // The two must agree, or the comparison means nothing.
    double maxDiff = 0;
    for (size_t k = 0; k < a.size(); ++k)
        for (size_t i = 0; i < a[k].count(); ++i)
            for (int c = 0; c < 3; ++c)
                maxDiff = std::max(maxDiff, double(std::fabs(a[k].Ci[i][c] - b[k].Ci[i][c])));
    double total = double(grids) * gridPoints;
    std::printf("plastic + distantlight + pointlight over %.0f points (%d grids of 17x17), one "
                "thread, best of %d:\n",
                total, grids, repeat);
    std::printf("  shading language  %8.1f ms  %6.1f M points/s\n", vmBest * 1e3,
                total / vmBest / 1e6);
    std::printf("  hand-written C++  %8.1f ms  %6.1f M points/s\n", handBest * 1e3,
                total / handBest / 1e6);
    std::printf("  interpreted / hand-written: %.2fx (largest difference in Ci %.2g)\n",
                vmBest / handBest, maxDiff);
    return 0;
}
