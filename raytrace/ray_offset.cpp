// Ray queries with Tabellion-Lamorlette ray offsetting (book §3.2.1, Fig. 3.2):
//   1. find all intersections within the offset distance on both sides of the origin;
//   2. stop traversal once an intersection beyond the offset is reported;
//   3. the nearest intersection within the offset becomes the effective origin (the origin is
//      unchanged when there is none); of a ray that names the surface it leaves, the nearest
//      intersection with that surface;
//   4. the next hit along the ray is the result.
// The ray starts `offset` behind its origin and a context filter sorts the hits Embree reports
// (in no particular order) as it traverses once: hits inside the band are recorded and
// rejected, so traversal goes on through them; a hit beyond the band is accepted, which
// shortens the ray to it (step 2: nothing farther is visited). Debian's Embree asserts
// tnear >= 0, so moving the origin back is how hits behind it are found.
#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "raytrace/scene.h"
#include "raytrace/scene_impl.h"

namespace raytrace {

namespace {

constexpr int kBandHits = 16;

struct BandHit {
    float s;  // along the ray from the original origin, in units of |dir|
    unsigned geom, prim, inst;
    float u, v;
    float ngx, ngy, ngz;
    bool own;  // on the surface the ray leaves (Ray::from)
};

// RTCIntersectContext first: Embree hands the filter a pointer to it.
struct OffsetContext {
    RTCIntersectContext ctx;
    float band = 0;  // the offset in units of |dir|
    float tmax = 0;  // from the original origin
    int count = 0;
    BandHit hits[kBandHits];
    const Scene::Impl* scene = nullptr;
    uint32_t from = kNone;  // Ray::from
    // transmittance(): the light left after what the ray passed beyond the band, and the
    // translucent triangles already counted (a triangle may be reported more than once).
    Vec3 through{1.0f};
    int counted = 0;
    /// Ready for `ray` in `scene`; returns its band (in units of the ray parameter). The
    /// filter runs only with a band, unless `always`.
    float start(const Scene::Impl* scene, const Ray& ray, RTCFilterFunctionN filter,
                bool always = false);
    unsigned countedMesh[2 * kBandHits];
    float countedT[kBandHits];
};

// The same crossing of a mesh: a ray through an edge it shares reports both triangles at
// the same distance.
inline bool sameCrossing(float a, float b) {
    return std::fabs(a - b) <= 1e-5f * std::max(1.0f, std::max(std::fabs(a), std::fabs(b)));
}

// Records a hit inside the band; false when it lies beyond. (C: OffsetContext or PacketLane,
// which hold the same band state.)
template <class C>
inline bool recordBandHit(C& c, const RTCFilterFunctionNArguments* args, unsigned i) {
    const unsigned N = args->N;
    const float s = RTCRayN_tfar(args->ray, N, i) - c.band;
    if (s > c.band) return false;
    const unsigned geom = RTCHitN_geomID(args->hit, N, i);
    const unsigned prim = RTCHitN_primID(args->hit, N, i);
    const unsigned inst = RTCHitN_instID(args->hit, N, i, 0);
    // High-quality builds may report a triangle twice (spatial splits).
    for (int k = 0; k < c.count; ++k)
        if (c.hits[k].prim == prim && c.hits[k].geom == geom && c.hits[k].inst == inst) return true;
    const bool own = c.from != kNone && c.scene->userOf(geom, inst) == c.from;
    int slot = c.count;
    if (slot == kBandHits) {
        // Full: keep the hits that decide the effective origin, those on the ray's own
        // surface first, then those nearest the origin.
        auto later = [](bool ownA, float sA, bool ownB, float sB) {
            return ownA != ownB ? ownB : std::fabs(sA) > std::fabs(sB);
        };
        slot = 0;
        for (int k = 1; k < kBandHits; ++k)
            if (later(c.hits[k].own, c.hits[k].s, c.hits[slot].own, c.hits[slot].s)) slot = k;
        if (!later(c.hits[slot].own, c.hits[slot].s, own, s)) return true;
    } else {
        ++c.count;
    }
    c.hits[slot] = BandHit{s,
                           geom,
                           prim,
                           inst,
                           RTCHitN_u(args->hit, N, i),
                           RTCHitN_v(args->hit, N, i),
                           RTCHitN_Ng_x(args->hit, N, i),
                           RTCHitN_Ng_y(args->hit, N, i),
                           RTCHitN_Ng_z(args->hit, N, i),
                           own};
    return true;
}

void intersectFilter(const RTCFilterFunctionNArguments* args) {
    auto& c = *reinterpret_cast<OffsetContext*>(args->context);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        if (recordBandHit(c, args, i)) args->valid[i] = 0;  // inside the band: keep going
    }
}

void occludedFilter(const RTCFilterFunctionNArguments* args) {
    auto& c = *reinterpret_cast<OffsetContext*>(args->context);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        if (recordBandHit(c, args, i)) args->valid[i] = 0;
    }
}

