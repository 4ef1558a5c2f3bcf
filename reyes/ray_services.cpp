#include "reyes/ray_services.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <vector>

#include "icache/scratch.h"
#include "shading/texture.h"
#include "util/diagnostics.h"

namespace reyes {

namespace {

/// Adds the time from its making to its end to a RecordTimes counter (none: nothing).
class RecordTimer {
  public:
    explicit RecordTimer(std::atomic<uint64_t>* counter)
        : counter_(counter), start_(counter ? Clock::now() : Clock::time_point()) {}
    ~RecordTimer() {
        if (counter_)
            counter_->fetch_add(
                uint64_t(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start_)
                             .count()),
                std::memory_order_relaxed);
    }
    RecordTimer(const RecordTimer&) = delete;
    RecordTimer& operator=(const RecordTimer&) = delete;

  private:
    using Clock = std::chrono::steady_clock;
    std::atomic<uint64_t>* counter_;
    Clock::time_point start_;
};

// An orthonormal frame around unit n.
void frame(const Vec3& n, Vec3& t, Vec3& b) {
    const icache::Frame f = icache::Frame::around(n);
    t = f.t;
    b = f.b;
}

}  // namespace

raytrace::Ray TraceServices::surfaceRay(const Vec3& org, const Vec3& normal, const Vec3& dir,
                                        float tmax, uint32_t mask) const {
    raytrace::Ray r;
    r.org = org;
    r.dir = dir;
    r.tmax = tmax;
    r.offset = offset_;
    r.from = from_;
    r.normal = normal;
    r.time = time_;
    r.mask = mask;
    return r;
}

raytrace::SurfacePoint TraceServices::cameraHit(const raytrace::Ray& r,
                                                const raytrace::Hit& h) const {
    // World space to camera space for shading; the normal matrix of a world-to-camera
    // transform is the transpose of camera-to-world.
    raytrace::SurfacePoint sp = scene_.rays().surface(r, h);
    sp.P = transformPoint(scene_.worldToCamera(), sp.P);
    const glm::mat3 normalMatrix = glm::transpose(glm::mat3(scene_.cameraToWorld()));
    sp.N = normalMatrix * sp.N;
    sp.Ng = normalMatrix * sp.Ng;
    return sp;
}

Vec3 TraceServices::toWorldPoint(const ShadeVec& p) const {
    return transformPoint(scene_.cameraToWorld(), p);
}
Vec3 TraceServices::toWorldVector(const ShadeVec& v) const {
    return transformVector(scene_.cameraToWorld(), v);
}

uint32_t TraceServices::firstHitToEye(const Vec3& Pw, const Vec3& Nw, const ShadeVec& I,
                                      uint32_t mask) const {
    const float length = glm::length(I);
    if (!(length > 0)) return raytrace::kNone;
    const Vec3 toEye = -toWorldVector(I) / length;
    // The offset band stretched along the normal, as for any ray leaving the surface: seen
    // from its concave side (a dome round the camera) the coarse surface lies between the
    // point and the eye, within the band. Within a few degrees of the silhouette the band
    // also hides the front: those far-side points still get records.
    const raytrace::Ray r = surfaceRay(Pw, Nw, toEye, length, mask);
    const raytrace::Hit h = scene_.rays().intersect(r);
    return h.valid() ? scene_.rays().surface(r, h).user : raytrace::kNone;
}

bool TraceServices::hiddenByOwnFront(const Vec3& Pw, const Vec3& Nw, const ShadeVec& I) const {
    // Only the primitive's own surface counts: whether another one hides the point is the
    // depth test's to say (it knows which surfaces the camera sees and how opaque they are).
    return from_ != raytrace::kNone && firstHitToEye(Pw, Nw, I, raytrace::kAllRays) == from_;
}

uint32_t TraceServices::occluderToEye(const Vec3& Pw, const Vec3& Nw, const ShadeVec& I) const {
    return firstHitToEye(Pw, Nw, I, raytrace::kTransmissionRays);
}

void TraceServices::transmission(const ShadeVec* from, const ShadeVec* to, size_t n,
                                 ShadeVec* out) const {
    scene_.shadowRays.fetch_add(n, std::memory_order_relaxed);
    // A camera grid's rays in an opaque scene go at once, in packets: neighbouring points,
    // one light. Hits' points lie scattered over their primitive, and packets of their rays
    // were slower than single rays (Sibenik 500x500 with shaded hits: 20-25%).
    const bool inPackets = depth_ == 0 && !scene_.rays().hasTranslucency();
    icache::Scratch<raytrace::Ray> rays;
    icache::Scratch<size_t> which;
    icache::Scratch<uint8_t> blocked;
    for (size_t i = 0; i < n; ++i) {
        const Vec3 org = toWorldPoint(from[i]);
        raytrace::Ray r = surfaceRay(org, Vec3(0.0f), toWorldPoint(to[i]) - org, 0, shadowMask());
        float len = glm::length(r.dir);
        if (!(len > offset_)) {
            out[i] = ShadeVec(1.0f);
            continue;
        }
        // Stop short of the far end by the same margin: it often lies on a surface (a light's
        // geometry, another object) that must not shadow itself.
        r.tmax = 1.0f - std::max(offset_ / len, 1e-5f);
        if (!inPackets) {
            out[i] = scene_.rays().transmittance(r);
            continue;
        }
        rays->push_back(r);
        which->push_back(i);
    }
    if (rays->empty()) return;
    blocked->resize(rays->size());
    scene_.rays().occluded(rays->data(), blocked->data(), rays->size());
    for (size_t k = 0; k < rays->size(); ++k)
        out[(*which)[k]] = ShadeVec((*blocked)[k] ? 0.0f : 1.0f);
}

