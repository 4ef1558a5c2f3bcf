// The light that leaves the trace scene's vertices (direct light x Cs, as indirect light sees
// it): the GPU preview draws it on its sampling planes (book §5.3), and Option "icache"
// "string hitlight" ["vertex"] interpolates it at hemisphere rays' hits in place of shading
// each hit (book §3.2.1: the rays of a record are averaged into one value, so the coarse
// geometry they see may carry coarse light).
#pragma once

#include <unordered_map>
#include <vector>

#include "reyes/ray_services.h"
#include "reyes/trace_scene.h"

namespace reyes {

/// A world-space hit as shading sees it: in camera space.
raytrace::SurfacePoint toCameraHit(const TraceScene& ts, raytrace::SurfacePoint sp);

/// The world meshes' positions at shutter open (Embree keeps them, the meshes do not), by
/// mesh index.
using WorldVertices = std::vector<std::vector<Vec3>>;
WorldVertices worldVertices(const raytrace::Scene& scene);

/// The vertices of the world meshes that rays see, as hit points (each a corner of one of its
/// triangles), camera space, mesh after mesh; `normals` the unit normal of each (camera space).
/// Mesh i's vertices start at meshStart[i] (meshStart[i + 1] - meshStart[i] of them: none for
/// meshes rays never see).
struct VertexHits {
    std::vector<raytrace::SurfacePoint> points;
    std::vector<ShadeVec> normals;
    std::vector<size_t> meshStart;
};
VertexHits vertexHits(const TraceScene& ts, const WorldVertices& vertices);

/// What leaves each vertex towards a viewer on its normal's side (or, `back`, the other),
/// on all cores.
std::vector<ShadeVec> vertexRadiance(const HitShader& shader, const IrradianceContext& context,
                                     const VertexHits& vertices, bool back);

/// Both sides of every vertex, looked up at hits.
class VertexLight {
  public:
    VertexLight(const TraceScene& ts, const HitShader& shader, const IrradianceContext& context);
    /// The light leaving a camera-space hit towards -I, interpolated from its triangle's
    /// vertices; false for meshes it does not hold (instances).
    bool at(const raytrace::SurfacePoint& hit, const ShadeVec& I, ShadeVec& L) const;

  private:
    VertexHits vertices_;
    std::vector<ShadeVec> front_, back_;
    std::unordered_map<const raytrace::Mesh*, size_t> meshIndex_;
};

}  // namespace reyes
