// The quadrics of RISpec 3.2 §5.4 (sphere, cone, cylinder, hyperboloid, paraboloid, disk,
// torus), partial sweeps included, as patch sources with analytic positions, derivatives and
// bounds. Deformation blur: one parameter set per motion key.
#pragma once

#include <memory>
#include <vector>

#include "reyes/geometry/patch.h"

namespace reyes {

enum class QuadricType { Sphere, Cone, Cylinder, Hyperboloid, Paraboloid, Disk, Torus };

/// The RIB arguments of one quadric request (up to 7 numbers) at one motion key.
struct QuadricParams {
    float a[7] = {};
};

std::shared_ptr<PatchSource> makeQuadric(QuadricType type, std::vector<QuadricParams> keys,
                                         std::vector<float> keyTimes);

}  // namespace reyes