void TraceServices::transmissionToward(const ShadeVec* from, const ShadeVec* dir, size_t n,
                                       ShadeVec* out) const {
    scene_.shadowRays.fetch_add(n, std::memory_order_relaxed);
    for (size_t i = 0; i < n; ++i) {
        const raytrace::Ray r = surfaceRay(toWorldPoint(from[i]), Vec3(0.0f), toWorldVector(dir[i]),
                                           std::numeric_limits<float>::infinity(), shadowMask());
        out[i] = scene_.rays().transmittance(r);
    }
}

void TraceServices::occlusion(const ShadeVec* P, const ShadeVec* N, size_t n,
                              const OcclusionRequest& req, float* out) const {
    const IrradianceContext* ic = irradiance_;
    // Cached (book §3.4) for the whole hemisphere, when asked; cones sample every point.
    if (ic && ic->occlusion && req.maxerror != 0 && req.coneangle >= 1.5707f) {
        cachedOcclusion(P, N, n, req, out);
        return;
    }
    // Uncached occlusion in the prepass: no records, and its results are thrown away.
    if (ic && !ic->finalPass) {
        std::fill(out, out + n, 0.0f);
        return;
    }
    const int samples = std::max(1, req.samples);
    scene_.occlusionRays.fetch_add(n * size_t(samples), std::memory_order_relaxed);
    const float sin2Cone = std::pow(std::sin(std::clamp(req.coneangle, 0.0f, 1.5707963f)), 2.0f);
    for (size_t i = 0; i < n; ++i) {
        Vec3 nw = toWorldVector(N[i]);
        float len = glm::length(nw);
        if (!(len > 0)) {
            out[i] = 0;
            continue;
        }
        nw /= len;
        Vec3 t, b;
        frame(nw, t, b);
        const Vec3 org = toWorldPoint(P[i]);
        // A Hammersley set under a per-point Cranley-Patterson rotation: stratified, and the
        // same whatever thread or grid order.
        const uint32_t seed = pointSeed(P[i], uint32_t(samples));
        int blocked = 0;
        for (int s = 0; s < samples; ++s) {
            float u1, u2;
            stratified2D(seed, s, samples, u1, u2);
            // Cosine-weighted within the cone: sin^2(theta) uniform in [0, sin^2(cone)].
            float sin2 = u1 * sin2Cone;
            float sinT = std::sqrt(sin2), cosT = std::sqrt(std::max(0.0f, 1.0f - sin2));
            float phi = 6.2831853f * u2;
            const raytrace::Ray r =
                surfaceRay(org, nw, sinT * std::cos(phi) * t + sinT * std::sin(phi) * b + cosT * nw,
                           req.maxdist, raytrace::kTraceRays);
            if (scene_.rays().occluded(r)) ++blocked;
        }
        out[i] = float(blocked) / float(samples);
    }
}

