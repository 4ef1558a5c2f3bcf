// Stratified cosine-weighted hemisphere sampling and what one hemisphere of radiance samples
// gives a cache record: irradiance (eq. 2.2), rotation and translation gradients (eq. 2.4,
// 2.5), distance to surfaces (eq. 2.13, 2.14) and dominant directions (§4.2.4.2).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace icache {

using Vec3 = glm::vec3;
using Color = glm::vec3;

/// M x N cells over the hemisphere, equal in projected area, N about pi M (§2.1).
struct Stratification {
    int M = 1, N = 3;
    int count() const { return M * N; }
    /// The stratification with about `samples` cells.
    static Stratification forSamples(int samples);
};

/// An orthonormal frame: tangent t, bitangent b, normal n.
struct Frame {
    Vec3 t{1, 0, 0}, b{0, 1, 0}, n{0, 0, 1};
    static Frame around(const Vec3& n);
    Vec3 toWorld(const Vec3& local) const { return local.x * t + local.y * b + local.z * n; }
};

/// What the renderer's ray tracing returns for one cell's ray: incoming radiance and the
/// distance to what it hit (infinity for a miss).
struct RadianceSample {
    Color L{0.0f};
    float r = 0;
};

/// The directions of one stratified hemisphere (eq. 2.3), cell (j, k) at index j * N + k,
/// jittered by a generator seeded with `seed` (the same seed gives the same directions).
void hemisphereDirections(const Frame& frame, const Stratification& s, uint32_t seed,
                          std::vector<Vec3>& directions);

/// Adaptive super-sampling of a hemisphere's cells (Radiance's, [WLS98] in the book's §2.1):
/// after one ray per cell, the cells whose luminance differs most from a neighbour's, by more
/// than `contrast` times the hemisphere's mean, get three more rays, one in each quarter of the
/// cell their first ray did not fall in, and keep the mean of the four (still one unbiased
/// estimate per cell: each quarter's ray is uniform in it). At most `fraction` of the cells
/// (an extra 3 x fraction of the rays). Returns the cells refined, their indices in `cells`
/// and their three extra directions each (cell by cell) in `extra`.
struct SuperSampling {
    float fraction = 0.125f;
    float contrast = 0.5f;
};
void superSampleCells(const Frame& frame, const Stratification& s, uint32_t seed,
                      const std::vector<RadianceSample>& samples, const SuperSampling& options,
                      std::vector<uint32_t>& cells, std::vector<Vec3>& extra);
/// Folds the extra rays' samples (three per refined cell, in `cells`' order) into the cells.
void foldSuperSamples(const std::vector<uint32_t>& cells, const std::vector<RadianceSample>& extra,
                      std::vector<RadianceSample>& samples);

struct HemisphereEstimate {
    Color E{0.0f};
    /// per colour channel, world space (eq. 2.4)
    Vec3 rotationGradient[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    /// per colour channel, world space (eq. 2.5)
    Vec3 translationGradient[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    float harmonicDistance = 0;   ///< eq. 2.13 (infinity when every ray missed)
    float minimumDistance = 0;    ///< eq. 2.14, rays near the tangent plane left out
    /// per channel, unit (or zero when no light came)
    Vec3 dominant[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
};

/// Estimates from the cells' samples (index j * N + k, the directions' order). Rays within
/// `tangentCosine` of the tangent plane (cos theta below it) are left out of the minimum.
HemisphereEstimate estimate(const Frame& frame, const Stratification& s,
                            const std::vector<Vec3>& directions,
                            const std::vector<RadianceSample>& samples,
                            float tangentCosine = 0.17364818f);

}  // namespace icache
