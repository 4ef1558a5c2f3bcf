// Ambient occlusion caching (book §3.4): occlusion is irradiance under a uniform unit sky
// (eq. 3.1), so the same records, gradients and heuristics cache it; only the samples differ:
// each ray brings visibility, 1 when it escapes (within maxDistance) and 0 when it hits.
#pragma once

#include <functional>

#include "icache/cache.h"

namespace icache {

/// Distance to the first hit along a ray from P in unit direction d (infinity: none).
using HitDistance = std::function<float(const Vec3& P, const Vec3& d)>;

/// A hemisphere sampler whose radiance samples are visibilities: records made with it hold
/// pi A(p) as their irradiance (eq. 3.1).
HemisphereSampler visibilitySampler(HitDistance hit, float maxDistance = 1e30f);

/// The unoccluded fraction A(p) in [0, 1] from a cache of visibility records (false: none
/// reaches p).
bool queryOcclusion(const Cache& cache, const Vec3& p, const Vec3& n, float& A,
                    float smoothing = 1.0f);

}  // namespace icache