// Shadow rays through translucent meshes: opaque hits beyond the band end the ray (accepted),
// translucent ones attenuate it and traversal goes on; band hits wait for step 3.
void transmittanceFilter(const RTCFilterFunctionNArguments* args) {
    auto& c = *reinterpret_cast<OffsetContext*>(args->context);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        if (recordBandHit(c, args, i)) {
            args->valid[i] = 0;
            continue;
        }
        const unsigned N = args->N;
        const unsigned geom = RTCHitN_geomID(args->hit, N, i),
                       inst = RTCHitN_instID(args->hit, N, i, 0);
        const float t = RTCRayN_tfar(args->ray, N, i);
        const Mesh* m = c.scene->meshOf(geom, inst);
        if (!m || !glm::any(glm::lessThan(m->opacity, Vec3(1.0f)))) continue;  // opaque: stop
        bool seen = false;
        for (int k = 0; k < c.counted && !seen; ++k)
            seen = c.countedMesh[2 * k] == geom && c.countedMesh[2 * k + 1] == inst &&
                   sameCrossing(c.countedT[k], t);
        if (!seen) {
            c.through *= Vec3(1.0f) - glm::clamp(m->opacity, 0.0f, 1.0f);
            if (c.counted < kBandHits) {
                c.countedMesh[2 * c.counted] = geom;
                c.countedMesh[2 * c.counted + 1] = inst;
                c.countedT[c.counted] = t;
                ++c.counted;
            }
        }
        args->valid[i] = 0;
    }
}

// Step 3: the band hit nearest the origin, as a distance along the ray (0: none). A ray that
// names the surface it leaves moves only to a hit on that surface: another surface in the
// band is real geometry close by (a grazing ray's stretched band can reach a neighbour while
// its own coarse surface lies beyond it), hit when it is ahead.
template <class C>
inline float effectiveOrigin(const C& c, int& which) {
    which = -1;
    float best = std::numeric_limits<float>::infinity();
    for (int k = 0; k < c.count; ++k) {
        const BandHit& h = c.hits[k];
        if (c.from != kNone && !h.own) continue;
        if (std::fabs(h.s) < best) {
            best = std::fabs(h.s);
            which = k;
        }
    }
    return which < 0 ? 0.0f : c.hits[which].s;
}

// The next band hit past the effective origin (and before tmax), or -1. Hits within a hair of
// the effective origin are the same crossing (a shared edge reports both triangles).
template <class C>
inline int nextBandHit(const C& c, int origin, float sOrigin) {
    const float hair = 1e-4f * c.band;
    int next = -1;
    for (int k = 0; k < c.count; ++k) {
        if (k == origin) continue;
        const float s = c.hits[k].s;
        if (s <= sOrigin + hair || s > c.tmax) continue;
        if (next < 0 || s < c.hits[next].s) next = k;
    }
    return next;
}

// What an occlusion query found: a hit past the band (Embree set tfar to -inf), or a band
// hit past the effective origin.
template <class C>
inline bool blockedAfter(float tfar, const C& c) {
    if (tfar == -std::numeric_limits<float>::infinity()) return true;
    if (c.band <= 0) return false;
    int origin = -1;
    const float sOrigin = effectiveOrigin(c, origin);
    return nextBandHit(c, origin, sOrigin) >= 0;
}

inline void setupRay(RTCRay& r, const Ray& ray, float back) {
    r.org_x = ray.org.x - back * ray.dir.x;
    r.org_y = ray.org.y - back * ray.dir.y;
    r.org_z = ray.org.z - back * ray.dir.z;
    r.dir_x = ray.dir.x;
    r.dir_y = ray.dir.y;
    r.dir_z = ray.dir.z;
    r.tnear = 0;
    r.tfar = ray.tmax + back;
    r.time = std::clamp(ray.time, 0.0f, 1.0f);
    r.mask = ray.mask;
    r.id = 0;
    r.flags = 0;
}

