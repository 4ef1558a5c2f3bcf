#include "shading/shading.h"

namespace reyes {

ShadingVar* ShadingGrid::findOutput(const std::string& name) {
    for (ShadingVar& v : outputs)
        if (v.name == name) return &v;
    return nullptr;
}

const ShadingVar* ShadingGrid::findInput(const std::string& name) const {
    for (const ShadingVar& v : inputs)
        if (v.name == name) return &v;
    return nullptr;
}

namespace {

// d/du and d/dv by differences along grid rows and columns, divided by the parameter steps.
template <class T>
void derivatives(const ShadingGrid& g, const std::vector<T>& f, std::vector<T>& dfdu,
                 std::vector<T>& dfdv) {
    const int nx = g.nu + 1, ny = g.nv + 1;
    dfdu.assign(f.size(), T(0));
    dfdv.assign(f.size(), T(0));
    const float du = g.du != 0 ? g.du : 1.0f;
    const float dv = g.dv != 0 ? g.dv : 1.0f;
    for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
            size_t k = g.index(i, j);
            if (nx > 1) {
                int i0 = i > 0 ? i - 1 : i, i1 = i + 1 < nx ? i + 1 : i;
                dfdu[k] = (f[g.index(i1, j)] - f[g.index(i0, j)]) / (float(i1 - i0) * du);
            }
            if (ny > 1) {
                int j0 = j > 0 ? j - 1 : j, j1 = j + 1 < ny ? j + 1 : j;
                dfdv[k] = (f[g.index(i, j1)] - f[g.index(i, j0)]) / (float(j1 - j0) * dv);
            }
        }
    }
}

}  // namespace

void gridDerivatives(const ShadingGrid& g, const std::vector<float>& f, std::vector<float>& dfdu,
                     std::vector<float>& dfdv) {
    derivatives(g, f, dfdu, dfdv);
}

void gridDerivatives(const ShadingGrid& g, const std::vector<ShadeVec>& p,
                     std::vector<ShadeVec>& dpdu, std::vector<ShadeVec>& dpdv) {
    derivatives(g, p, dpdu, dpdv);
}

void calculateNormals(const ShadingGrid& g, const std::vector<ShadeVec>& p,
                      std::vector<ShadeVec>& n) {
    std::vector<ShadeVec> dpdu, dpdv;
    derivatives(g, p, dpdu, dpdv);
    n.resize(p.size());
    for (size_t k = 0; k < p.size(); ++k) n[k] = glm::cross(dpdu[k], dpdv[k]);
}

}  // namespace reyes
