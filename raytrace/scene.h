// raytrace: the ray engine of the renderer. A Scene holds triangle meshes (the coarse, simplified
// tessellation of the REYES primitives, book §3.2.1), moving or not, and instances of prototype
// meshes, in an Embree 3 BVH. Rays start on the fine surface; Tabellion-Lamorlette offsetting
// (book §3.2.1, Fig. 3.2) keeps them from hitting the coarse version of the surface they leave.
// Knows triangles, not RIB.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace raytrace {

using Vec2 = glm::vec2;
using Vec3 = glm::vec3;
using Mat4 = glm::mat4;  // column vectors: p' = M * p

/// Which rays see a mesh: bits of Embree's ray mask.
enum RayMask : uint32_t {
    kTraceRays = 1u,         ///< trace(), occlusion(), gather()
    kTransmissionRays = 2u,  ///< transmission(), ray-traced shadows
    kIndirectRays = 4u,      ///< indirectdiffuse()'s hemisphere rays (the irradiance cache)
    kHitShadowRays = 8u,     ///< shadow rays from the points rays hit (what they bring back)
    kAllRays = 15u,
};

/// A float value per vertex of a mesh, `components` floats each (a primitive variable).
struct MeshVar {
    std::string name;
    int components = 1;
    std::vector<float> values;
};

/// Triangles with positions at one or more motion keys, equally spaced over [timeBegin,
/// timeEnd] of the normalised shutter [0, 1] (one key: static).
struct Mesh {
    std::vector<std::vector<Vec3>> P;  ///< per key, the same number of vertices each
    float timeBegin = 0, timeEnd = 1;
    std::vector<uint32_t> triangles;   ///< three vertex indices per triangle
    std::vector<Vec3> N;               ///< per vertex shading normal (key 0), may be empty
    std::vector<Vec2> uv;              ///< per vertex surface parameters, may be empty
    std::vector<MeshVar> vars;         ///< per vertex primitive variables
    /// The largest distance between the fine surface and these triangles: rays leaving the
    /// surface use a little more than this as their offset.
    float errorBound = 0;
    uint32_t mask = kAllRays;
    /// How much of the light a transmission ray carries it stops, per channel (1: opaque).
    Vec3 opacity{1.0f};
    uint32_t user = 0;  ///< the renderer's id of what the mesh came from
    size_t vertexCount() const { return P.empty() ? 0 : P[0].size(); }
    size_t triangleCount() const { return triangles.size() / 3; }
};

constexpr uint32_t kNone = 0xffffffffu;
/// How far the offset band may stretch for grazing rays (1 / the smallest cosine).
constexpr float kMaxOffsetStretch = 10.0f;

struct Ray {
    Vec3 org{0.0f};
    Vec3 dir{0.0f, 0.0f, 1.0f};  ///< need not be unit length: t is in units of |dir|
    float tmax = std::numeric_limits<float>::infinity();
    float time = 0;              ///< normalised shutter time in [0, 1]
    /// Tabellion-Lamorlette offset: hits within this distance on either side of the origin
    /// move the origin (0: plain ray from tnear 0).
    float offset = 0;
    /// The normal of the surface the ray leaves (zero: unknown). The offset is a distance
    /// between the fine and coarse surfaces measured along the normal; along a ray at angle
    /// theta to it the same gap is offset / cos(theta) long, so the band widens with it (up
    /// to kMaxOffsetStretch times).
    Vec3 normal{0.0f};
    uint32_t mask = kTraceRays;
    /// The Mesh::user of the surface the ray leaves (kNone: unknown, the book's rule). Only a
    /// band hit on that surface moves the origin; other surfaces in the band are hits when
    /// ahead (a grazing ray's stretched band can reach a neighbour before its own surface).
    uint32_t from = kNone;
};

struct Hit {
    float t = std::numeric_limits<float>::infinity();  ///< from the original origin
    uint32_t mesh = kNone;      ///< index of the mesh (in its prototype when instanced)
    uint32_t instance = kNone;  ///< the instance, or kNone
    uint32_t triangle = kNone;
    float b1 = 0, b2 = 0;       ///< barycentrics: P = (1-b1-b2) P0 + b1 P1 + b2 P2
    Vec3 Ng{0.0f};              ///< world-space geometric normal (unnormalised)
    /// Where the ray effectively started, along it from the original origin (0 when no hit
    /// lay within the offset).
    float originShift = 0;
    bool valid() const { return mesh != kNone; }
};

