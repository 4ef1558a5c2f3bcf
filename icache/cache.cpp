#include "icache/cache.h"
#include "icache/scratch.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace icache {

Cache::Cache(const Settings& settings)
    : settings_(settings), chunks_(new std::atomic<Record*>[kMaxChunks]) {
    for (size_t i = 0; i < kMaxChunks; ++i) chunks_[i].store(nullptr, std::memory_order_relaxed);
}

Cache::~Cache() {
    for (size_t i = 0; i < kMaxChunks; ++i) delete[] chunks_[i].load(std::memory_order_relaxed);
}

const Record& Cache::record(uint32_t i) const {
    return chunks_[i / kChunk].load(std::memory_order_acquire)[i % kChunk];
}

float Cache::indexRadius(float R) const {
    // The widest validity the queries may ask for: the accuracy eased by maxSmoothing.
    const float s = std::max(1.0f, settings_.maxSmoothing);
    const float accuracy = settings_.weighting == Weighting::Ward ? settings_.accuracy * s
                                                                  : settings_.accuracy / s;
    return validityRadius(settings_.weighting, accuracy, R);
}

Cache::Reach Cache::reachAt(float smoothing) const {
    Reach at;
    const float s = std::max(smoothing, 1e-3f);
    at.accuracy = settings_.weighting == Weighting::Ward ? settings_.accuracy * s : settings_.accuracy / s;
    at.radius = validityRadius(settings_.weighting, at.accuracy, 1.0f);
    // The octree's spheres are the validity at the largest smoothing; this query's is
    // smaller by a constant factor (validity is linear in R_i): spheres scaled by it reject
    // records out of reach before their memory is touched. (Neighbour clamping only ever
    // shrinks R_i, so an indexed sphere still holds the record's current one.)
    at.scale = at.radius / std::max(1e-30f, indexRadius(1.0f));
    return at;
}

float Cache::contribution(const Record& r, const Vec3& p, const Vec3& n, const Reach& at,
                          const std::function<bool(const Record&)>& visible) const {
    // Most records a lookup meets are too far to count: reject them by distance alone, before
    // the weight's square roots.
    const Vec3 d = p - r.P;
    const float radius = at.radius * r.R.load(std::memory_order_relaxed);
    if (glm::dot(d, d) >= radius * radius) return 0;
    if (visible && !visible(r)) return 0;
    if (settings_.temporal.enabled() && !temporallyValid(r, frame_, settings_.temporal)) return 0;
    const float w = weight(settings_.weighting, at.accuracy, r, p, n);
    if (!(w > 0) || inFront(r, p, n, settings_.inFrontTolerance)) return 0;
    return w;
}

bool Cache::query(const Vec3& p, const Vec3& n, Interpolated& out, float smoothing) const {
    return query(p, n, out, smoothing, nullptr);
}

