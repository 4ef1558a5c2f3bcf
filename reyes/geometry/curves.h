// Curves (RISpec 3.2 §5.6): linear and cubic (any basis and step), periodic or not, width or
// constantwidth, as ribbons facing the camera or, with N, oriented by it. Points: disks
// facing the camera.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "reyes/frame.h"
#include "reyes/primvars.h"

namespace reyes {

struct CurvesInput {
    bool cubic = false;
    bool periodic = false;
    std::vector<int> nvertices;
    std::array<float, 16> vbasis{};
    int vstep = 3;
    std::vector<std::vector<Vec3>> P;  ///< per key
    std::vector<float> keyTimes{0.0f};
    std::vector<float> width;  ///< per varying value; empty: constantwidth
    float constantWidth = 1;
    std::vector<Vec3> N;  ///< per varying value; empty: facing the camera
    std::shared_ptr<const Primvars> primvars;
};

std::shared_ptr<PrimitiveFactory> makeCurves(CurvesInput input);

struct PointsInput {
    std::vector<std::vector<Vec3>> P;  ///< per key
    std::vector<float> keyTimes{0.0f};
    std::vector<float> width;  ///< per point; empty: constantwidth
    float constantWidth = 1;
    std::shared_ptr<const Primvars> primvars;
};

std::shared_ptr<PrimitiveFactory> makePoints(PointsInput input);

}  // namespace reyes