/// A hit point as the renderer shades it: world-space position and normals, surface
/// parameters, and the mesh's primitive variables interpolated there.
struct SurfacePoint {
    Vec3 P{0.0f}, Ng{0.0f}, N{0.0f};
    Vec2 uv{0.0f};
    uint32_t user = 0;
    const Mesh* mesh = nullptr;  ///< null: no hit
    uint32_t triangle = kNone;
    float b1 = 0, b2 = 0;
};

struct SceneStats {
    size_t meshes = 0, instances = 0, triangles = 0, instancedTriangles = 0;
    double buildSeconds = 0;
};

/// The trace scene. Fill it with add()/addPrototype()/addInstance(), then commit() once; after
/// that it is read-only and every query may run from any number of threads.
class Scene {
  public:
    Scene();
    ~Scene();
    Scene(const Scene&) = delete;
    Scene& operator=(const Scene&) = delete;

    /// Adds a world-space mesh; returns its index.
    uint32_t add(Mesh mesh);
    /// A set of object-space meshes to instance; returns the prototype's index.
    uint32_t addPrototype(std::vector<Mesh> meshes);
    /// Places a prototype with object-to-world matrices at keys equally spaced over
    /// [timeBegin, timeEnd]; returns the instance's index. `user` overrides the meshes' own
    /// ids on hits (kNone: keep them).
    uint32_t addInstance(uint32_t prototype, const std::vector<Mat4>& objectToWorld,
                         float timeBegin = 0, float timeEnd = 1, uint32_t mask = kAllRays,
                         uint32_t user = kNone);
    /// Builds the BVH (on all cores of the calling task arena).
    void commit();

    /// The nearest hit along each ray, with offsetting where the ray asks for it.
    void intersect(const Ray* rays, Hit* hits, size_t n) const;
    Hit intersect(const Ray& ray) const;
    /// Whether anything blocks each ray before tmax, with offsetting (1: blocked).
    void occluded(const Ray* rays, uint8_t* blocked, size_t n) const;
    bool occluded(const Ray& ray) const;
    /// The fraction of light (per channel) that gets through along the ray before tmax: the
    /// product of (1 - opacity) of what it passes, with offsetting (0 at the first opaque hit).
    Vec3 transmittance(const Ray& ray) const;
    /// True when some mesh is not opaque (transmittance() then differs from occluded()).
    bool hasTranslucency() const { return translucent_; }
    /// Rays without any offsetting through raw rtcIntersect1 (the benchmark's reference).
    void intersectRaw(const Ray* rays, Hit* hits, size_t n) const;

    /// The hit point of `ray` as the renderer shades it.
    SurfacePoint surface(const Ray& ray, const Hit& hit) const;
    /// Interpolates per-vertex variable `var` of the hit mesh at the hit into out[components].
    void interpolate(const Hit& hit, size_t var, float* out) const;
    static void interpolate(const SurfacePoint& point, size_t var, float* out);
    const Mesh& mesh(const Hit& hit) const;
    /// The world-space meshes added with add() (not the prototypes'), by the index hits
    /// name them with; null where an index belongs to an instance.
    size_t worldMeshCount() const;
    const Mesh* worldMesh(size_t i) const;
    /// The positions of world mesh i at its first motion key (Embree holds them once added:
    /// the Mesh itself no longer does).
    std::vector<Vec3> worldVertices(size_t i) const;

    /// The offset a ray leaving mesh `m` (world mesh index) takes: a little more than its
    /// fine-to-coarse error bound, and never less than `floor`.
    static float offsetFor(const Mesh& m, float floor = 0);

    bool empty() const;
    /// The world-space box around everything committed (false: nothing is).
    bool bounds(Vec3& lower, Vec3& upper) const;
    const SceneStats& stats() const { return stats_; }

    /// The Embree side (raytrace/scene_impl.h, private to the module).
    struct Impl;

  private:
    std::unique_ptr<Impl> impl_;
    SceneStats stats_;
    bool translucent_ = false;
};

}  // namespace raytrace
