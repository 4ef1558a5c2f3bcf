// The renderer's answers to shaders' ray-traced queries (trace, transmission, occlusion,
// shadow("raytrace")) for one grid being shaded: rays in world space through the frame's
// TraceScene, leaving the grid's surface with its Tabellion-Lamorlette offset, at the
// shading time (shutter open: shading happens before visibility, book §3.3).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>

#include "icache/cache.h"
#include "icache/photon_map.h"
#include "reyes/trace_scene.h"
#include "shading/shading.h"
#include "shading/stratified.h"

namespace reyes {

/// What hitRadiance() can say of the direct light at each hit, for a lattice that
/// interpolates it (VertexLight): where shadows cut it and how it falls off, apart from the
/// noise of area lights' samples.
struct HitLightProfile {
    /// The share of area lights' direct light that their shadow rays let through (1 where
    /// they send none).
    float* areaVisibility = nullptr;
    /// The direct light reflected (x Cs, the sum of its channels) from the other lights.
    float* pointLight = nullptr;
};

/// Shades hit points for trace(): the hits' own surface shaders, `depth` rays deep.
class HitShader {
  public:
    virtual ~HitShader() = default;
    /// Ci of each hit seen along camera-space direction I[i] (hits[i].mesh may be null: a
    /// miss, to be left black).
    /// `incident` (optional): the volume shader each ray came through (what incident()
    /// answers on the hit surface).
    virtual void shadeHits(const raytrace::SurfacePoint* hits, const ShadeVec* I, size_t n,
                           int depth, ShadeVec* Ci,
                           const Shader* const* incident = nullptr) const = 0;
    /// Runs a volume shader (Interior or Exterior) over rays from[i] -> to[i] (camera space)
    /// on the colour each brings, Ci[i] (RISpec 3.2 §9: it attenuates what comes along the ray).
    virtual void shadeVolume(const Shader& volume, const ShadeVec* from, const ShadeVec* to,
                             size_t n, ShadeVec* Ci) const {}
    /// The light leaving hemisphere rays' hits (in `scene`, hits[k] arriving along the world
    /// direction dirs[k]) without shading them, where the renderer has it baked (Option
    /// "icache" "string hitlight" ["baked"|"vertex"]): L[k] and baked[k] = 1 for each hit it
    /// holds, baked[k] = 0 for the others (and for misses), which hitRadiance() shades.
    /// False: it bakes nothing for this context (baked[] untouched). `mayBake` false: hits on
    /// lattice blocks not baked yet are left to hitRadiance(), the blocks unbaked.
    virtual bool bakedRadiance(const raytrace::Scene& scene, const raytrace::Hit* hits,
                               const Vec3* dirs, size_t n, const struct IrradianceContext* context,
                               ShadeVec* L, uint8_t* baked, bool mayBake = true) const {
        return false;
    }
    /// Photon map `file` (read at first use; null, reported once, where it cannot be).
    virtual const icache::PhotonMap* photonMap(const std::string& file) const { return nullptr; }
    /// The frame's Option "icache" "int bounces".
    virtual int frameBounces() const { return 1; }
    /// The radiance leaving each hit towards -I for indirect diffuse light (book §4.3): its
    /// direct light times its diffuse reflectance (Cs), as a matte surface would shade it,
    /// plus, below the last bounce, its own indirect light from the next level's cache
    /// (`level`: the bounce these hits are, 1 for the first; `samples`: the rays of this
    /// level's hemispheres). `reflectance`, when given, gets each hit's Cs; `profile` what
    /// shapes each hit's direct light (HitLightProfile).
    virtual void hitRadiance(const raytrace::SurfacePoint* hits, const ShadeVec* I, size_t n,
                             ShadeVec* L, const struct IrradianceContext* context, int level,
                             int samples, float maxerror, ShadeVec* reflectance = nullptr,
                             const struct HitLightProfile* profile = nullptr) const = 0;
};

/// A cache's own space ("coordsystem"): world points, normals and directions there and back,
/// and how lengths scale (rigid or uniformly scaled spaces).
struct CacheSpace {
    glm::mat4 toCache, toWorld;
    glm::mat3 normalsToCache, normalsToWorld;
    float lengthScale;  ///< a world length in the cache's units
    explicit CacheSpace(const glm::mat4& fromWorld)
        : toCache(fromWorld),
          toWorld(glm::inverse(fromWorld)),
          normalsToCache(glm::transpose(glm::inverse(glm::mat3(fromWorld)))),
          normalsToWorld(glm::transpose(glm::mat3(fromWorld))),
          lengthScale(std::cbrt(std::fabs(glm::determinant(glm::mat3(fromWorld))))) {}
    glm::vec3 pointToCache(const glm::vec3& p) const {
        return glm::vec3(toCache * glm::vec4(p, 1.0f));
    }
    glm::vec3 pointToWorld(const glm::vec3& p) const {
        return glm::vec3(toWorld * glm::vec4(p, 1.0f));
    }
    glm::vec3 normalToCache(const glm::vec3& n) const { return glm::normalize(normalsToCache * n); }
    glm::vec3 normalToWorld(const glm::vec3& n) const { return glm::normalize(normalsToWorld * n); }
    glm::vec3 directionToWorld(const glm::vec3& d) const {
        return glm::normalize(glm::mat3(toWorld) * d);
    }
};

/// Where making records goes (--stats; thread-seconds, summed over threads): all of it (the
/// hemisphere's directions, its rays, the light at their hits, the cache's estimate and
/// insertion), and of that the rays themselves and the light at the hits.
struct RecordTimes {
    std::atomic<uint64_t> totalNs{0}, raysNs{0}, hitLightNs{0};
};

/// What indirectDiffuse() needs of the renderer for one grid: the frame's irradiance cache,
/// which of its records the grid may use (so that what it gets does not depend on thread
/// timing), the tag its own records get, and the pixel size projected to a point.
struct IrradianceContext {
    icache::Cache* cache = nullptr;      ///< null: every point samples its own hemisphere
    icache::Cache* occlusion = nullptr;  ///< the same for occlusion() (visibility records)
    /// The cache of a call whose own settings differ from the frame's (its accuracy,
    /// weighting, spacing limits, what escaping rays bring); null: such calls use `cache`.
    std::function<icache::Cache*(bool occlusion, float accuracy, const CacheOverrides& o,
                                 const ShadeVec& background, const std::string& environment)>
        cacheFor;
    class TextureCache* textures = nullptr;  ///< environment maps for rays that escape
    uint32_t owner = 0;
    std::function<bool(const icache::Record&)> visible;
    std::function<float(const ShadeVec& cameraP)> pixelSize;
    ShadeVec background{0.0f};  ///< what rays that hit nothing bring
    float smoothing = 1;
    int level = 1;    ///< the bounce this cache is for (§4.3.2: one cache per level)
    int bounces = 0;  ///< a call's own "bounces" (0: the frame's Option "icache" "bounces")
    /// A call's own "pathtrace" (-1: the frame's Option "icache" "string secondary").
    int pathTrace = -1;
    /// False where a camera-space point is certainly hidden (behind what a depth pass saw in
    /// its pixel): no record is made for it. Null: every point may be visible.
    /// `farSide`: the point's surface turns its back to the camera there (Ng . I > 0).
    std::function<bool(const ShadeVec& cameraP, bool farSide)> maybeVisible;
    bool finalPass = true;  ///< the prepass's results are never seen: hidden points get 0
    /// False: the hits of records made here in lattice blocks of the baked hit light that
    /// nothing has baked yet are shaded, the blocks left unbaked. A final pass after its
    /// records were made (a prepass, a cache file, a shot cache) makes a few more, and
    /// baking a block costs more than its few hits (temporal frames: 1.48M lattice points
    /// baked for 118 records). Brute-force hemispheres bake as ever.
    bool bakesHitLight = true;
    /// False: read the cache only; where no record reaches, sample a small hemisphere (what
    /// trace() hits do: their records would depend on which bucket's rays found them).
    bool mayCreate = true;
    std::atomic<uint64_t>* created = nullptr;  ///< counters for --stats
    std::atomic<uint64_t>* interpolated = nullptr;
    RecordTimes* times = nullptr;
    float frameTime = 0;  ///< what new records' time says: the frame they are made in
    /// A shot's record pass: records of earlier frames, and those made again in their place,
    /// cover points as far as they reached when made (before neighbour clamping), so a
    /// static shot makes records once, and replacements clamped by their neighbours open no
    /// gaps for the prepass to fill (valid records grew from 738 to 1,592 over the cube in a
    /// box's 100 frames).
    bool earlierAsMade = false;
    /// A frame rendered from a shot's records: where none reaches, looser reaches first, and
    /// a point the eye does not see (an eye ray) makes no record.
    bool looseFirst = false;
    /// The camera's projection (what a camera-space point's I is).
    bool perspective = true;
    /// Records made at hair roots that no record of `cache` reaches (the frame's cache gets
    /// none from hair); null: records from farther away, else a few rays per lookup.
    icache::Cache* hairCache = nullptr;
};

/// The owner tag of a shot's records made again in place of expiring ones (before the
/// prepass: the final pass's bit with the first bucket's tile, seen by every bucket). They
/// cover points as far as their predecessors did when made (IrradianceContext::earlierAsMade).
constexpr uint32_t kInPlaceOwner = 0x80000000u;

class TraceServices : public RayServices {
  public:
    /// `source`: the world-space offset of rays leaving the surface being shaded and its id
    /// in the trace scene. `depth`: how many trace() calls deep this grid is (0: camera
    /// grids).
    TraceServices(const TraceScene& scene, RaySource source, float rayTime, int depth,
                  const HitShader* hitShader, int maxDepth,
                  const IrradianceContext* irradiance = nullptr)
        : scene_(scene),
          offset_(source.offset),
          from_(source.user),
          time_(rayTime),
          depth_(depth),
          hitShader_(hitShader),
          maxDepth_(maxDepth),
          irradiance_(irradiance) {}