// The offset in units of the ray's parameter, stretched by 1 / cos(theta) when the ray
// knows the normal it leaves.
inline float bandOf(const Ray& ray) {
    if (!(ray.offset > 0)) return 0;
    float len = std::sqrt(glm::dot(ray.dir, ray.dir));
    if (!(len > 0)) return 0.0f;
    float stretch = 1;
    float nl = std::sqrt(glm::dot(ray.normal, ray.normal));
    if (nl > 0) {
        float c = std::fabs(glm::dot(ray.dir, ray.normal)) / (len * nl);
        stretch = 1.0f / std::max(c, 1.0f / kMaxOffsetStretch);
    }
    return ray.offset * stretch / len;
}

float OffsetContext::start(const Scene::Impl* s, const Ray& ray, RTCFilterFunctionN f, bool always) {
    rtcInitIntersectContext(&ctx);
    scene = s;
    from = ray.from;
    band = bandOf(ray);
    tmax = ray.tmax;
    ctx.filter = band > 0 || always ? f : nullptr;
    return band;
}

// A packet of shadow rays, each with its own band state. The filter finds a ray's lane by its
// id: Embree may hand it fewer lanes at a time than the packet has.
constexpr int kPacket = 16;
struct PacketLane {
    float band = 0, tmax = 0;
    int count = 0;
    BandHit hits[kBandHits];
    const Scene::Impl* scene = nullptr;
    uint32_t from = kNone;
};
struct PacketContext {
    RTCIntersectContext ctx;
    PacketLane lane[kPacket];
};

void packetOccludedFilter(const RTCFilterFunctionNArguments* args) {
    auto& p = *reinterpret_cast<PacketContext*>(args->context);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        const unsigned lane = RTCRayN_id(args->ray, args->N, i);
        if (lane < unsigned(kPacket) && recordBandHit(p.lane[lane], args, i)) args->valid[i] = 0;
    }
}

// Lane k of a packet is ray `one`; its id names the lane (for the filter).
inline void putLane(RTCRay16& r, int k, const RTCRay& one) {
    r.org_x[k] = one.org_x;
    r.org_y[k] = one.org_y;
    r.org_z[k] = one.org_z;
    r.tnear[k] = one.tnear;
    r.dir_x[k] = one.dir_x;
    r.dir_y[k] = one.dir_y;
    r.dir_z[k] = one.dir_z;
    r.time[k] = one.time;
    r.tfar[k] = one.tfar;
    r.mask[k] = one.mask;
    r.id[k] = unsigned(k);
    r.flags[k] = 0;
}

inline bool validRay(const Ray& r) {
    return std::isfinite(r.org.x) && std::isfinite(r.org.y) && std::isfinite(r.org.z) &&
           std::isfinite(r.dir.x) && std::isfinite(r.dir.y) && std::isfinite(r.dir.z) &&
           glm::dot(r.dir, r.dir) > 0 && r.tmax > 0 && !std::isnan(r.tmax);
}

}  // namespace

// Embree reports instanced hits' normals in the instance's object space.
void Scene::Impl::toWorld(Hit& h, float time) const {
    if (h.instance == kNone) return;
    Mat4 xf;
    rtcGetGeometryTransform(instances[h.instance]->geometry, time,
                            RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, &xf[0][0]);
    h.Ng = Vec3(glm::transpose(glm::inverse(xf)) * glm::vec4(h.Ng, 0.0f));
}

Hit Scene::intersect(const Ray& ray) const {
    Hit h;
    if (!validRay(ray)) return h;
    OffsetContext c;
    const float band = c.start(impl_.get(), ray, intersectFilter);
    RTCRayHit rh;
    setupRay(rh.ray, ray, band);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(impl_->scene, &c.ctx, &rh);
    int origin = -1;
    const float sOrigin = band > 0 ? effectiveOrigin(c, origin) : 0.0f;
    const int next = band > 0 ? nextBandHit(c, origin, sOrigin) : -1;
    auto fromInst = [](unsigned inst) { return inst == RTC_INVALID_GEOMETRY_ID ? kNone : inst; };
    if (next >= 0) {
        const BandHit& b = c.hits[next];
        h.t = b.s;
        h.instance = fromInst(b.inst);
        h.mesh = b.geom;
        h.triangle = b.prim;
        h.b1 = b.u;
        h.b2 = b.v;
        h.Ng = Vec3(b.ngx, b.ngy, b.ngz);
    } else if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
        h.t = rh.ray.tfar - band;
        h.instance = fromInst(rh.hit.instID[0]);
        h.mesh = rh.hit.geomID;
        h.triangle = rh.hit.primID;
        h.b1 = rh.hit.u;
        h.b2 = rh.hit.v;
        h.Ng = Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
    }
    h.originShift = sOrigin;
    if (h.valid()) impl_->toWorld(h, rh.ray.time);
    return h;
}

