// The irradiance cache (book chapter 2): records made by hemisphere sampling through a
// callback (the cache knows no renderer and no ray tracer), kept in a multiple-reference
// octree, interpolated with gradients (eq. 2.6-2.7) where their weights reach.
//
// Threads: query() never locks and may run while other threads create records; create()
// samples the hemisphere without a lock and takes the writer lock only to clamp neighbours
// and insert.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "icache/octree.h"
#include "icache/record.h"
#include "icache/temporal.h"

namespace icache {

struct Settings {
    Weighting weighting = Weighting::Ward;
    /// Ward's a (eq. 2.8, larger: fewer records) or Tabellion's kappa (eq. 2.11, larger: more).
    float accuracy = 0.25f;
    int samples = 256;             ///< hemisphere rays per record (M x N cells, N about pi M)
    bool minimumDistance = false;  ///< R_i as the minimum ray length (eq. 2.14), else harmonic (2.13)
    float tangentCosine = 0.17364818f;  ///< rays this near the tangent plane skip the minimum
    /// Spacing limits in pixels projected to the record (§2.2.2.1, eq. 2.15): the validity
    /// radius stays between them (R_i between the distances that give those radii); used
    /// when create() is given a pixel size, else the world-space limits (on R_i) below.
    float minPixels = 1.5f, maxPixels = 20.0f;
    float worldMinSpacing = 0.0f, worldMaxSpacing = 1e6f;
    bool gradientSpacingLimit = true;   ///< eq. 2.16
    bool gradientMagnitudeLimit = true; ///< eq. 2.17
    /// Above 1: R_i as far as the irradiance's own change allows (E / |grad E|, the bound of
    /// eq. 2.16), up to this many times the larger of the split sphere's distance and the
    /// minimum spacing: records spread out where the light changes slowly though surfaces
    /// are near (creases). 0: off.
    float gradientSpacing = 0.0f;
    bool neighbourClamping = true;      ///< Algorithm 6
    bool useGradients = true;           ///< extrapolate with eq. 2.7 (off: E_i as is)
    float inFrontTolerance = 0.01f;     ///< eq. 2.10's "small negative value", times R_i
    /// The largest smoothing factor queries will use (§3.1.3): the octree indexes each record
    /// over its validity radius at that accuracy.
    float maxSmoothing = 2.0f;
    /// Extra rays in the cells of a record's hemisphere that differ most from their
    /// neighbours (fraction 0: none).
    SuperSampling superSampling;
    /// Records reused over the frames of a shot (book chapter 6); off by default.
    TemporalSettings temporal;
};

/// Traces the rays of one record: for each direction (world space, unit) the incoming
/// radiance and the distance to the hit (infinity for a miss).
using HemisphereSampler = std::function<void(const Vec3& P, const Vec3& N,
                                             const std::vector<Vec3>& directions,
                                             std::vector<RadianceSample>& samples)>;

struct Interpolated {
    Color E{0.0f};
    float weightSum = 0;  ///< 0: no record reaches the point (a cache miss)
    int records = 0;      ///< how many contributed
    /// weighted and renormalised (§4.2.4.2)
    Vec3 dominant[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
};

/// Last-query reuse (§2.3.3): a shading context (one per thread) answers a query with the
/// previous one when both are for the same pixel, nearer than the projected pixel size and
/// with normals within n . n' > 0.95.
class LastQuery {
  public:
    bool reuse(uint64_t pixel, const Vec3& p, const Vec3& n, float pixelSize, Interpolated& out) const {
        if (!valid_ || pixel != pixel_ || !(glm::length(p - p_) < pixelSize) || !(glm::dot(n, n_) > 0.95f))
            return false;
        out = result_;
        return true;
    }
    void remember(uint64_t pixel, const Vec3& p, const Vec3& n, const Interpolated& result) {
        valid_ = true;
        pixel_ = pixel;
        p_ = p;
        n_ = n;
        result_ = result;
    }
    void forget() { valid_ = false; }

