// Polygons (RISpec 3.2 §5.3): Polygon, GeneralPolygon, PointsPolygons, PointsGeneralPolygons.
// Faces are cut into quadrilaterals and triangles (ear clipping for concave faces and holes);
// each becomes a bilinear patch whose shared edges and vertices are evaluated canonically from
// the mesh, so neighbouring faces never crack.
#pragma once

#include <memory>
#include <vector>

#include "reyes/frame.h"
#include "reyes/geometry/patch.h"

namespace reyes {

/// Moves the points of a mesh onto the surface the mesh approximates (Blobby's iso-surface):
/// applied after the bilinear evaluation of every face, so shared edges stay shared.
class SurfaceProjection {
  public:
    virtual ~SurfaceProjection() = default;
    /// Projects n points at deformation `key`; fixes the derivatives and the normal (each may
    /// be null) to the surface's.
    virtual void project(Vec3* P, size_t n, size_t key, Vec3* dPdu, Vec3* dPdv, Vec3* Ng) const = 0;
    /// How far a projected point may lie from its face: face bounds are padded by it.
    virtual float reach() const = 0;
};

/// A polygon mesh: loops of vertex indices per face (the first loop outside, the others
/// holes), positions per deformation key, and its primitive variables.
struct PolygonMeshInput {
    std::vector<std::vector<std::vector<int>>> faces;  ///< face -> loops -> vertex indices
    std::vector<std::vector<Vec3>> P;                  ///< per key
    std::vector<float> keyTimes;
    std::shared_ptr<const Primvars> primvars;
    std::shared_ptr<const SurfaceProjection> projection;  ///< null: the faces are the surface
};

/// Builds the factory that emits one patch per quadrilateral or triangle of the mesh.
/// Degenerate faces (fewer than 3 distinct, non-collinear points) are dropped.
std::shared_ptr<PrimitiveFactory> makePolygonMesh(PolygonMeshInput input);

/// Triangulates a simple polygon with holes (ear clipping with bridges). `loops` index `points`;
/// the result holds triangles as index triples into `points`. Returns false if the polygon is
/// degenerate.
bool triangulate(const std::vector<Vec3>& points, const std::vector<std::vector<int>>& loops,
                 std::vector<int>& triangles);

}  // namespace reyes