bool Scene::occluded(const Ray& ray) const {
    if (!validRay(ray)) return false;
    OffsetContext c;
    const float band = c.start(impl_.get(), ray, occludedFilter);
    RTCRay r;
    setupRay(r, ray, band);
    rtcOccluded1(impl_->scene, &c.ctx, &r);
    return blockedAfter(r.tfar, c);
}

Vec3 Scene::transmittance(const Ray& ray) const {
    if (!translucent_) return Vec3(occluded(ray) ? 0.0f : 1.0f);
    if (!validRay(ray)) return Vec3(1.0f);
    OffsetContext c;
    const float band = c.start(impl_.get(), ray, transmittanceFilter, true);
    RTCRay r;
    setupRay(r, ray, band);
    rtcOccluded1(impl_->scene, &c.ctx, &r);
    if (r.tfar == -std::numeric_limits<float>::infinity()) return Vec3(0.0f);
    if (band <= 0) return c.through;
    // Band hits past the effective origin count like any other.
    int origin = -1;
    const float sOrigin = effectiveOrigin(c, origin);
    const float hair = 1e-4f * c.band;
    for (int k = 0; k < c.count; ++k) {
        const BandHit& b = c.hits[k];
        if (k == origin || b.s <= sOrigin + hair || b.s > c.tmax) continue;
        bool seen = false;  // the other triangle of a shared edge
        for (int j = 0; j < k && !seen; ++j)
            seen = j != origin && c.hits[j].geom == b.geom && c.hits[j].inst == b.inst &&
                   sameCrossing(c.hits[j].s, b.s);
        const Mesh* m = impl_->meshOf(b.geom, b.inst);
        if (!m || seen) continue;
        c.through *= Vec3(1.0f) - glm::clamp(m->opacity, 0.0f, 1.0f);
    }
    return c.through;
}

void Scene::intersect(const Ray* rays, Hit* hits, size_t n) const {
    for (size_t i = 0; i < n; ++i) hits[i] = intersect(rays[i]);
}

// Sixteen rays at a time: shadow rays from a grid toward a light are coherent enough for
// Embree's packet traversal. Each ray gets what occluded(ray) gives it.
void Scene::occluded(const Ray* rays, uint8_t* blocked, size_t n) const {
    for (size_t start = 0; start < n; start += kPacket) {
        const int m = int(std::min<size_t>(kPacket, n - start));
        alignas(64) int valid[kPacket];
        alignas(64) RTCRay16 r;
        PacketContext c;
        rtcInitIntersectContext(&c.ctx);
        c.ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
        bool anyBand = false, anyValid = false;
        // Idle lanes hold a harmless ray all the same.
        RTCRay idle{};
        idle.dir_z = 1;
        for (int k = 0; k < kPacket; ++k) {
            valid[k] = 0;
            RTCRay one = idle;
            if (k < m && validRay(rays[start + size_t(k)])) {
                const Ray& ray = rays[start + size_t(k)];
                PacketLane& lane = c.lane[k];
                lane.band = bandOf(ray);
                lane.tmax = ray.tmax;
                lane.scene = impl_.get();
                lane.from = ray.from;
                anyBand = anyBand || lane.band > 0;
                anyValid = true;
                setupRay(one, ray, lane.band);
                valid[k] = -1;
            }
            putLane(r, k, one);
        }
        if (anyValid) {
            c.ctx.filter = anyBand ? packetOccludedFilter : nullptr;
            rtcOccluded16(valid, impl_->scene, &c.ctx, &r);
        }
        for (int k = 0; k < m; ++k) {
            blocked[start + size_t(k)] = valid[k] == -1 && blockedAfter(r.tfar[k], c.lane[k]) ? 1 : 0;
        }
    }
}

void Scene::intersectRaw(const Ray* rays, Hit* hits, size_t n) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (size_t i = 0; i < n; ++i) {
        RTCRayHit rh;
        setupRay(rh.ray, rays[i], 0.0f);
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(impl_->scene, &ctx, &rh);
        Hit& h = hits[i];
        h = Hit{};
        if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
            h.t = rh.ray.tfar;
            h.mesh = rh.hit.geomID;
            h.triangle = rh.hit.primID;
            h.b1 = rh.hit.u;
            h.b2 = rh.hit.v;
            h.Ng = Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
        }
    }
}

}  // namespace raytrace