void TraceServices::trace(const ShadeVec* P, const ShadeVec* R, size_t n, ShadeVec* colour,
                          float* distance, bool shade, const ShadeVec* originNormals) const {
    // The prepass keeps nothing but its records, which traced rays never make: what they
    // would see is thrown away (glass and mirrors cost nothing there).
    if (irradiance_ && !irradiance_->finalPass && shade) {
        for (size_t i = 0; i < n; ++i) {
            colour[i] = ShadeVec(0.0f);
            distance[i] = 1e30f;
        }
        return;
    }
    scene_.traceRays.fetch_add(n, std::memory_order_relaxed);
    std::vector<raytrace::SurfacePoint> hits(n);
    std::vector<ShadeVec> I(n);
    // The volume each ray crosses: the Interior against the surface's normal, the Exterior
    // along it.
    std::vector<const Shader*> crossed(n, exterior_);
    if (originNormals)
        for (size_t i = 0; i < n; ++i)
            if (glm::dot(R[i], originNormals[i]) < 0) crossed[i] = interior_;
    for (size_t i = 0; i < n; ++i) {
        const raytrace::Ray r =
            surfaceRay(toWorldPoint(P[i]), Vec3(0.0f), toWorldVector(R[i]),
                       std::numeric_limits<float>::infinity(), raytrace::kTraceRays);
        colour[i] = ShadeVec(0.0f);
        distance[i] = 1e30f;
        raytrace::Hit h = scene_.rays().intersect(r);
        if (!h.valid()) continue;
        float len = glm::length(r.dir);
        distance[i] = h.t * len;
        if (!shade) continue;
        hits[i] = cameraHit(r, h);
        I[i] = R[i];
    }
    if (!shade || !hitShader_ || depth_ + 1 > maxDepth_) return;
    hitShader_->shadeHits(hits.data(), I.data(), n, depth_ + 1, colour, crossed.data());
    // Then the volume between: each shader over the hits whose rays crossed it.
    for (const Shader* volume : {interior_, exterior_}) {
        if (!volume) continue;
        std::vector<size_t> idx;
        for (size_t i = 0; i < n; ++i)
            if (crossed[i] == volume && hits[i].mesh) idx.push_back(i);
        if (idx.empty()) continue;
        std::vector<ShadeVec> from(idx.size()), to(idx.size()), Ci(idx.size());
        for (size_t k = 0; k < idx.size(); ++k) {
            from[k] = P[idx[k]];
            to[k] = hits[idx[k]].P;
            Ci[k] = colour[idx[k]];
        }
        hitShader_->shadeVolume(*volume, from.data(), to.data(), idx.size(), Ci.data());
        for (size_t k = 0; k < idx.size(); ++k) colour[idx[k]] = Ci[k];
        if (interior_ == exterior_) break;  // one shader on both sides: done
    }
}

}  // namespace reyes

