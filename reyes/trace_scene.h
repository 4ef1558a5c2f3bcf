// The ray-trace version of a frame (book §3.2.1): every primitive visible to rays diced once,
// coarsely, into triangles for raytrace::Scene, with the largest distance between the fine
// REYES surface and the coarse one recorded per primitive, so that rays leaving the fine
// surface are offset past their own coarse surface.
//
// The rate is Attribute "trace" "float tessellation" [f]: triangle edges of about f times the
// primitive's bounding-box diagonal, whatever the camera (0: the camera's dicing rate). The
// scene is in world space; primitives drawn more than once (ObjectInstance) at a camera-free
// rate are diced once and placed as Embree instances.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <vector>

#include "raytrace/scene.h"
#include "reyes/camera.h"
#include "reyes/frame.h"

namespace reyes {

class Stats;

struct TraceSceneCounts {
    size_t primitives = 0;  ///< primitives visible to rays (procedural expansions included)
    size_t triangles = 0, instancedTriangles = 0, instances = 0;
    double diceSeconds = 0, buildSeconds = 0;
    float maxError = 0;  ///< the largest fine-to-coarse distance (world units)
};

/// The shape of an area light: the coarse triangles of the primitives that follow its
/// AreaLightSource, in world space at shutter open, for sampling by area.
struct LightShape {
    std::vector<Vec3> P;     ///< three corners per triangle
    std::vector<Vec3> N;     ///< unit normal per triangle, on the side that emits
    std::vector<float> cdf;  ///< running sum of the triangle areas
    float area = 0;
    float offset = 0;        ///< the largest offset of its primitives
    /// For each of cdf.size() equal steps of u1, the triangle its start falls in: the search
    /// for a triangle starts there (an area light diced into hundreds of triangles was
    /// searched by halving for every shadow ray, 13% of a Cornell box's cached render).
    std::vector<uint32_t> guide;
    /// Builds `guide`, once every triangle is in.
    void finish();
    /// The point and normal for (u1, u2) in [0, 1)^2, uniform by area.
    void sample(float u1, float u2, Vec3& p, Vec3& n) const;
};

/// One primitive diced for rays as TraceScene dices it, at `fraction` of its bound's diagonal
/// (0: the camera's rate), in object space at shutter open. Tests dice fine surfaces with it.
struct TraceDicing {
    std::vector<Vec3> P, N;  ///< vertices; N as shading orients it (unit length)
    std::vector<uint32_t> triangles;
    float errorBound = 0;  ///< object space
};
TraceDicing diceForTrace(const FramePrimitive& fp, const Camera& camera,
                         const MotionTransform& worldToCamera, float fraction);

/// What rays leaving a primitive need to know of it: their offset and the user id its
/// meshes carry (raytrace::Ray::offset and ::from).
struct RaySource {
    float offset = 0;
    uint32_t user = raytrace::kNone;
};

class TraceScene {
  public:
    /// Dices and builds on the cores of the calling task arena.
    TraceScene(const FrameScene& frame, const Camera& camera);

    const raytrace::Scene& rays() const { return scene_; }
    /// The offset of rays leaving primitive `ctx` (world units): a little more than its
    /// fine-to-coarse distance plus its displacement bound, or Attribute "trace" "offset".
    /// Primitives the scene does not know (those procedurals make while buckets render)
    /// get the largest offset of the scene.
    float offsetFor(const PrimitiveContext* ctx) const;
    /// The offset and the user id of rays leaving primitive `ctx` (user kNone where the
    /// scene does not know it).
    RaySource sourceFor(const PrimitiveContext* ctx) const;
    size_t primitiveCount() const { return prims_.size(); }
    /// The primitive a hit's SurfacePoint::user names.
    std::shared_ptr<const PrimitiveContext> primitive(uint32_t user) const {
        return user < prims_.size() ? prims_[user] : nullptr;
    }
    const Mat4& cameraToWorld() const { return cameraToWorld_; }
    const Mat4& worldToCamera() const { return worldToCamera_; }
    /// Ray time in [0, 1] of a shutter time.
    float rayTime(float shutterTime) const;
    const TraceSceneCounts& counts() const { return counts_; }
    /// Rays traced so far, by kind (for --stats).
    mutable std::atomic<uint64_t> shadowRays{0}, occlusionRays{0}, traceRays{0};
    /// The shape of the area light `binding` declared (null: it has no geometry).
    const LightShape* lightShape(const ShaderBinding* binding) const {
        auto it = lightShapes_.find(binding);
        return it != lightShapes_.end() && it->second.area > 0 ? &it->second : nullptr;
    }
    void report(Stats& stats) const;

  private:
    raytrace::Scene scene_;
    std::vector<std::shared_ptr<const PrimitiveContext>> prims_;
    std::map<const PrimitiveContext*, RaySource> sources_;
    std::map<const ShaderBinding*, LightShape> lightShapes_;
    float fallbackOffset_ = 0;
    Mat4 cameraToWorld_{1.0f}, worldToCamera_{1.0f};
    float open_ = 0, close_ = 0;
    TraceSceneCounts counts_;
};

}  // namespace reyes