    void transmission(const ShadeVec* from, const ShadeVec* to, size_t n,
                      ShadeVec* out) const override;
    /// Shadow rays from the camera's points, or from points rays hit (which hair leaves).
    uint32_t shadowMask() const {
        return depth_ > 0 ? raytrace::kHitShadowRays : raytrace::kTransmissionRays;
    }
    void transmissionToward(const ShadeVec* from, const ShadeVec* dir, size_t n,
                            ShadeVec* out) const override;
    void occlusion(const ShadeVec* P, const ShadeVec* N, size_t n, const OcclusionRequest& request,
                   float* out) const override;
    void trace(const ShadeVec* P, const ShadeVec* R, size_t n, ShadeVec* colour, float* distance,
               bool shade = true, const ShadeVec* originNormals = nullptr) const override;
    /// The Interior and Exterior shaders of the surface the rays leave (null: none).
    void setVolumes(const Shader* interior, const Shader* exterior) {
        interior_ = interior;
        exterior_ = exterior;
    }
    void indirectDiffuse(const ShadeVec* P, const ShadeVec* N, size_t n,
                         const IndirectRequest& request, ShadeVec* out) const override;
    void cachedOcclusion(const ShadeVec* P, const ShadeVec* N, size_t n,
                         const OcclusionRequest& request, float* out) const;
    void queryIrradiance(const ShadeVec* P, const ShadeVec* N, size_t n, ShadeVec* E,
                         ShadeVec* direction, uint8_t* found) const override;
    int depth() const override { return depth_; }
    bool photonIrradiance(const std::string& file, const ShadeVec* P, const ShadeVec* N, size_t n,
                          const PhotonLookup& request, ShadeVec* out) const override;

