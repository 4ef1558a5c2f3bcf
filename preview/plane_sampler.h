// Hemisphere sampling by rasterisation (book §5.3): the scene drawn from the record's position
// onto one plane perpendicular to its normal, with a 126.87 degree field of view (the plane
// four times as wide as it is far), border pixels stretched over the directions the plane
// misses (eq. 5.5-5.12), irradiance and gradients summed over its pixels (eq. 5.13-5.14).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "icache/hemisphere.h"
#include "preview/preview.h"

namespace preview {

/// What the rasteriser draws: world-space triangles and the radiance leaving each vertex
/// (direct light x reflectance for one bounce), interpolated across the triangles.
struct RadianceMesh {
    std::vector<Vec3> P, L;
    std::vector<uint32_t> triangles;  ///< three vertex indices each
};

/// The sums of the plane's N x N pixels, precomputed once per resolution.
class PlaneSampling {
  public:
    explicit PlaneSampling(int resolution = 64);
    int resolution() const { return n_; }
    /// The projected solid angle of all pixels with their stretched borders: pi (a test).
    double totalWeight() const;
    /// The estimate from one rendered plane: `pixels[k * N + j]` is pixel column j (local x,
    /// the frame's t), row k (local y, b): incoming radiance rgb and distance in w (0: nothing
    /// seen there, the radiance is the background's).
    icache::HemisphereEstimate estimate(const icache::Frame& frame, const Vec4* pixels,
                                        float tangentCosine = 0.17364818f) const;

  private:
    int n_;
    // Per pixel: cosine-weighted solid angle (with the border band), the rotation-gradient
    // vector in the local tangent plane (integral of n x d), the mean direction, and the
    // factor 4 cos^2 theta / N of eq. 5.14.
    std::vector<float> weight_, cosine_, translation_;
    std::vector<glm::vec2> rotation_;
    std::vector<Vec3> direction_;
};

/// Draws record hemispheres on the GPU: many records per read-back, each in its own tile.
class GlPlaneRenderer {
  public:
    /// Null with `why` when no GL context can be made.
    static std::unique_ptr<GlPlaneRenderer> create(int resolution, std::string* why);
    virtual ~GlPlaneRenderer() = default;
    virtual void setMesh(const RadianceMesh& mesh, const Vec3& background) = 0;
    /// One plane per (P[i], N[i]), its near plane `near[i]` from the centre (the ray
    /// offset; one value: the same for all): pixels as PlaneSampling::estimate() reads them,
    /// N * N per record, one after the other.
    virtual void render(const std::vector<Vec3>& P, const std::vector<Vec3>& N, const std::vector<float>& near,
                        std::vector<Vec4>& pixels) = 0;
};

}  // namespace preview
