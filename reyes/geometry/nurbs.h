// Non-uniform rational B-spline patches (RISpec 3.2 NuPatch) of any order, with trim curves
// (TrimCurve, Attribute "trimcurve" "sense").
#pragma once

#include <memory>
#include <vector>

#include "reyes/frame.h"
#include "reyes/geometry/patch.h"

namespace reyes {

struct NuPatchInput {
    int nu = 0, uorder = 0, nv = 0, vorder = 0;
    std::vector<float> uknot, vknot;
    float umin = 0, umax = 1, vmin = 0, vmax = 1;
    std::vector<std::vector<Vec4>> points;  ///< per key, nu * nv homogeneous (x w, y w, z w, w)
    std::vector<float> keyTimes{0.0f};
    std::shared_ptr<const Primvars> primvars;
};

std::shared_ptr<PrimitiveFactory> makeNuPatch(NuPatchInput input);

/// Trim loops flattened to polygons in (u, v), and the point test of a trim sense. The
/// loops' inside (even-odd) is what is kept by default (Attribute "trimcurve" "sense"
/// "inside", as PRMan and Aqsis have it: a circle on a square leaves the disc), their
/// outside under "outside".
class TrimRegion {
  public:
    TrimRegion(const TrimLoops& loops, bool keepInside);
    /// True where the surface is cut away.
    bool trimmed(float u, float v) const;
    bool empty() const { return polygons_.empty(); }

  private:
    std::vector<std::vector<Vec2>> polygons_;
    bool keepInside_;
};

}  // namespace reyes