bool Cache::query(const Vec3& p, const Vec3& n, Interpolated& out, float smoothing,
                  const std::function<bool(const Record&)>& visible,
                  const Vec3* shadingNormal) const {
    const Vec3& towards = shadingNormal ? *shadingNormal : n;
    const Reach at = reachAt(smoothing);
    // The records that contribute, summed in an order of their own (by position), not in the
    // order they were inserted: the same set gives the same sum to the bit, whatever order
    // threads made them in.
    struct Contribution {
        const Record* r;
        float w;
    };
    thread_local std::vector<Contribution> found;
    found.clear();
    octree_.lookup(p, [&](uint32_t id) {
        const Record& r = record(id);
        const float w = contribution(r, p, n, at, visible);
        if (w > 0) found.push_back({&r, w});
    }, at.scale);
    if (found.size() > 1) std::sort(found.begin(), found.end(), [](const Contribution& a, const Contribution& b) {
        const Vec3 &pa = a.r->P, &pb = b.r->P;
        if (pa.x != pb.x) return pa.x < pb.x;
        if (pa.y != pb.y) return pa.y < pb.y;
        if (pa.z != pb.z) return pa.z < pb.z;
        return a.r < b.r;
    });
    Color sum(0.0f);
    Vec3 dominant[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    float weights = 0;
    int used = 0;
    for (const Contribution& c : found) {
        const Record& r = *c.r;
        const float w = c.w;
        // eq. 2.6 with eq. 2.7
        if (settings_.temporal.enabled())
            sum += w * (settings_.useGradients
                            ? extrapolateInTime(r, p, towards, frame_)
                            : glm::max(r.E + r.temporalE * (frame_ - r.time), Color(0.0f)));
        else
            sum += w * (settings_.useGradients ? extrapolate(r, p, towards) : r.E);
        for (int ch = 0; ch < 3; ++ch) dominant[ch] += w * r.dominant[ch];
        weights += w;
        ++used;
    }
    out = Interpolated{};
    out.weightSum = weights;
    out.records = used;
    if (!(weights > 0)) return false;
    out.E = sum / weights;
    for (int c = 0; c < 3; ++c) {
        float len = glm::length(dominant[c]);
        out.dominant[c] = len > 0 ? dominant[c] / len : Vec3(0.0f);
    }
    return true;
}

bool Cache::covers(const Vec3& p, const Vec3& n, float smoothing,
                   const std::function<bool(const Record&)>& visible, Color* some,
                   const std::function<bool(const Record&)>& asMade) const {
    const Reach at = reachAt(smoothing);
    return octree_.lookupAny(p, [&](uint32_t id) {
        const Record& r = record(id);
        if (asMade && asMade(r)) {
            // The record's reach as made, before neighbour clamping (temporal caching).
            const Vec3 d = p - r.P;
            const float radius = at.radius * r.Rmade;
            if (glm::dot(d, d) >= radius * radius || (visible && !visible(r))) return false;
            if (settings_.temporal.enabled() && !temporallyValid(r, frame_, settings_.temporal))
                return false;
            if (!(weight(settings_.weighting, at.accuracy, r, p, n, r.Rmade) > 0) ||
                inFront(r, p, n, settings_.inFrontTolerance, r.Rmade))
                return false;
        } else if (!(contribution(r, p, n, at, visible) > 0)) {
            return false;
        }
        if (some) *some = r.E;
        return true;
    }, at.scale);
}

void Cache::superSample(const Vec3& p, const Frame& frame, const Stratification& strata,
                        uint32_t seed, const HemisphereSampler& sampler,
                        std::vector<RadianceSample>& radiance) const {
    if (!(settings_.superSampling.fraction > 0)) return;
    Scratch<uint32_t> cells;
    Scratch<Vec3> extra;
    superSampleCells(frame, strata, seed, radiance, settings_.superSampling, *cells, *extra);
    if (cells->empty()) return;
    Scratch<RadianceSample> more;
    more->resize(extra->size());
    sampler(p, frame.n, *extra, *more);
    foldSuperSamples(*cells, *more, radiance);
}

Record Cache::make(const Vec3& p, const Vec3& n, float pixelSize, const HemisphereSampler& sampler,
                   uint32_t seed, float time, int samples, const HemisphereSampler* next) const {
    const Frame frame = Frame::around(n);
    const Stratification strata = Stratification::forSamples(samples > 0 ? samples : settings_.samples);
    Scratch<Vec3> directions;
    hemisphereDirections(frame, strata, seed, *directions);
    Scratch<RadianceSample> radiance;
    radiance->resize(directions->size());
    sampler(p, frame.n, *directions, *radiance);
    superSample(p, frame, strata, seed, sampler, *radiance);
    Record r = fromEstimate(
        p, frame.n, estimate(frame, strata, *directions, *radiance, settings_.tangentCosine),
        pixelSize, time);
    r.seed = seed;
    r.samples = samples > 0 ? samples : settings_.samples;
    // The future estimate E(t + 1) (§6.4): the same directions, traced one frame later.
    if (settings_.temporal.enabled() && next) futureEstimate(r, p, glm::mat3(1.0f), *next);
    return r;
}

void Cache::futureEstimate(Record& r, const Vec3& p, const glm::mat3& rotation,
                           const HemisphereSampler& next) const {
    // The record's own frame and directions (its seed), carried with its surface.
    Frame frame = Frame::around(r.N);
    frame.t = rotation * frame.t;
    frame.b = rotation * frame.b;
    frame.n = rotation * frame.n;
    const Stratification strata =
        Stratification::forSamples(r.samples > 0 ? r.samples : settings_.samples);
    Scratch<Vec3> directions;
    hemisphereDirections(frame, strata, r.seed, *directions);
    Scratch<RadianceSample> radiance;
    radiance->resize(directions->size());
    next(p, frame.n, *directions, *radiance);
    superSample(p, frame, strata, r.seed, next, *radiance);
    HemisphereEstimate e = estimate(frame, strata, *directions, *radiance, settings_.tangentCosine);
    // Limited as the record's own were (eq. 2.17), or the limit would read as a change.
    limitGradients(e.translationGradient, distanceOf(e), r.Rmin);
    // Its gradients back in the record's own (birth) frame: the gradients' change is the
    // surface's own, not its turning.
    const glm::mat3 back = glm::transpose(rotation);
    for (int c = 0; c < 3; ++c) {
        e.rotationGradient[c] = back * e.rotationGradient[c];
        e.translationGradient[c] = back * e.translationGradient[c];
    }
    setExtrapolatedGradients(r, e);  // eq. 6.2, 6.6
    if (settings_.temporal.gradients == TemporalGradients::None) {
        r.temporalE = Color(0.0f);
        for (int c = 0; c < 3; ++c)
            r.temporalRotationGradient[c] = r.temporalTranslationGradient[c] = Vec3(0.0f);
    }
}

int64_t Cache::strongest(const Vec3& p, const Vec3& n,
                         const std::function<bool(const Record&)>& visible) const {
    const Reach at = reachAt(1.0f);
    int64_t best = -1;
    float bestWeight = 0;
    octree_.lookup(
        p,
        [&](uint32_t id) {
            const float w = contribution(record(id), p, n, at, visible);
            // Ties to the lower id: the same answer whatever order the octree gives.
            if (w > bestWeight || (w > 0 && w == bestWeight && int64_t(id) < best)) {
                bestWeight = w;
                best = id;
            }
        },
        at.scale);
    return best;
}

std::vector<uint32_t> Cache::expiring(float frame) const {
    std::vector<uint32_t> out;
    const uint32_t count = uint32_t(size());
    for (uint32_t id = 0; id < count; ++id) {
        const Record& r = record(id);
        if (temporallyValid(r, frame - 1, settings_.temporal) &&
            !temporallyValid(r, frame, settings_.temporal))
            out.push_back(id);
    }
    return out;
}

void Cache::interpolateTowards(uint32_t id, const Record& replacement) {
    std::lock_guard lock(writer_);
    setInterpolatedGradients(chunks_[id / kChunk].load(std::memory_order_acquire)[id % kChunk],
                             replacement);
}

float Cache::distanceOf(const HemisphereEstimate& e) const {
    float R = settings_.minimumDistance ? e.minimumDistance : e.harmonicDistance;
    // eq. 2.16: the split sphere's bound E / R may not be below the gradient's magnitude.
    if (settings_.gradientSpacingLimit) R = std::min(R, gradientDistance(e));
    return R;
}

float Cache::gradientDistance(const HemisphereEstimate& e) {
    // E / |grad E| per channel: the distance over which the light changes by itself.
    float d = std::numeric_limits<float>::infinity();
    for (int c = 0; c < 3; ++c) {
        const float g = glm::length(e.translationGradient[c]);
        if (g > 0 && e.E[c] > 0) d = std::min(d, e.E[c] / g);
    }
    return d;
}

void Cache::limitGradients(Vec3* translationGradient, float R, float Rmin) const {
    // eq. 2.17: gradients no larger than R_i / R_min allows (corners: tiny ray lengths).
    if (settings_.gradientMagnitudeLimit && Rmin > 0 && R < Rmin)
        for (int c = 0; c < 3; ++c) translationGradient[c] *= R / Rmin;
}

Record Cache::fromEstimate(const Vec3& p, const Vec3& n, const HemisphereEstimate& e, float pixelSize,
                           float time) const {
    Record r;
    r.P = p;
    r.N = n;
    r.E = e.E;
    for (int c = 0; c < 3; ++c) {
        r.rotationGradient[c] = e.rotationGradient[c];
        r.translationGradient[c] = e.translationGradient[c];
        r.dominant[c] = e.dominant[c];
    }
    r.time = time;
    float R = distanceOf(e);
    // eq. 2.15 limits, in pixels projected to the record when the renderer knows them. They
    // bound the record spacing, the validity radius ([TL04]: 1-3 pixels to 20): R_i is the
    // distance that gives a validity radius of that many pixels at this accuracy.
    if (pixelSize > 0) {
        const float perPixel = pixelSize / validityRadius(settings_.weighting, settings_.accuracy, 1.0f);
        r.Rmin = settings_.minPixels * perPixel;
        r.Rmax = settings_.maxPixels * perPixel;
    } else {
        r.Rmin = settings_.worldMinSpacing;
        r.Rmax = settings_.worldMaxSpacing;
    }
    r.Rmax = std::max(r.Rmax, r.Rmin);
    limitGradients(r.translationGradient, R, r.Rmin);
    // Near surfaces (creases: the split sphere's R_i far below the minimum spacing) where the
    // light changes slowly: as far as E / |grad E| allows, up to gradientSpacing times the
    // larger of R_i and the minimum spacing.
    // Not with the minimum distance (eq. 2.14), asked for where records must sit tight.
    if (settings_.gradientSpacing > 1 && !settings_.minimumDistance && std::isfinite(R))
        R = std::max(
            R, std::min(gradientDistance(e), settings_.gradientSpacing * std::max(R, r.Rmin)));
    const float limited =
        std::isfinite(R) ? R : r.Rmax;  // every ray missed: as far as the limits allow
    r.Roriginal.store(limited, std::memory_order_relaxed);
    r.R.store(std::clamp(limited, r.Rmin, r.Rmax), std::memory_order_relaxed);
    r.Rmade = r.R.load(std::memory_order_relaxed);
    return r;
}

// Algorithm 6: R_i and R_j of nearby records may not differ by more than their distance.
void Cache::clampNeighbours(Record& fresh, const std::function<bool(const Record&)>& visible,
                            const std::function<bool(const Record&)>& mayChange,
                            uint32_t fixedBelow) {
    const float Ri = fresh.R.load(std::memory_order_relaxed);
    // Every record whose validity sphere overlaps this one's is referenced by a node that
    // overlaps this one's: a sphere query finds them all.
    const float reach = validityRadius(settings_.weighting, settings_.accuracy, Ri);
    const float smoothest = std::max(1.0f, settings_.maxSmoothing);
    const float loosest = settings_.weighting == Weighting::Ward ? settings_.accuracy * smoothest
                                                                 : settings_.accuracy / smoothest;
    Scratch<uint32_t> nearScratch;
    std::vector<uint32_t>& near = *nearScratch;
    // Each record once: a record comes from every node it is referenced by, about ten times
    // on Sibenik, and each look at it is a cache miss.
    clampSeen_.resize(count_.load(std::memory_order_relaxed), 0);
    if (++clampCall_ == 0) {
        std::fill(clampSeen_.begin(), clampSeen_.end(), 0);
        clampCall_ = 1;
    }
    // The octree's spheres are the widest validity a query may read; clamping needs the
    // validity at the accuracy itself (reachAt(1)): the scaled test leaves out the records
    // too far to matter before they are read.
    octree_.overlapping(
        fresh.P, reach,
        [&](uint32_t id) {
            if (clampSeen_[id] == clampCall_) return;
            clampSeen_[id] = clampCall_;
            const Record& r = record(id);
            const float d = glm::length(r.P - fresh.P);
            // Their validity areas overlap, and the neighbour passes the "in front" test.
            if (d > reach + validityRadius(settings_.weighting, settings_.accuracy,
                                           r.R.load(std::memory_order_relaxed)))
                return;
            if (inFront(r, fresh.P, fresh.N, settings_.inFrontTolerance)) return;
            // Nor do they overlap when their normals differ by more than any query's accuracy
            // lets a record be used at (the validity area is in position and normal, eq. 2.8):
            // the floor's records at its crease with a wall, the inside and outside of a thin
            // shell, or a sphere's far side at its silhouette, whose records (normals turned to
            // the camera, a hemisphere inside the sphere: tiny R by eq. 2.16) shrank every record
            // of the visible side around them, and those their neighbours in turn.
            if (!(weight(settings_.weighting, loosest, r, r.P, fresh.N, 1.0f) > 0)) return;
            if (visible && !visible(r)) return;
            near.push_back(id);
        },
        reachAt(1.0f).scale);
    float own = fresh.Roriginal.load(std::memory_order_relaxed);
    for (uint32_t id : near) {
        const Record& r = record(id);
        own = std::min(own, r.Roriginal.load(std::memory_order_relaxed) + glm::length(r.P - fresh.P));
    }
    fresh.Roriginal.store(own, std::memory_order_relaxed);
    fresh.R.store(std::clamp(own, fresh.Rmin, fresh.Rmax), std::memory_order_relaxed);
    for (uint32_t id : near) {
        if (id < fixedBelow) continue;
        Record& r = const_cast<Record&>(record(id));
        if (mayChange && !mayChange(r)) continue;
        const float d = glm::length(r.P - fresh.P);
        const float clamped = std::min(r.Roriginal.load(std::memory_order_relaxed), own + d);
        r.Roriginal.store(clamped, std::memory_order_relaxed);
        r.R.store(std::clamp(clamped, r.Rmin, r.Rmax), std::memory_order_relaxed);
    }
}

uint32_t Cache::store(const Record& r) {
    const uint32_t id = count_.load(std::memory_order_relaxed);
    const size_t chunk = id / kChunk;
    if (chunk >= kMaxChunks) return id;  // full (268M records): the record is dropped
    Record* block = chunks_[chunk].load(std::memory_order_relaxed);
    if (!block) {
        block = new Record[kChunk];
        chunks_[chunk].store(block, std::memory_order_release);
    }
    block[id % kChunk] = r;
    count_.store(id + 1, std::memory_order_release);
    // Temporal caching tests coverage with R_i as made too (covers()): index that reach.
    float R = r.R.load(std::memory_order_relaxed);
    if (settings_.temporal.enabled()) R = std::max(R, r.Rmade);
    octree_.insert(id, r.P, indexRadius(R));
    return id;
}

uint32_t Cache::insert(const Record& record, const std::function<bool(const Record&)>& visible,
                       const std::function<bool(const Record&)>& mayChange, uint32_t fixedBelow) {
    std::lock_guard lock(writer_);
    Record r = record;
    if (settings_.neighbourClamping) clampNeighbours(r, visible, mayChange, fixedBelow);
    return store(r);
}

uint32_t Cache::add(const Record& record) {
    std::lock_guard lock(writer_);
    return store(record);
}

uint32_t Cache::create(const Vec3& p, const Vec3& n, float pixelSize, const HemisphereSampler& sampler,
                       uint32_t seed, float time) {
    return insert(make(p, n, pixelSize, sampler, seed, time));
}

}  // namespace icache
