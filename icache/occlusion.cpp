#include "icache/occlusion.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace icache {

HemisphereSampler visibilitySampler(HitDistance hit, float maxDistance) {
    return [hit = std::move(hit), maxDistance](const Vec3& P, const Vec3&, const std::vector<Vec3>& dirs,
                                               std::vector<RadianceSample>& out) {
        for (size_t i = 0; i < dirs.size(); ++i) {
            const float r = hit(P, dirs[i]);
            const bool visible = !(r <= maxDistance);
            // Rays beyond maxDistance count as escaping, for the spacing too.
            out[i] = RadianceSample{Color(visible ? 1.0f : 0.0f),
                                    visible ? std::numeric_limits<float>::infinity() : r};
        }
    };
}

bool queryOcclusion(const Cache& cache, const Vec3& p, const Vec3& n, float& A, float smoothing) {
    Interpolated out;
    if (!cache.query(p, n, out, smoothing)) return false;
    // eq. 3.1: A = E / pi under the unit sky
    A = std::clamp(out.E.x / 3.14159265f, 0.0f, 1.0f);
    return true;
}

}  // namespace icache