    /// The trace scene's id of the first surface (one that casts shadows) between world
    /// point Pw (normal Nw) and the eye, I the point's camera-space I; raytrace::kNone where
    /// none is.
    uint32_t occluderToEye(const Vec3& Pw, const Vec3& Nw, const ShadeVec& I) const;
    /// The radiance along a record's directions `dirs` from world point P (normal N) as
    /// indirectDiffuse() traces them (rays as far as `maxdist`, the context's background where
    /// they escape; `count`: the samples its hemisphere was asked for): the future estimate
    /// of temporal caching (§6.4), one frame later.
    void recordRays(const Vec3& P, const Vec3& N, const std::vector<Vec3>& dirs,
                    std::vector<icache::RadianceSample>& samples, float maxdist, int count) const;

    /// One path step (book §4.3.1): the radiance arriving at camera-space points P[i] (normal
    /// N[i]) along direction dir[i], the hits shaded as bounce `level` of the context's.
    void pathRays(const ShadeVec* P, const ShadeVec* N, const ShadeVec* dir, size_t n, int level,
                  ShadeVec* Lin) const;

  private:
    /// The global photon map the surface the rays leave names (null: none).
    const icache::PhotonMap* globalMapOfSource() const;
    /// The rays of one hemisphere from world (Pw, Nw): directions in `space` (null: world),
    /// distances returned in its units; `escaped`: what a ray that hits nothing brings.
    void hemisphereRays(const Vec3& Pw, const Vec3& Nw, const std::vector<Vec3>& dirs,
                        std::vector<icache::RadianceSample>& samples, const CacheSpace* space,
                        const IndirectRequest& req, const IrradianceContext* ic,
                        const std::function<ShadeVec(const Vec3&)>& escaped, RecordTimes* times,
                        bool record) const;
    Vec3 toWorldPoint(const ShadeVec& p) const;
    /// A hit as shading sees it: in camera space.
    raytrace::SurfacePoint cameraHit(const raytrace::Ray& r, const raytrace::Hit& h) const;
    /// A world-space ray leaving the surface being shaded (its offset and normal, time).
    raytrace::Ray surfaceRay(const Vec3& org, const Vec3& normal, const Vec3& dir, float tmax,
                             uint32_t mask) const;
    Vec3 toWorldVector(const ShadeVec& v) const;
    /// Whether the ray from world point `Pw` (normal `Nw`) back along `I` (camera space, from
    /// the eye) meets the front of the primitive being shaded before the eye.
    bool hiddenByOwnFront(const Vec3& Pw, const Vec3& Nw, const ShadeVec& I) const;
    /// The trace scene's id of the first surface `mask` sees between the point and the eye.
    uint32_t firstHitToEye(const Vec3& Pw, const Vec3& Nw, const ShadeVec& I, uint32_t mask) const;

    const TraceScene& scene_;
    float offset_;
    uint32_t from_;
    float time_;
    int depth_;
    const HitShader* hitShader_;
    int maxDepth_;
    const IrradianceContext* irradiance_;
    const Shader* interior_ = nullptr;
    const Shader* exterior_ = nullptr;
};

}  // namespace reyes
