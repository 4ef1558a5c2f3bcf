// Bilinear and bicubic patches and patch meshes (RISpec 3.2 §5.5): every standard basis or an
// explicit one, with its step; periodic or not in u and v; P, Pw (rational) or Pz (height field).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "reyes/geometry/meshpatch.h"

namespace reyes {

struct PatchMeshInput {
    bool bicubic = false;
    int nu = 0, nv = 0;
    bool uperiodic = false, vperiodic = false;
    std::array<float, 16> ubasis{}, vbasis{};
    int ustep = 3, vstep = 3;
    std::vector<std::vector<Vec4>> points;  ///< per key: nu * nv homogeneous control points
    std::vector<float> keyTimes{0.0f};
    std::shared_ptr<const Primvars> primvars;
};

std::shared_ptr<PrimitiveFactory> makePatchMesh(PatchMeshInput input);

/// Control points from a parameter list: P, Pw or Pz (Pz: x and y follow the grid, 0..1).
std::vector<Vec4> patchPoints(const ParamList& params, int nu, int nv);

}  // namespace reyes