  private:
    bool valid_ = false;
    uint64_t pixel_ = 0;
    Vec3 p_{0.0f}, n_{0.0f};
    Interpolated result_;
};

class Cache {
  public:
    explicit Cache(const Settings& settings = Settings());
    ~Cache();
    Cache(const Cache&) = delete;
    Cache& operator=(const Cache&) = delete;

    const Settings& settings() const { return settings_; }

    /// Interpolates at (p, n) (eq. 2.6) from the records whose weights reach it and that are
    /// not in front of it (eq. 2.10), at the accuracy times `smoothing` (final pass: 1.5).
    /// False when none does.
    bool query(const Vec3& p, const Vec3& n, Interpolated& out, float smoothing = 1.0f) const;
    /// The same over the records `visible(record)` accepts (a renderer keeps its result
    /// independent of thread timing by showing each tile only the records of tiles done
    /// before it). With `shadingNormal`, records are chosen and weighed by `n` (the surface's
    /// own, unbumped normal) and extrapolated to the shading normal with their rotation
    /// gradients (bump mapping, §3.2.2).
    bool query(const Vec3& p, const Vec3& n, Interpolated& out, float smoothing,
               const std::function<bool(const Record&)>& visible,
               const Vec3* shadingNormal = nullptr) const;

    /// Whether query() would find a record for (p, n) (the test of Algorithm 5, without the
    /// interpolation): stops at the first that reaches. `some`, when given, gets its E.
    /// Records `asMade` accepts reach as far as they did when made (Record::Rmade, before
    /// neighbour clamping): a shot's records of earlier frames (temporal caching).
    bool covers(const Vec3& p, const Vec3& n, float smoothing,
                const std::function<bool(const Record&)>& visible, Color* some = nullptr,
                const std::function<bool(const Record&)>& asMade = nullptr) const;

    /// Makes and stores a record at (p, n) (Algorithm 7): samples the hemisphere through
    /// `sampler` (directions from `seed`), then E, the gradients, R_i and its limits (eq.
    /// 2.13-2.17, `pixelSize`: the projected pixel size at p, 0 for none) and neighbour
    /// clamping (Algorithm 6). Returns its index.
    uint32_t create(const Vec3& p, const Vec3& n, float pixelSize, const HemisphereSampler& sampler,
                    uint32_t seed, float time = 0);
    /// Makes a record without storing it (the same steps but the neighbours); `samples` 0
    /// takes the settings'. With temporal caching on and `next` given (the same rays traced
    /// in the next frame's world), its tau and extrapolated temporal gradients (eq. 6.2,
    /// 6.6) come from the same directions one frame later; without, tau is 1 (nothing known
    /// to change: the record lives its maximum lifespan).
    Record make(const Vec3& p, const Vec3& n, float pixelSize, const HemisphereSampler& sampler,
                uint32_t seed, float time = 0, int samples = 0,
                const HemisphereSampler* next = nullptr) const;
    /// The super-sampled cells' extra rays traced and folded into `radiance`.
    void superSample(const Vec3& p, const Frame& frame, const Stratification& strata, uint32_t seed,
                     const HemisphereSampler& sampler, std::vector<RadianceSample>& radiance) const;

    /// §6.4 in the renderer's form: record `r`'s future estimate from its own directions (its
    /// seed and samples) traced through `next`, the next frame's world, from `p` with its
    /// frame turned by `rotation` (where its surface moved it): sets tau and, unless the
    /// gradients are "none", the extrapolated temporal gradients (eq. 6.2, 6.6).
    void futureEstimate(Record& r, const Vec3& p, const glm::mat3& rotation,
                        const HemisphereSampler& next) const;
    /// The record with the largest weight at (p, n) among those `visible` accepts (and valid
    /// at the cache's frame), -1 where none reaches: the replacement of an expiring record.
    int64_t strongest(const Vec3& p, const Vec3& n,
                      const std::function<bool(const Record&)>& visible) const;