namespace reyes {

// The hemisphere sampler the cache calls: rays from the fine surface (offset past its coarse
// one), radiance at the hits = direct light x diffuse reflectance (§4.3).
void TraceServices::hemisphereRays(const Vec3& Pw, const Vec3& Nw, const std::vector<Vec3>& dirs,
                                   std::vector<icache::RadianceSample>& samples,
                                   const CacheSpace* space, const IndirectRequest& req,
                                   const IrradianceContext* ic,
                                   const std::function<ShadeVec(const Vec3&)>& escaped,
                                   RecordTimes* times, bool record) const {
    const bool convert = space != nullptr;
    const Mat4& toCamera = scene_.worldToCamera();
    const float lengthToCache = convert ? space->lengthScale : 1.0f;
    const size_t count = dirs.size();
    scene_.occlusionRays.fetch_add(count, std::memory_order_relaxed);
    icache::Scratch<Vec3> worldDirs;
    icache::Scratch<raytrace::Ray> rays;
    icache::Scratch<raytrace::Hit> raw;
    icache::Scratch<ShadeVec> bakedL;
    icache::Scratch<uint8_t> baked;
    worldDirs->resize(count);
    rays->resize(count);
    raw->resize(count);
    std::optional<RecordTimer> rayTimer(std::in_place, times ? &times->raysNs : nullptr);
    for (size_t k = 0; k < count; ++k) {
        const Vec3 dir = convert ? space->directionToWorld(dirs[k]) : dirs[k];
        (*worldDirs)[k] = dir;
        (*rays)[k] = surfaceRay(Pw, Nw, dir, req.maxdist, raytrace::kIndirectRays);
        (*raw)[k] = scene_.rays().intersect((*rays)[k]);
        const raytrace::Hit& h = (*raw)[k];
        samples[k] =
            h.valid()
                ? icache::RadianceSample{ShadeVec(0.0f), std::max(h.t, 1e-6f) * lengthToCache}
                : icache::RadianceSample{escaped(dir), std::numeric_limits<float>::infinity()};
    }
    rayTimer.reset();
    RecordTimer hitTimer(times ? &times->hitLightNs : nullptr);
    // Baked light needs only the triangle and where on it: no shading point.
    baked->assign(count, 0);
    bakedL->resize(count);
    if (hitShader_ && hitShader_->bakedRadiance(scene_.rays(), raw->data(), worldDirs->data(),
                                                count, ic, bakedL->data(), baked->data(),
                                                !record || !ic || ic->bakesHitLight))
        for (size_t k = 0; k < count; ++k)
            if ((*baked)[k]) samples[k].L = (*bakedL)[k];
    icache::Scratch<raytrace::SurfacePoint> hits;
    icache::Scratch<ShadeVec> I, L;
    icache::Scratch<size_t> which;
    for (size_t k = 0; k < count; ++k) {
        if (!(*raw)[k].valid() || (*baked)[k]) continue;
        const Vec3& dir = (*worldDirs)[k];
        hits->push_back(cameraHit((*rays)[k], (*raw)[k]));
        // As long as the ray: a hit's I reaches it from the ray's origin (RSL's I).
        I->push_back(transformVector(toCamera, dir) * (*raw)[k].t);
        which->push_back(k);
    }
    L->assign(hits->size(), ShadeVec(0.0f));
    if (hitShader_ && !hits->empty())
        hitShader_->hitRadiance(hits->data(), I->data(), hits->size(), L->data(), ic,
                                ic ? ic->level : 1, req.samples, req.maxerror);
    for (size_t h = 0; h < hits->size(); ++h) samples[(*which)[h]].L = (*L)[h];
}

void TraceServices::pathRays(const ShadeVec* P, const ShadeVec* N, const ShadeVec* dir, size_t n,
                             int level, ShadeVec* Lin) const {
    scene_.occlusionRays.fetch_add(n, std::memory_order_relaxed);
    const ShadeVec background = irradiance_ ? irradiance_->background : ShadeVec(0.0f);
    std::vector<raytrace::SurfacePoint> hits;
    std::vector<ShadeVec> I;
    std::vector<size_t> which;
    for (size_t i = 0; i < n; ++i) {
        const raytrace::Ray r = surfaceRay(
            toWorldPoint(P[i]), glm::normalize(toWorldVector(N[i])), toWorldVector(dir[i]),
            std::numeric_limits<float>::infinity(), raytrace::kIndirectRays);
        const raytrace::Hit h = scene_.rays().intersect(r);
        if (!h.valid()) {
            Lin[i] = background;
            continue;
        }
        Lin[i] = ShadeVec(0.0f);
        hits.push_back(cameraHit(r, h));
        I.push_back(dir[i] * h.t);
        which.push_back(i);
    }
    if (hits.empty() || !hitShader_) return;
    std::vector<ShadeVec> L(hits.size(), ShadeVec(0.0f));
    hitShader_->hitRadiance(hits.data(), I.data(), hits.size(), L.data(), irradiance_, level, 1, 0);
    for (size_t k = 0; k < hits.size(); ++k) Lin[which[k]] = L[k];
}

const icache::PhotonMap* TraceServices::globalMapOfSource() const {
    std::shared_ptr<const PrimitiveContext> ctx = scene_.primitive(from_);
    if (!ctx || !hitShader_) return nullptr;
    const std::string map = ctx->attrs->stringValue("photon:globalmap");
    return map.empty() ? nullptr : hitShader_->photonMap(map);
}

bool TraceServices::photonIrradiance(const std::string& file, const ShadeVec* P, const ShadeVec* N,
                                     size_t n, const PhotonLookup& request, ShadeVec* out) const {
    const icache::PhotonMap* map = hitShader_ ? hitShader_->photonMap(file) : nullptr;
    if (!map) return false;
    icache::EstimateRequest req;
    req.count = std::max(1, request.count);
    req.maxDistance = request.maxDistance;
    req.filter = icache::PhotonFilter(std::clamp(request.filter, 0, 2));
    for (size_t i = 0; i < n; ++i) {
        Vec3 nw = toWorldVector(N[i]);
        const float len = glm::length(nw);
        out[i] = len > 0 ? map->estimate(toWorldPoint(P[i]), nw / len, req).E : ShadeVec(0.0f);
    }
    return true;
}

void TraceServices::recordRays(const Vec3& P, const Vec3& N, const std::vector<Vec3>& dirs,
                               std::vector<icache::RadianceSample>& samples, float maxdist,
                               int count) const {
    IndirectRequest req;
    req.maxdist = maxdist;
    req.samples = count;
    const IrradianceContext* ic = irradiance_;
    const ShadeVec background = ic ? ic->background : ShadeVec(0.0f);
    hemisphereRays(
        P, N, dirs, samples, nullptr, req, ic, [&](const Vec3&) { return background; }, nullptr,
        true);
}

void TraceServices::indirectDiffuse(const ShadeVec* P, const ShadeVec* N, size_t n,
                                    const IndirectRequest& req, ShadeVec* out) const {
    // A call's own "bounces" travels with the context its hits see.
    IrradianceContext withBounces;
    const bool ownSettings =
        (req.bounces > 0 || req.pathTrace >= 0) && irradiance_ && irradiance_->level == 1;
    if (ownSettings) {
        withBounces = *irradiance_;
        if (req.bounces > 0) withBounces.bounces = req.bounces;
        if (req.pathTrace >= 0) withBounces.pathTrace = req.pathTrace;
    }
    const IrradianceContext* ic = ownSettings ? &withBounces : irradiance_;
    const ShadeVec background = req.hasBackground ? req.background
                                : ic              ? ic->background
                                                  : ShadeVec(0.0f);
    // "environmentmap": escaping rays look it up, each over about its hemisphere cell.
    std::shared_ptr<const TextureImage> environment;
    if (!req.environmentMap.empty() && ic && ic->textures) {
        std::string why;
        environment = ic->textures->get(req.environmentMap, &why);
        if (!environment && !why.empty())
            runtimeWarning(SourceLoc{}, "environment map \"" + req.environmentMap + "\" " + why +
                                            "; rays that escape bring the background");
    }
    const float cell = std::sqrt(6.2831853f / float(std::max(1, req.samples)));
    const glm::mat3 envFromWorld(req.environmentFromWorld);
    auto escaped = [&](const Vec3& dir) -> ShadeVec {
        if (!environment) return background;
        const Vec3 d = glm::normalize(envFromWorld * dir);
        // environment()'s lat-long layout: +y up, s around from -z, t from the top.
        TextureFootprint f;
        f.s = 0.5f + std::atan2(d.x, -d.z) / 6.2831853f;
        f.t = std::acos(std::clamp(d.y, -1.0f, 1.0f)) / 3.14159265f;
        f.ds1 = cell / 6.2831853f;
        f.dt2 = cell / 3.14159265f;
        float rgba[4];
        environment->filter(f, TextureFilter::Box, 0, rgba);
        return ShadeVec(rgba[0], rgba[1], rgba[2]);
    };
    // A call with settings of its own reads and fills a cache of its own.
    icache::Cache* cache = ic ? ic->cache : nullptr;
    if (cache && ic->cacheFor && req.maxerror != 0)
        cache = ic->cacheFor(false, req.maxerror, req, background, req.environmentMap);
    // "coordsystem": the cache's records live in that space (rigid, or uniformly scaled):
    // points and normals go there for the cache, its hemisphere directions come back to
    // world for the rays, and ray lengths are scaled to its units.
    const bool spaced = !req.coordsystem.empty();
    const CacheSpace space(spaced ? req.cacheFromWorld : glm::mat4(1.0f));
    bool inCacheSpace = false;  // set while the cache samples a record
    // The hemisphere sampler the cache calls: rays from the fine surface (offset past its
    // coarse one), radiance at the hits = direct light x diffuse reflectance (§4.3).
    // Where the rays of the point being sampled leave from: the surface itself, or on a
    // displaced one the displaced point (its record sits on the undisplaced surface).
    Vec3 rayOrigin(0.0f), rayNormal(0.0f);
    bool fromDisplaced = false;
    icache::HemisphereSampler sampler = [&](const Vec3& recordP, const Vec3& recordN,
                                            const std::vector<Vec3>& dirs,
                                            std::vector<icache::RadianceSample>& samples) {
        const bool convert = inCacheSpace && spaced;
        const Vec3 Pw = fromDisplaced ? rayOrigin : convert ? space.pointToWorld(recordP) : recordP;
        const Vec3 Nw = fromDisplaced ? rayNormal
                        : convert     ? space.normalToWorld(recordN)
                                      : recordN;
        // Timed only while a record is made (not for a brute-force point's hemisphere).
        hemisphereRays(Pw, Nw, dirs, samples, convert ? &space : nullptr, req, ic, escaped,
                       inCacheSpace && ic ? ic->times : nullptr, inCacheSpace);
    };
    const bool cached = cache && req.maxerror != 0;
    // The prepass keeps nothing but the records it makes: a call that makes none (brute
    // force, "maxerror" 0) would trace its hemispheres for an image that is thrown away.
    if (!cached && ic && !ic->finalPass) {
        std::fill(out, out + n, ShadeVec(0.0f));
        return;
    }
    std::function<bool(const icache::Record&)> earlier;
    if (ic && ic->earlierAsMade)
        earlier = [t = ic->frameTime](const icache::Record& r) {
            return r.time < t || r.owner == kInPlaceOwner;
        };
    // Points in bit-reversed order of their index, a hierarchical order over the grid (book
    // §3.1, Fig. 3.1 b): the first records spread out over it, the rest fill between them.
    std::vector<size_t> order;
    order.reserve(n);
    int bits = 0;
    while ((size_t(1) << bits) < n) ++bits;
    for (size_t k = 0; k < (size_t(1) << bits); ++k) {
        size_t r = 0;
        for (int b = 0; b < bits; ++b)
            if (k & (size_t(1) << b)) r |= size_t(1) << (bits - 1 - b);
        if (r < n) order.push_back(r);
    }
    for (size_t i : order) {
        const Vec3 Pw = toWorldPoint(P[i]);
        Vec3 Nshade = toWorldVector(N[i]);
        const float len = glm::length(Nshade);
        if (!(len > 0)) {
            out[i] = ShadeVec(0.0f);
            continue;
        }
        Nshade /= len;
        // Records and queries on the surface's own normal, extrapolated to the bumped one.
        Vec3 Nw = Nshade;
        if (req.geometricNormals) {
            Vec3 g = toWorldVector(req.geometricNormals[i]);
            if (glm::length(g) > 0) Nw = glm::normalize(g);
        }
        const bool bumped = glm::dot(Nw, Nshade) < 0.99999f;
        // Displaced: the record's place is the undisplaced point, the rays leave the displaced.
        Vec3 Precord = Pw;
        fromDisplaced = req.basePositions != nullptr;
        if (fromDisplaced) {
            Precord = toWorldPoint(req.basePositions[i]);
            rayOrigin = Pw;
            rayNormal = Nshade;
        }
        const uint32_t seed = pointSeed(P[i], ic ? ic->owner : 0u);
        // Where the cache sees the point (its own space with "coordsystem").
        const Vec3 Pc = spaced ? space.pointToCache(Precord) : Precord;
        const Vec3 Nc = spaced ? space.normalToCache(Nw) : Nw;
        const Vec3 Nsc = spaced ? space.normalToCache(Nshade) : Nshade;
        // The prepass's grids keep only the records they make: where one reaches, no sum.
        if (cached && !ic->finalPass) {
            icache::Color some(0.0f);
            if (cache->covers(Pc, Nc, ic->smoothing, ic->visible, &some, earlier)) {
                out[i] = some * (1.0f / 3.14159265f);
                if (ic->interpolated) ic->interpolated->fetch_add(1, std::memory_order_relaxed);
                continue;
            }
        }
        icache::Interpolated q;
        const bool found =
            cached && ic->finalPass &&
            cache->query(Pc, Nc, q, ic->smoothing, ic->visible, bumped ? &Nsc : nullptr);
        if (found) {
            out[i] = q.E * (1.0f / 3.14159265f);
            if (ic->interpolated) ic->interpolated->fetch_add(1, std::memory_order_relaxed);
            continue;
        }
        // A hemisphere of the point's own: E / pi = the mean radiance (eq. 2.2).
        auto ownHemisphere = [&](int count, uint32_t ownSeed) {
            icache::Frame frame = icache::Frame::around(Nshade);
            icache::Stratification s = icache::Stratification::forSamples(count);
            std::vector<Vec3> dirs;
            icache::hemisphereDirections(frame, s, ownSeed, dirs);
            std::vector<icache::RadianceSample> samples(dirs.size());
            rayOrigin = Pw;
            rayNormal = Nshade;
            fromDisplaced = true;  // from the shaded point itself
            sampler(Pw, Nshade, dirs, samples);
            ShadeVec sum(0.0f);
            for (const auto& smp : samples) sum += smp.L;
            return sum / float(std::max<size_t>(1, samples.size()));
        };
        if (cached && req.readOnly) {
            // Hair: a strand no one sees needs no light; one that is seen, where no record of
            // the frame reaches its root (the surface it grows from is hidden there: the
            // silhouette's fringe, the far side), reads the hair's own records, made at such
            // roots alone (the frame's cache gets none from hair, book §3.2.4).
            if (ic->maybeVisible && req.shadedPositions) {
                bool seen = false;
                if (req.shadedCount == 0) seen = ic->maybeVisible(req.shadedPositions[i], false);
                for (size_t k = 0; k < req.shadedCount && !seen; ++k)
                    seen = ic->maybeVisible(req.shadedPositions[k], false);
                if (!seen) {
                    out[i] = ShadeVec(0.0f);
                    continue;
                }
            }
            if (ic->hairCache && cache == ic->cache && !spaced && ic->finalPass) {
                icache::Interpolated own;
                if (ic->hairCache->query(Pc, Nc, own, 1.0f, ic->visible)) {
                    out[i] = own.E * (1.0f / 3.14159265f);
                    continue;
                }
                // Made in this bucket, seen by the buckets after it as the frame's own final
                // records are: the same records whatever the threads.
                const float pixel = ic->pixelSize ? ic->pixelSize(P[i]) : 0.0f;
                inCacheSpace = true;
                icache::Record rec =
                    ic->hairCache->make(Pc, Nc, pixel, sampler, seed, ic->frameTime, req.samples);
                inCacheSpace = false;
                rec.owner = ic->owner;
                const uint32_t owner = ic->owner;
                ic->hairCache->insert(rec, ic->visible, [owner](const icache::Record& r) {
                    return r.owner == owner;
                });
                out[i] = rec.E * (1.0f / 3.14159265f);
                continue;
            }
            // (Hits of traced rays have no hair cache: records from farther away, else a few rays.)
            icache::Interpolated loose;
            bool got = false;
            for (float reach : {4.0f, 16.0f})
                if (!got && ic->finalPass)
                    got = cache->query(Pc, Nc, loose, reach * ic->smoothing, ic->visible);
            if (got) {
                out[i] = loose.E * (1.0f / 3.14159265f);
                if (ic->interpolated) ic->interpolated->fetch_add(1, std::memory_order_relaxed);
                continue;
            }
        }
        // The cache's records with the accuracy eased twice, then four times (out[i] set:
        // true).
        auto readLoosely = [&] {
            icache::Interpolated loose;
            for (float reach : {2.0f, 4.0f})
                if (cache->query(Pc, Nc, loose, reach * ic->smoothing, ic->visible)) {
                    out[i] = loose.E * (1.0f / 3.14159265f);
                    if (ic->interpolated) ic->interpolated->fetch_add(1, std::memory_order_relaxed);
                    return true;
                }
            return false;
        };
        if (cached && !ic->mayCreate && !req.readOnly && ic->finalPass) {
            // A traced ray's hit (seen through glass or in a mirror), where no record reaches:
            // the records nearby with a looser accuracy before a small hemisphere of its own,
            // whose noise would show as speckle in what the glass shows.
            if (readLoosely()) continue;
            // Else, on a surface with a global photon map, the map's light of one bounce and
            // more there (what indirectdiffuse() brings, in its units: the approximate
            // evaluation, smooth where 64 rays of its own would speckle).
            if (const icache::PhotonMap* global = globalMapOfSource()) {
                icache::EstimateRequest est;
                est.minBounces = 1;
                est.maxBounces =
                    uint32_t(ic->bounces > 0 ? ic->bounces : hitShader_->frameBounces());
                out[i] = global->estimate(Pw, Nshade, est).indirect;
                continue;
            }
        }
        if (!cached || !ic->mayCreate || req.readOnly) {
            // Brute force: this point's own hemisphere; a small one where the cache could not
            // answer.
            out[i] = ownHemisphere(req.readOnly && cached ? 8
                                   : cached               ? std::max(16, req.samples / 8)
                                                          : req.samples,
                                   seed);
            continue;
        }
        // A hidden point needs no record: the prepass drops it, the frame reads what the
        // cache has nearby (with a much looser accuracy) or leaves it dark, since it is not
        // seen. So is one on the far side of its own object, which the depth test alone let
        // through along the silhouette, where the pixels around see what lies behind: a
        // sphere's records there (their hemispheres inside it) were a sixth of a Cornell
        // box's. It is seen only near pixels where the visibility pass saw a surface from
        // behind, and only where its own object's front does not hide it.
        const bool farSide = req.farSideI && glm::dot(req.farSideI[i], req.farSideI[i]) > 0;
        if (ic->maybeVisible && (!ic->maybeVisible(P[i], farSide) ||
                                 (farSide && hiddenByOwnFront(Pw, Nshade, req.farSideI[i])))) {
            icache::Interpolated loose;
            out[i] = ic->finalPass && cache->query(Pc, Nc, loose, 4 * ic->smoothing, ic->visible)
                         ? loose.E * (1.0f / 3.14159265f)
                         : ShadeVec(0.0f);
            continue;
        }
        // A frame rendered from a shot's records (temporal caching) has them wherever its
        // record pass saw a point: one they leave uncovered is hidden or in a gap neighbour
        // clamping opened, and reads them with a looser accuracy before making a record.
        if (ic->looseFirst && ic->finalPass) {
            if (readLoosely()) continue;
            // It has no visibility pass: a point another surface hides, or its own front
            // (the cube's far faces, the floor under it), needs no record, as the per-frame
            // prepass drops those its depth test finds hidden.
            const ShadeVec I = ic->perspective ? P[i] : ShadeVec(0.0f, 0.0f, P[i].z);
            if (occluderToEye(Pw, Nshade, I) != raytrace::kNone ||
                (farSide && hiddenByOwnFront(Pw, Nshade, req.farSideI[i]))) {
                icache::Interpolated loose;
                out[i] = cache->query(Pc, Nc, loose, 16 * ic->smoothing, ic->visible)
                             ? loose.E * (1.0f / 3.14159265f)
                             : ShadeVec(0.0f);
                continue;
            }
        }
        // Algorithm 5: none reaches the point, a record is made here.
        const float pixel = ic->pixelSize ? ic->pixelSize(P[i]) : 0.0f;
        icache::Record rec;
        {
            RecordTimer timer(ic->times ? &ic->times->totalNs : nullptr);
            inCacheSpace = true;
            rec = cache->make(Pc, Nc, pixel * space.lengthScale, sampler, seed, ic->frameTime,
                              req.samples);
            inCacheSpace = false;
            rec.owner = ic->owner;
            // What a later frame needs to trace this hemisphere again (temporal caching).
            rec.maxDistance = std::min(req.maxdist, 1e30f);
            if (const auto prim = scene_.primitive(from_)) rec.surface = prim->id;
            // Neighbour clamping changes only this bucket's own records: others' are read by
            // buckets running meanwhile, and must stay as they were when those started.
            const uint32_t owner = ic->owner;
            cache->insert(rec, ic->visible,
                          [owner](const icache::Record& r) { return r.owner == owner; });
        }
        if (ic->created) ic->created->fetch_add(1, std::memory_order_relaxed);
        out[i] = (bumped ? icache::extrapolate(rec, Pc, Nsc) : rec.E) * (1.0f / 3.14159265f);
    }
}

}  // namespace reyes

