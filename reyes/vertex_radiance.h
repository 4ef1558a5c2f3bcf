// The light that leaves the trace scene's vertices (direct light x Cs, as indirect light sees
// it): the GPU preview draws it on its sampling planes (book §5.3), and Option "icache"
// "string hitlight" ["vertex"] interpolates it at hemisphere rays' hits in place of shading
// each hit (book §3.2.1: the rays of a record are averaged into one value, so the coarse
// geometry they see may carry coarse light).
#pragma once

#include <atomic>
#include <memory>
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

/// The light leaving both sides of the trace scene's triangles, baked on a barycentric
/// lattice over each (its points at most `spacing` apart along the edges, up to
/// kMaxLatticeDivisions per edge; spacing 0: the vertices alone; negative: that fraction of
/// the scene's bounding diagonal), looked up at hits. A side of a block of kBlock triangles
/// is baked when a ray first hits one of them, by the thread that does (the others wait for
/// it): the same values whoever bakes them. A hit in a lattice cell across which the light
/// of point-like lights changes by more than `contrast` of the brightest corner's light (a
/// shadow's edge, or the fall-off near a light), or more than half `contrast` of area
/// lights' light is shadowed at one corner and not at another, is left to be shaded
/// (contrast 1: never).
class VertexLight {
  public:
    static constexpr int kMaxLatticeDivisions = 32;
    static constexpr size_t kBlock = 64;  ///< triangles baked together (one shading batch)
    VertexLight(const TraceScene& ts, const HitShader& shader, const IrradianceContext& context,
                float spacing = 0, float contrast = 1);
    /// The light leaving each of n hits in `scene` towards a ray arriving along dirs[k]
    /// (world space), interpolated from its triangle's lattice: found[k] = 1 where L[k] was
    /// set, 0 for misses, instanced hits, meshes it does not hold and cells of more contrast. A
    /// record's rays go in together: their lattice reads, each a likely cache miss, overlap.
    /// `mayBake` false: blocks not baked yet stay so, their hits not found.
    void at(const raytrace::Scene& scene, const raytrace::Hit* hits, const Vec3* dirs, size_t n,
            ShadeVec* L, uint8_t* found, bool mayBake = true) const;
    /// Lattice points over all triangles, and those baked so far (either side).
    size_t points() const { return total_; }
    size_t bakedPoints() const { return baked_.load(std::memory_order_relaxed); }
    /// Hits left to be shaded for their cell's contrast.
    size_t contrastHits() const { return contrasted_.load(std::memory_order_relaxed); }

  private:
    struct MeshLattice {
        const raytrace::Mesh* mesh = nullptr;
        std::vector<Vec3> P;             // world positions at shutter open
        struct Triangle {
            uint32_t start;     // its first lattice point
            uint8_t divisions;  // lattice divisions per edge
            int8_t facing;      // +1: its interpolated normals lie on its winding's side
        };
        std::vector<Triangle> triangles;  // what a hit reads: one load
        std::unique_ptr<std::atomic<uint8_t>[]> state;  // per block and side: 0, 1 baking, 2
    };
    void bake(const MeshLattice& ml, size_t block, bool back) const;
    /// The mesh's lattice, or null.
    const MeshLattice* latticeOf(const raytrace::Mesh& mesh) const;
    /// Bakes the block of triangle t's side if no thread has (waits for one that is); with
    /// `mayBake` false only says whether it is baked.
    bool ensureBaked(const MeshLattice& ml, size_t triangle, bool back, bool mayBake) const;
    /// The lattice cell holding barycentrics (b1, b2) on a triangle of n divisions: three
    /// lattice indices and their weights.
    static void cellOf(int n, float b1, float b2, size_t index[3], float weight[3]);
    const TraceScene& ts_;
    const HitShader& shader_;
    IrradianceContext context_;
    float contrast_;
    std::vector<MeshLattice> meshes_;
    // (mesh, index into meshes_), sorted: a handful of meshes, searched per hit.
    std::vector<std::pair<const raytrace::Mesh*, size_t>> meshIndex_;
    size_t total_ = 0;
    // A lattice point: the light leaving it, and what a cell's contrast test reads there
    // (HitLightProfile): the share of area lights' light that their shadows let through,
    // and the other lights' share of L. Neither moves with area lights' sampling noise,
    // which sets the corners' light itself apart in most cells of an area-lit box. 16 bytes,
    // so that a hit's three corners are three aligned loads: Sibenik's hit light as fast as
    // with 12-byte colours alone (the profile in arrays of its own made it 10% slower).
    struct Point {
        ShadeVec L{0.0f};
        uint16_t areaVisibility = 65535;  ///< of 65535
        uint16_t pointShare = 0;          ///< of 65535
        float visibility() const { return float(areaVisibility) * (1.0f / 65535.0f); }
        float pointLight() const {
            return float(pointShare) * (1.0f / 65535.0f) * (L.x + L.y + L.z);
        }
    };
    static_assert(sizeof(Point) == 16);
    mutable std::vector<Point> front_, back_;
    /// Whether a cell of these corners is one to shade at the hit.
    static bool steepCell(const Point& c0, const Point& c1, const Point& c2, float contrast);
    mutable std::atomic<size_t> baked_{0}, contrasted_{0};
};

}  // namespace reyes