    /// The frame queries are made for (temporal caching: records born later or expired at
    /// it, eq. 6.4-6.5, are not used; the others are carried to it along their temporal
    /// gradients, §6.3). Set between frames, not while queries run.
    void setFrame(float frame) { frame_ = frame; }
    float frame() const { return frame_; }
    /// The records valid at frame - 1 and expired at `frame`: those a shot's record pass
    /// replaces by a record at the same place (§6.2) or deletes where nothing sees them (§6.5).
    std::vector<uint32_t> expiring(float frame) const;
    /// eq. 6.7: record `id`'s interpolated temporal gradients towards `replacement` (made at
    /// its place in a later frame). Between frames only: queries read these fields unlocked.
    void interpolateTowards(uint32_t id, const Record& replacement);
    /// A record from a hemisphere estimated elsewhere (GPU plane sampling, book §5.3): R_i
    /// from its distances with the limits of eq. 2.15-2.17, as make() does. `n` unit.
    Record fromEstimate(const Vec3& p, const Vec3& n, const HemisphereEstimate& e, float pixelSize,
                        float time = 0) const;
    /// Stores a record made elsewhere (make(), a file, another tile), clamping neighbours:
    /// the new record by every neighbour `visible` accepts, and those of them `mayChange`
    /// accepts by it (a renderer that wants results independent of thread timing lets a
    /// tile change only its own records). Empty predicates accept all. Records whose index
    /// is below `fixedBelow` never change (those of a finished render, read from its file).
    uint32_t insert(const Record& record,
                    const std::function<bool(const Record&)>& visible = nullptr,
                    const std::function<bool(const Record&)>& mayChange = nullptr,
                    uint32_t fixedBelow = 0);

    /// Stores a record as it is, clamping nothing (records clamped when they were made).
    uint32_t add(const Record& record);

    size_t size() const { return count_.load(std::memory_order_acquire); }
    const Record& record(uint32_t i) const;
    const Octree& octree() const { return octree_; }

    /// Writes every record to `path` (binary, atomically: a temporary file, then a rename),
    /// with `sceneKey`: an opaque value the renderer derives from its scene (0: none).
    bool save(const std::string& path, std::string* error = nullptr, uint64_t sceneKey = 0) const;
    /// Adds the records of a file written by save(); refuses one whose scene key differs
    /// from `sceneKey` (either 0: not checked). `fileKey` gets the file's own key.
    bool load(const std::string& path, std::string* error = nullptr, uint64_t sceneKey = 0,
              uint64_t* fileKey = nullptr);

  private:
    float indexRadius(float R) const;
    /// R_i of an estimate (eq. 2.13 or 2.14, with eq. 2.16's limit); infinite if all missed.
    float distanceOf(const HemisphereEstimate& e) const;
    /// E / |grad E| (the least over the channels; infinite without a gradient).
    static float gradientDistance(const HemisphereEstimate& e);
    /// eq. 2.17 on a record's translation gradients (per channel).
    void limitGradients(Vec3* translationGradient, float R, float Rmin) const;
    /// What a lookup at `smoothing` accepts: its accuracy, the validity radius per unit R_i,
    /// and that over the indexed radius (the octree's sphere scale).
    struct Reach {
        float accuracy, radius, scale;
    };
    Reach reachAt(float smoothing) const;
    /// The weight record r has at (p, n) for a lookup `at` (0: out of reach, not `visible`,
    /// or in front of p, eq. 2.10): query() sums these, covers() looks for one.
    float contribution(const Record& r, const Vec3& p, const Vec3& n, const Reach& at,
                       const std::function<bool(const Record&)>& visible) const;
    void clampNeighbours(Record& fresh, const std::function<bool(const Record&)>& visible,
                         const std::function<bool(const Record&)>& mayChange, uint32_t fixedBelow);
    uint32_t store(const Record& r);

    Settings settings_;
    // Records in chunks that never move: readers follow ids the octree hands out.
    static constexpr size_t kChunk = 4096, kMaxChunks = 1 << 16;
    std::unique_ptr<std::atomic<Record*>[]> chunks_;
    std::atomic<uint32_t> count_{0};
    Octree octree_;
    std::mutex writer_;
    // Neighbour clamping's records seen in this call (the writer's, under writer_): the
    // octree references a record from every node its sphere overlaps, up to 27 of them.
    std::vector<uint32_t> clampSeen_;
    uint32_t clampCall_ = 0;
    float frame_ = 0;
};

}  // namespace icache