namespace reyes {

void TraceServices::cachedOcclusion(const ShadeVec* P, const ShadeVec* N, size_t n,
                                    const OcclusionRequest& req, float* out) const {
    const IrradianceContext* ic = irradiance_;
    icache::Cache* cache = ic->occlusion;
    if (ic->cacheFor) cache = ic->cacheFor(true, req.maxerror, req, ShadeVec(0.0f), std::string());
    // "coordsystem": records in that space, as for indirectdiffuse.
    const bool spaced = !req.coordsystem.empty();
    const CacheSpace space(spaced ? req.cacheFromWorld : glm::mat4(1.0f));
    // Visibility samples: 1 where a ray escapes (within maxdist), 0 where it hits (eq. 3.1).
    icache::HemisphereSampler sampler = [&](const Vec3& Pc, const Vec3& Nc,
                                            const std::vector<Vec3>& dirs,
                                            std::vector<icache::RadianceSample>& samples) {
        scene_.occlusionRays.fetch_add(dirs.size(), std::memory_order_relaxed);
        RecordTimer rayTimer(ic->times ? &ic->times->raysNs : nullptr);
        const Vec3 Pw = spaced ? space.pointToWorld(Pc) : Pc;
        const Vec3 Nw = spaced ? space.normalToWorld(Nc) : Nc;
        for (size_t k = 0; k < dirs.size(); ++k) {
            const Vec3 dir = spaced ? space.directionToWorld(dirs[k]) : dirs[k];
            const raytrace::Ray r = surfaceRay(Pw, Nw, dir, req.maxdist, raytrace::kTraceRays);
            raytrace::Hit h = scene_.rays().intersect(r);
            samples[k] = h.valid() ? icache::RadianceSample{ShadeVec(0.0f), std::max(h.t, 1e-6f) *
                                                                                space.lengthScale}
                                   : icache::RadianceSample{ShadeVec(1.0f),
                                                            std::numeric_limits<float>::infinity()};
        }
    };
    for (size_t i = 0; i < n; ++i) {
        const Vec3 Pw = toWorldPoint(P[i]);
        Vec3 Nw = toWorldVector(N[i]);
        const float len = glm::length(Nw);
        if (!(len > 0)) {
            out[i] = 0;
            continue;
        }
        Nw /= len;
        const Vec3 Pc = spaced ? space.pointToCache(Pw) : Pw;
        const Vec3 Nc = spaced ? space.normalToCache(Nw) : Nw;
        icache::Interpolated q;
        if (cache->query(Pc, Nc, q, ic->smoothing, ic->visible)) {
            out[i] = std::clamp(1.0f - q.E.x / 3.14159265f, 0.0f, 1.0f);
            continue;
        }
        if (ic->maybeVisible && !ic->maybeVisible(P[i], false)) {
            icache::Interpolated loose;
            out[i] = ic->finalPass && cache->query(Pc, Nc, loose, 4 * ic->smoothing, ic->visible)
                         ? std::clamp(1.0f - loose.E.x / 3.14159265f, 0.0f, 1.0f)
                         : 0.0f;
            continue;
        }
        if (!ic->mayCreate) {
            // Read-only (trace() hits): a point of its own, with fewer rays.
            float blocked = 0;
            OcclusionRequest small = req;
            small.maxerror = 0;
            small.samples = std::max(16, req.samples / 8);
            TraceServices plain(scene_, RaySource{offset_, from_}, time_, depth_, hitShader_,
                                maxDepth_, nullptr);
            plain.occlusion(&P[i], &N[i], 1, small, &blocked);
            out[i] = blocked;
            continue;
        }
        const float pixel = ic->pixelSize ? ic->pixelSize(P[i]) : 0.0f;
        RecordTimer timer(ic->times ? &ic->times->totalNs : nullptr);
        icache::Record rec =
            cache->make(Pc, Nc, pixel * space.lengthScale, sampler,
                        pointSeed(P[i], ic->owner ^ 0x0cc1u), ic->frameTime, req.samples);
        rec.owner = ic->owner;
        const uint32_t owner = ic->owner;
        cache->insert(rec, ic->visible,
                      [owner](const icache::Record& r) { return r.owner == owner; });
        out[i] = std::clamp(1.0f - rec.E.x / 3.14159265f, 0.0f, 1.0f);
    }
}

}  // namespace reyes

namespace reyes {

void TraceServices::queryIrradiance(const ShadeVec* P, const ShadeVec* N, size_t n, ShadeVec* E,
                                    ShadeVec* direction, uint8_t* found) const {
    const IrradianceContext* ic = irradiance_;
    const Mat4& toCamera = scene_.worldToCamera();
    for (size_t i = 0; i < n; ++i) {
        found[i] = 0;
        if (!ic || !ic->cache) continue;
        Vec3 Nw = toWorldVector(N[i]);
        if (!(glm::length(Nw) > 0)) continue;
        icache::Interpolated q;
        if (!ic->cache->query(toWorldPoint(P[i]), glm::normalize(Nw), q, ic->smoothing,
                              ic->visible))
            continue;
        found[i] = 1;
        E[i] = q.E;
        // One direction for the three channels: theirs weighed by their irradiance.
        Vec3 d = q.E.x * q.dominant[0] + q.E.y * q.dominant[1] + q.E.z * q.dominant[2];
        d = transformVector(toCamera, d);
        direction[i] = glm::length(d) > 0 ? glm::normalize(d) : ShadeVec(0.0f);
    }
}

}  // namespace reyes
