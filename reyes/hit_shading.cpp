#include <algorithm>
#include <map>

#include "reyes/frame_renderer.h"
#include "util/parallel.h"

namespace reyes {

// An area light's shape glows with its radiance: intensity * lightcolor over the area of the
// whole shape (the light's intensity is the whole light's, as illuminateArea counts it).
void addEmission(const PrimState& prim, ShadingGrid& g, float shapeArea) {
    const ShaderBinding* light = prim.attrs->areaLight.get();
    if (!light || !(shapeArea > 0)) return;
    float intensity = 1;
    Vec3 colour(1.0f);
    for (const Param& p : light->params) {
        if (p.name == "intensity" && !p.floats.empty()) intensity = p.floats[0];
        if (p.name == "lightcolor" && p.floats.size() >= 3)
            colour = Vec3(p.floats[0], p.floats[1], p.floats[2]);
    }
    const Vec3 radiance = intensity * colour / shapeArea;
    for (size_t i = 0; i < g.Ci.size(); ++i)
        if (glm::dot(g.N[i], g.I[i]) < 0) g.Ci[i] += g.Oi[i] * radiance;
}

float FrameRenderer::lightShapeArea(const PrimState& p) const {
    const ShaderBinding* light = p.attrs->areaLight.get();
    if (!light) return 0;
    const LightShape* shape = traceScene()->lightShape(light);
    return shape ? shape->area : 0.0f;
}

// Hits grouped by the primitive they belong to, in the order the primitives first appear.
std::vector<std::pair<uint32_t, std::vector<size_t>>> groupHits(const raytrace::SurfacePoint* hits,
                                                                size_t n) {
    std::vector<std::pair<uint32_t, std::vector<size_t>>> groups;
    std::map<uint32_t, size_t> slot;
    for (size_t i = 0; i < n; ++i) {
        if (!hits[i].mesh) continue;
        auto [it, fresh] = slot.emplace(hits[i].user, groups.size());
        if (fresh) groups.push_back({hits[i].user, {}});
        groups[it->second].second.push_back(i);
    }
    return groups;
}

// A grid of the hits idx of one primitive: the points of a grid are unrelated, so it has one
// row and no useful derivatives. `everything`: all primitive variables (for its surface
// shader); else only Cs (a diffuse reflectance for indirect light). `facingRay`: normals turned
// to the side the ray came from; else to the interpolated normal's side.
ShadingGrid hitGrid(const PrimState& prim, const raytrace::SurfacePoint* hits,
                    const std::vector<size_t>& idx, const ShadeVec* I, bool everything,
                    bool facingRay) {
    const size_t m = idx.size();
    ShadingGrid g;
    g.nu = int(m) - 1;
    g.nv = 0;
    g.P.resize(m);
    g.N.resize(m);
    g.Ng.resize(m);
    g.I.resize(m);
    g.dPdu.assign(m, Vec3(0.0f));
    g.dPdv.assign(m, Vec3(0.0f));
    g.u.resize(m);
    g.v.resize(m);
    g.s.resize(m);
    g.t.resize(m);
    g.Cs.assign(m, prim.attrs->color);
    g.Os.assign(m, prim.attrs->opacity);
    for (size_t k = 0; k < m; ++k) {
        const raytrace::SurfacePoint& h = hits[idx[k]];
        g.P[k] = h.P;
        Vec3 ng = glm::normalize(h.Ng), nn = glm::length(h.N) > 0 ? glm::normalize(h.N) : ng;
        if (facingRay && glm::dot(nn, I[idx[k]]) > 0) nn = -nn;
        // The coarse triangle's winding says nothing: the interpolated normal knows which
        // side is out.
        if (glm::dot(ng, nn) < 0) ng = -ng;
        g.Ng[k] = ng;
        g.N[k] = nn;
        g.I[k] = I[idx[k]];
        g.u[k] = g.s[k] = h.uv.x;
        g.v[k] = g.t[k] = h.uv.y;
    }
    const raytrace::Mesh& mesh = *hits[idx[0]].mesh;
    for (size_t var = 0; var < mesh.vars.size(); ++var) {
        const raytrace::MeshVar& mv = mesh.vars[var];
        if (!everything && mv.name != "Cs") continue;
        std::vector<float> vals(m * size_t(mv.components));
        for (size_t k = 0; k < m; ++k)
            raytrace::Scene::interpolate(hits[idx[k]], var, &vals[k * size_t(mv.components)]);
        auto triples = [&](std::vector<Vec3>& dst) {
            for (size_t k = 0; k < m; ++k)
                dst[k] = Vec3(vals[3 * k], vals[3 * k + 1], vals[3 * k + 2]);
        };
        if (mv.name == "s")
            std::copy(vals.begin(), vals.end(), g.s.begin());
        else if (mv.name == "t")
            std::copy(vals.begin(), vals.end(), g.t.begin());
        else if (mv.name == "Cs")
            triples(g.Cs);
        else if (mv.name == "Os")
            triples(g.Os);
        else
            g.inputs.push_back(ShadingVar{mv.name, mv.components, false, std::move(vals)});
    }
    g.Ci.assign(m, Vec3(0.0f));
    g.Oi.assign(m, Vec3(1.0f));
    return g;
}

// Emission (one rule, so that nothing counts twice): light sources, area lights included,
// reach points through their light shaders alone (direct light, here and at the camera's
// points), so a ray that hits an area light's shape brings none of it. Light that no light
// source sends comes along rays only: a surface whose shader reads no light (constant) sends
// its Ci and reflects nothing (false); Attribute "irradiance" "color emission" adds a glow to
// a lit surface. (A surface without a Surface of its own is matte to rays, though
// defaultsurface reads no light: it stands for one unshaded.)
bool FrameRenderer::hitEmission(const PrimState& prim, const raytrace::SurfacePoint* hits,
                                const std::vector<size_t>& idx, const ShadeVec* I,
                                ShadeVec* L) const {
    if (emitsByShader(prim)) {
        ShadingGrid shaded = hitGrid(prim, hits, idx, I, true, false);
        GridServices services(prim.lights, frame_, prim.open, camera_.shutterOpen(), *prim.attrs,
                              textures_.get(), camera_);
        prim.surface->run(shaded, services);
        for (size_t k = 0; k < idx.size(); ++k) L[idx[k]] += shaded.Ci[k];
        return false;
    }
    const Vec3 glow = glowOf(*prim.attrs);
    if (glow != Vec3(0.0f))
        for (size_t k : idx) L[k] += glow;
    return true;
}

bool emitsByShader(const PrimState& prim) {
    return prim.surface && prim.attrs->surface && prim.attrs->surface->name != "defaultsurface" &&
           prim.surface->lightIndependent();
}

Vec3 glowOf(const Attributes& a) {
    auto glow = a.values.find("irradiance:emission");
    if (glow == a.values.end() || glow->second.floats.size() < 3) return Vec3(0.0f);
    const std::vector<float>& e = glow->second.floats;
    return Vec3(e[0], e[1], e[2]);
}

void FrameRenderer::hitRadiance(const raytrace::SurfacePoint* hits, const ShadeVec* I, size_t n,
                                ShadeVec* L, const IrradianceContext* context, int level,
                                int samples, float maxerror, ShadeVec* reflectance,
                                const HitLightProfile* profile) const {
    for (size_t i = 0; i < n; ++i) L[i] = ShadeVec(0.0f);
    if (profile && profile->areaVisibility)
        for (size_t i = 0; i < n; ++i) profile->areaVisibility[i] = 1.0f;
    if (profile && profile->pointLight)
        for (size_t i = 0; i < n; ++i) profile->pointLight[i] = 0.0f;
    if (reflectance)
        for (size_t i = 0; i < n; ++i) reflectance[i] = ShadeVec(0.0f);
    const float open = camera_.shutterOpen();
    for (auto& [user, idx] : groupHits(hits, n)) {
        std::shared_ptr<const PrimitiveContext> ctx = trace_->primitive(user);
        if (!ctx) continue;
        const PrimState& prim = *rayPrimitive(ctx);
        const size_t m = idx.size();
        if (!hitEmission(prim, hits, idx, I, L)) continue;  // it sends light and reflects none
        ShadingGrid g = hitGrid(prim, hits, idx, I, false, true);
        // Final gathering (book §4.3.3.3): where the hit surface has a global photon map, its
        // estimate is the light the hit reflects (direct, indirect, caustics: the approximate
        // evaluation); hits nearer the ray's origin than the estimate's radius (corners,
        // where its blur shows) take direct light from the lights and only the indirect
        // photons from the map.
        const bool pathTrace =
            context && context->pathTrace >= 0 ? context->pathTrace > 0 : ic_->secondaryPathTrace();
        const int levels =
            std::min(context && context->bounces > 0 ? context->bounces : ic_->bounces(),
                     pathTrace ? IrradianceDriver::kMaxPathBounces : IrradianceDriver::kMaxBounces);
        std::vector<uint8_t> accurate(m, 1);
        PhotonTarget global;
        const std::string globalMap = prim.attrs->stringValue("photon:globalmap");
        if (!globalMap.empty()) global = photonTarget(globalMap, std::max(0, levels - level));
        if (global.map) {
            // The estimates cached (§4.3.3.4) where the hits are a bucket's, with its tags.
            const bool cached = context && context->visible;
            const bool mayInsert = cached && context->mayCreate;
            std::function<bool(uint32_t)> visible;
            if (cached)
                visible = [context](uint32_t owner) {
                    thread_local icache::Record probe;
                    probe.owner = owner;
                    return context->visible(probe);
                };
            icache::EstimateRequest req;
            // The bounces left below this one: photons that left more surfaces are light of
            // deeper bounces than asked.
            req.maxBounces = uint32_t(std::max(0, levels - level));
            auto est = prim.attrs->values.find("photon:estimator");
            if (est != prim.attrs->values.end())
                req.count = std::max(1, !est->second.ints.empty()     ? est->second.ints[0]
                                        : !est->second.floats.empty() ? int(est->second.floats[0])
                                                                      : req.count);
            const Mat4& toWorld = trace_->cameraToWorld();
            for (size_t k = 0; k < m; ++k) {
                const Vec3 Pw = transformPoint(toWorld, g.P[k]);
                const Vec3 Nw = glm::normalize(transformVector(toWorld, g.N[k]));
                icache::Estimate e;
                if (cached && global.estimates->lookup(Pw, Nw, visible, e)) {
                    photonEstimatesCached_.fetch_add(1, std::memory_order_relaxed);
                } else {
                    e = global.map->estimate(Pw, Nw, req);
                    photonEstimates_.fetch_add(1, std::memory_order_relaxed);
                    if (mayInsert && e.radius > 0)
                        global.estimates->insert(
                            {Pw, Nw, e.E, e.indirect, e.radius, context->owner});
                }
                const float distance = glm::length(I[idx[k]]);
                accurate[k] = distance < e.radius ? 1 : 0;
                L[idx[k]] += g.Cs[k] * (accurate[k] ? e.indirect : e.E);
            }
        }
        if (reflectance)
            for (size_t k = 0; k < m; ++k) reflectance[idx[k]] = g.Cs[k];
        GridServices services(prim.lights, frame_, prim.open, open, *prim.attrs, textures_.get(),
                              camera_);
        services.enableRays(this, ctx.get(), maxTraceDepth_);
        services.setAreaLights(&areaLights_);
        // Below the last bounce, the hits' own indirect light from the next level's cache,
        // with half the rays and the accuracy eased by sqrt 2 (§4.3.2), or along one path.
        // (A call's own "bounces" and "pathtrace" over the Option's.)
        if (global.map) {
            // The map holds every bounce.
        } else if (level < levels && pathTrace) {
            pathStep(*ctx, g, idx, context, level, L);
        } else if (level < levels) {
            const IrradianceContext next = ic_->nextBounce(context, level);
            const TraceScene& ts = *trace_;
            TraceServices rays(ts, ts.sourceFor(ctx.get()), ts.rayTime(open), maxTraceDepth_, this,
                               maxTraceDepth_, &next);
            IndirectRequest req;
            req.samples = std::max(16, samples / 2);
            req.maxerror = maxerror;
            std::vector<ShadeVec> indirect(m, ShadeVec(0.0f));
            rays.indirectDiffuse(g.P.data(), g.N.data(), m, req, indirect.data());
            for (size_t k = 0; k < m; ++k) L[idx[k]] += g.Cs[k] * indirect[k];
        }
        // Direct light times the diffuse reflectance: a matte surface of colour Cs (§4.3).
        // For a profile, the sums over the channels of what area lights send with their
        // shadows and without, and of what the other lights send.
        std::vector<float> areaLit, areaOpen;
        if (profile) {
            areaLit.assign(m, 0.0f);
            areaOpen.assign(m, 0.0f);
            services.keepUnshadowed();
        }
        auto sum = [](const ShadeVec& c) { return c.x + c.y + c.z; };
        LightSample sample;
        for (size_t l = 0; l < services.lightCount(); ++l) {
            services.illuminate(l, g, sample);
            if (sample.ambient) continue;
            const bool area = profile && services.areaSample(l);
            const std::vector<ShadeVec>& unshadowed = services.unshadowedCl();
            for (size_t k = 0; k < m && k < sample.Cl.size() && k < sample.L.size(); ++k) {
                if (!accurate[k]) continue;
                float len = glm::length(sample.L[k]);
                if (!(len > 0)) continue;
                float cosine = glm::dot(g.N[k], sample.L[k] / len);
                if (!(cosine > 0)) continue;
                const ShadeVec reflected = g.Cs[k] * sample.Cl[k] * cosine;
                L[idx[k]] += reflected;
                if (area) {
                    areaLit[k] += sum(reflected);
                    if (k < unshadowed.size()) areaOpen[k] += sum(g.Cs[k] * unshadowed[k] * cosine);
                } else if (profile && profile->pointLight) {
                    profile->pointLight[idx[k]] += sum(reflected);
                }
            }
        }
        if (profile && profile->areaVisibility)
            for (size_t k = 0; k < m; ++k)
                if (areaOpen[k] > 0)
                    profile->areaVisibility[idx[k]] =
                        std::clamp(areaLit[k] / areaOpen[k], 0.0f, 1.0f);
    }
}

// One step of a path from each hit (book §4.3.1): a cosine-weighted direction (so a matte
// surface's reflected radiance is Cs times the radiance arriving along it), and below the
// third bounce Russian roulette: a path goes on with probability q, its light weighted by
// 1/q, which keeps the estimate unbiased.
void FrameRenderer::pathStep(const PrimitiveContext& ctx, const ShadingGrid& g,
                             const std::vector<size_t>& idx, const IrradianceContext* context,
                             int level, ShadeVec* L) const {
    std::vector<ShadeVec> P, N, dir;
    std::vector<size_t> which;
    std::vector<float> survival;
    for (size_t k = 0; k < idx.size(); ++k) {
        const ShadeVec& cs = g.Cs[k];
        const float albedo = std::max({cs.x, cs.y, cs.z});
        if (!(albedo > 0)) continue;
        const uint32_t seed = pointSeed(g.P[k], uint32_t(level) * 0x85ebca6bu);
        const float q = level >= 3 ? std::clamp(albedo, 0.05f, 0.95f) : 1.0f;
        if (q < 1 && unitFloat(hash32(seed ^ 0x27d4eb2fu)) >= q) continue;
        const float u1 = unitFloat(hash32(seed)), u2 = unitFloat(hash32(seed ^ 0x68bc21ebu));
        const float r = std::sqrt(u1), phi = 6.2831853f * u2;
        const icache::Frame f = icache::Frame::around(g.N[k]);
        P.push_back(g.P[k]);
        N.push_back(g.N[k]);
        dir.push_back(r * std::cos(phi) * f.t + r * std::sin(phi) * f.b +
                      std::sqrt(std::max(0.0f, 1.0f - u1)) * g.N[k]);
        which.push_back(k);
        survival.push_back(q);
    }
    if (which.empty()) return;
    IrradianceContext next = context ? *context : IrradianceContext{};
    next.level = level + 1;
    next.cache = nullptr;
    next.cacheFor = nullptr;
    next.created = next.interpolated = nullptr;
    next.times = nullptr;
    next.maybeVisible = nullptr;
    next.finalPass = true;
    const TraceScene& ts = *trace_;
    TraceServices rays(ts, ts.sourceFor(&ctx), ts.rayTime(camera_.shutterOpen()), maxTraceDepth_,
                       this, maxTraceDepth_, &next);
    std::vector<ShadeVec> Lin(which.size());
    rays.pathRays(P.data(), N.data(), dir.data(), which.size(), level + 1, Lin.data());
    for (size_t j = 0; j < which.size(); ++j)
        L[idx[which[j]]] += g.Cs[which[j]] * Lin[j] / survival[j];
}

const TraceScene* FrameRenderer::traceScene() const {
    parallel::callOnce(traceOnce_, [&] { trace_ = std::make_unique<TraceScene>(frame_, camera_); });
    return trace_.get();
}

const PrimState* FrameRenderer::rayPrimitive(
    const std::shared_ptr<const PrimitiveContext>& ctx) const {
    std::lock_guard lock(rayPrimsMutex_);
    auto& slot = rayPrims_[ctx.get()];
    if (!slot) {
        slot = std::make_unique<PrimState>();
        auto* self = const_cast<FrameRenderer*>(this);
        std::lock_guard primsLock(self->primsMutex_);
        self->bindPrimitive(*slot, FramePrimitive{ctx, nullptr});
    }
    return slot.get();
}

void FrameRenderer::shadeVolume(const Shader& volume, const ShadeVec* from, const ShadeVec* to,
                                size_t n, ShadeVec* Ci) const {
    if (n == 0) return;
    // The rays as a one-row grid: P where each ends, I along it (its length the distance),
    // Ci what it brings, Oi opaque. Volume shaders on rays see no lights.
    ShadingGrid g;
    g.nu = int(n) - 1;
    g.nv = 0;
    g.P.assign(to, to + n);
    g.I.resize(n);
    g.N.resize(n);
    for (size_t i = 0; i < n; ++i) {
        g.I[i] = to[i] - from[i];
        float len = glm::length(g.I[i]);
        g.N[i] = len > 0 ? -g.I[i] / len : Vec3(0, 0, -1);
    }
    g.Ng = g.N;
    g.dPdu.assign(n, Vec3(0.0f));
    g.dPdv.assign(n, Vec3(0.0f));
    g.u.assign(n, 0.0f);
    g.v.assign(n, 0.0f);
    g.s.assign(n, 0.0f);
    g.t.assign(n, 0.0f);
    g.Cs.assign(n, Vec3(1.0f));
    g.Os.assign(n, Vec3(1.0f));
    g.Ci.assign(Ci, Ci + n);
    g.Oi.assign(n, Vec3(1.0f));
    static const Attributes plain;
    GridServices services(lights_none_, frame_, Mat4(1.0f), camera_.shutterOpen(), plain,
                          textures_.get(), camera_);
    volume.run(g, services);
    for (size_t i = 0; i < n; ++i) Ci[i] = g.Ci[i];
}

void FrameRenderer::shadeHits(const raytrace::SurfacePoint* hits, const ShadeVec* I, size_t n,
                              int depth, ShadeVec* Ci, const Shader* const* incident) const {
    const float open = camera_.shutterOpen();
    for (auto& [user, idx] : groupHits(hits, n)) {
        std::shared_ptr<const PrimitiveContext> ctx = trace_->primitive(user);
        if (!ctx) continue;
        const PrimState& prim = *rayPrimitive(ctx);
        if (!prim.surface) continue;
        const size_t m = idx.size();
        ShadingGrid g = hitGrid(prim, hits, idx, I, true, false);
        GridServices services(prim.lights, frame_, prim.open, open, *prim.attrs, textures_.get(),
                              camera_);
        services.enableRays(this, ctx.get(), depth);
        // The ray came through `incident`; seen from outside (against the normal) the
        // surface's inside is opposite, from inside its outside.
        const bool fromOutside = glm::dot(g.I[0], g.Ng[0]) < 0;
        services.setVolumes(nullptr, incident ? incident[idx[0]] : nullptr,
                            fromOutside ? prim.interior.get() : prim.exterior.get(),
                            prim.interior.get(), prim.exterior.get());
        services.setAreaLights(&areaLights_);
        // Hits read the finished prepass's records only (and make none): what they get does
        // not depend on which bucket's rays found them first.
        IrradianceContext ic = ic_->hitContext(pass_.kind == PassKind::Final, textures_.get());
        services.setIrradiance(&ic);
        prim.surface->run(g, services);
        addEmission(prim, g, lightShapeArea(prim));
        for (size_t k = 0; k < m; ++k) Ci[idx[k]] = g.Ci[k];
    }
}

bool FrameRenderer::bakedRadiance(const raytrace::Scene& scene, const raytrace::Hit* hits,
                                  const Vec3* dirs, size_t n, const IrradianceContext* context,
                                  ShadeVec* L, uint8_t* baked, bool mayBake) const {
    const IrradiancePassOptions& o = ic_->passOptions();
    // One bounce only: deeper levels need each hit's own indirect light.
    if (!o.bakedHitLight || (context && (context->level > 1 || context->bounces > 1)) ||
        (!(context && context->bounces > 0) && ic_->bounces() > 1))
        return false;
    parallel::callOnce(vertexOnce_, [&] {
        const IrradianceContext plain = rayContext();
        vertexLight_ = std::make_unique<VertexLight>(*traceScene(), *this, plain, o.hitLightSpacing,
                                                     o.hitLightContrast);
    });
    vertexLight_->at(scene, hits, dirs, n, L, baked, mayBake);
    return true;
}

}  // namespace reyes
