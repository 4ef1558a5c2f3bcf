#include <catch2/catch.hpp>

#include "shading/shading.h"

using namespace reyes;

namespace {

// A 4 x 3 grid over u in [0, 1], v in [0, 2] holding f(u, v).
template <class F>
ShadingGrid gridOf(F f, std::vector<float>& values) {
    ShadingGrid g;
    g.nu = 4;
    g.nv = 3;
    g.du = 0.25f;
    g.dv = 2.0f / 3.0f;
    values.resize(g.count());
    for (int j = 0; j <= g.nv; ++j)
        for (int i = 0; i <= g.nu; ++i) values[g.index(i, j)] = f(i * g.du, j * g.dv);
    return g;
}

}  // namespace

TEST_CASE("grid derivatives are exact for linear functions, centred for quadratics",
          "[shading][derivatives]") {
    std::vector<float> f, du, dv;
    ShadingGrid g = gridOf([](float u, float v) { return 3 * u - 2 * v + 1; }, f);
    gridDerivatives(g, f, du, dv);
    for (size_t k = 0; k < f.size(); ++k) {
        CHECK(du[k] == Approx(3));
        CHECK(dv[k] == Approx(-2));
    }
    ShadingGrid q = gridOf([](float u, float v) { return u * u + v * v; }, f);
    gridDerivatives(q, f, du, dv);
    // Centred differences of a quadratic are exact inside the grid: d/du = 2u.
    CHECK(du[q.index(2, 1)] == Approx(2 * 0.5f));
    CHECK(dv[q.index(2, 1)] == Approx(2 * (2.0f / 3.0f)));
}

TEST_CASE("calculatenormal of a plane is Du(P) x Dv(P)", "[shading][derivatives]") {
    ShadingGrid g;
    g.nu = 2;
    g.nv = 2;
    g.du = 0.5f;
    g.dv = 0.5f;
    std::vector<ShadeVec> P(g.count()), N;
    for (int j = 0; j <= 2; ++j)
        for (int i = 0; i <= 2; ++i) P[g.index(i, j)] = ShadeVec(2 * i * 0.5f, 0, 3 * j * 0.5f);
    calculateNormals(g, P, N);
    // dP/du = (2,0,0), dP/dv = (0,0,3): N = (0,-6,0)
    for (const ShadeVec& n : N) {
        CHECK(n.x == Approx(0).margin(1e-6));
        CHECK(n.y == Approx(-6));
        CHECK(n.z == Approx(0).margin(1e-6));
    }
}
