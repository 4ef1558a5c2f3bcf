// The photon pass (book §4.3.3.1, Hider "photon"): photons leave the frame's lights by each
// light's own distribution, bounce through the trace scene by each surface's Attribute
// "photon" "shadingmodel" and are stored where they land on diffuse surfaces, in the global
// map (every diffuse landing, L(S|D)*D) and the caustic map (LS+D) that the surface's
// Attribute "photon" "globalmap" / "causticmap" name. No image.
//
// Flux is in the renderer's light units: a map's estimate sum(dPhi) / (pi r^2) is what
// diffuse() gives for the same light, so a point light of intensity I emits 4 pi I, a spot
// the integral of I times its falloff over its cone, a distant light I over each unit of
// area across the scene, an area light pi I (arealight.sl spreads I over its shape).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>

#include "icache/photon_map.h"
#include "reyes/frame_renderer.h"
#include "shading/stratified.h"
#include "util/parallel.h"

namespace reyes {

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kMaxPhotonBounces = 32;

struct Emitter {
    enum class Kind { Point, Spot, Distant, Area, Surface } kind = Kind::Point;
    Vec3 from{0.0f}, axis{0.0f, 0.0f, 1.0f};  // world
    Vec3 colour{1.0f};                        // intensity * lightcolor
    float cosCone = 0, cosInner = 0, beam = 0;
    const LightShape* shape = nullptr;
    Vec3 centre{0.0f};  // distant: the disc across the scene, behind it
    float radius = 0;
    Vec3 flux{0.0f};
    size_t first = 0, count = 0;  // its photons' indices
    // Surface: a glowing mesh of the trace scene (world triangles, their running area).
    const PrimState* prim = nullptr;
    uint32_t user = 0;
    std::vector<Vec3> corners;
    std::vector<float> cdf;
    float area = 0;
    float offset = 0;
    // A point of it, uniform by area, and its normal.
    std::vector<uint32_t> triangleOf;  // each triangle's index in its mesh
    void samplePoint(float u1, float u2, Vec3& p, Vec3& n, Vec3* where = nullptr) const {
        const size_t t =
            std::min(size_t(std::lower_bound(cdf.begin(), cdf.end(), u1 * area) - cdf.begin()),
                     cdf.size() - 1);
        const float lo = t > 0 ? cdf[t - 1] : 0.0f, width = cdf[t] - lo;
        float a = width > 0 ? (u1 * area - lo) / width : 0.5f, b = u2;
        if (a + b > 1) a = 1 - a, b = 1 - b;
        const Vec3 &p0 = corners[3 * t], &p1 = corners[3 * t + 1], &p2 = corners[3 * t + 2];
        p = p0 + a * (p1 - p0) + b * (p2 - p0);
        n = glm::normalize(glm::cross(p1 - p0, p2 - p0));
        if (where) *where = Vec3(float(triangleOf[t]), a, b);
    }
};

float floatParam(const ShaderBinding& b, const char* name, float fallback) {
    for (const Param& p : b.params)
        if (p.name == name && !p.floats.empty()) return p.floats[0];
    return fallback;
}

Vec3 tripleParam(const ShaderBinding& b, const char* name, const Vec3& fallback,
                 bool* found = nullptr) {
    for (const Param& p : b.params)
        if (p.name == name && p.floats.size() >= 3) {
            if (found) *found = true;
            return Vec3(p.floats[0], p.floats[1], p.floats[2]);
        }
    if (found) *found = false;
    return fallback;
}

float smoothstep(float a, float b, float x) {
    if (!(b > a)) return x >= b ? 1.0f : 0.0f;
    const float t = std::clamp((x - a) / (b - a), 0.0f, 1.0f);
    return t * t * (3 - 2 * t);
}

float spotFalloff(const Emitter& e, float cosAngle) {
    return std::pow(std::max(cosAngle, 0.0f), e.beam) * smoothstep(e.cosCone, e.cosInner, cosAngle);
}

// A direction about unit n from (u1, u2): cosine-weighted.
Vec3 cosineAround(const Vec3& n, float u1, float u2) {
    const icache::Frame f = icache::Frame::around(n);
    const float r = std::sqrt(u1), phi = 2 * kPi * u2;
    return r * std::cos(phi) * f.t + r * std::sin(phi) * f.b +
           std::sqrt(std::max(0.0f, 1 - u1)) * n;
}

// A photon's own random numbers: the same whichever thread traces it.
struct PhotonRandom {
    uint32_t state;
    float next() {
        state = hash32(state + 0x9e3779b9u);
        return unitFloat(state);
    }
};

// What a shading model does to a photon (PRMan's names; "" is matte).
struct Model {
    enum class Kind { Matte, Chrome, Refractive, Transparent, Absorbing } kind = Kind::Matte;
    float ior = 1.5f;
    bool known = true;  // false: a name PRMan's list does not have (treated as matte)
};

Model modelOf(const Attributes& a) {
    Model m;
    auto it = a.values.find("photon:shadingmodel");
    if (it == a.values.end() || it->second.strings.empty()) return m;
    const std::string& s = it->second.strings[0];
    if (s == "chrome")
        m.kind = Model::Kind::Chrome;
    else if (s == "glass" || s == "dielectric")
        m.kind = Model::Kind::Refractive;
    else if (s == "water")
        m.kind = Model::Kind::Refractive, m.ior = 1.33f;
    else if (s.rfind("refractive:ior=", 0) == 0) {
        m.kind = Model::Kind::Refractive;
        m.ior = std::max(1.0f, std::strtof(s.c_str() + 15, nullptr));
    } else if (s == "transparent")
        m.kind = Model::Kind::Transparent;
    else if (s == "absorbing")
        m.kind = Model::Kind::Absorbing;
    else if (s != "matte" && !s.empty())
        m.known = false;
    return m;
}

// Unpolarised Fresnel reflectance of a dielectric: cosines of incidence and transmission,
// eta = n_incident / n_transmitted.
float fresnel(float cosi, float cost, float eta) {
    const float rs = (eta * cosi - cost) / (eta * cosi + cost);
    const float rp = (cosi - eta * cost) / (cosi + eta * cost);
    return 0.5f * (rs * rs + rp * rp);
}

}  // namespace

void FrameRenderer::photonPass(Clock::time_point start, int emitCount, bool keep) {
    const TraceScene& ts = *traceScene();
    const raytrace::Scene& scene = ts.rays();
    const Mat4& cameraToWorld = ts.cameraToWorld();
    const float open = camera_.shutterOpen();
    Vec3 lower(0.0f), upper(0.0f);
    const bool anything = scene.bounds(lower, upper);
    const Vec3 sceneCentre = 0.5f * (lower + upper);
    const float sceneRadius = 0.5f * glm::length(upper - lower) * 1.01f;

    // The lights, by what their parameters say they are.
    std::vector<Emitter> emitters;
    for (const FrameLight& light : frame_.lights) {
        if (!light.binding) continue;
        const ShaderBinding& b = *light.binding;
        const Mat4 toWorld = cameraToWorld * b.shaderToCamera.at(open);
        Emitter e;
        e.colour = floatParam(b, "intensity", 1) * tripleParam(b, "lightcolor", Vec3(1.0f));
        bool hasFrom = false, hasTo = false;
        const Vec3 from = tripleParam(b, "from", Vec3(0.0f), &hasFrom);
        const Vec3 to = tripleParam(b, "to", Vec3(0, 0, 1), &hasTo);
        e.from = Vec3(toWorld * Vec4(from, 1.0f));
        const Vec3 toW = Vec3(toWorld * Vec4(to, 1.0f));
        e.axis = glm::length(toW - e.from) > 0 ? glm::normalize(toW - e.from) : Vec3(0, 0, 1);
        const std::string& name = b.name;
        if (light.area) {
            e.kind = Emitter::Kind::Area;
            e.shape = ts.lightShape(light.binding.get());
            if (!e.shape) continue;
            e.flux = kPi * e.colour;
        } else if (name.find("ambient") != std::string::npos) {
            continue;  // light from everywhere at once: nothing to trace
        } else if (name.find("spot") != std::string::npos) {
            e.kind = Emitter::Kind::Spot;
            const float cone = floatParam(b, "coneangle", 0.5235988f);
            e.cosCone = std::cos(cone);
            e.cosInner =
                std::cos(std::max(0.0f, cone - floatParam(b, "conedeltaangle", 0.0872665f)));
            e.beam = floatParam(b, "beamdistribution", 2);
            // The integral of the falloff over the cone, by a fine quadrature in cos theta.
            double integral = 0;
            const int steps = 1024;
            for (int k = 0; k < steps; ++k) {
                const float c = 1 - (1 - e.cosCone) * (float(k) + 0.5f) / float(steps);
                integral += spotFalloff(e, c);
            }
            e.flux = e.colour * float(integral / steps * 2 * kPi * (1 - e.cosCone));
        } else if (name.find("distant") != std::string::npos ||
                   name.find("solar") != std::string::npos) {
            if (!anything) continue;
            e.kind = Emitter::Kind::Distant;
            e.radius = sceneRadius;
            e.centre = sceneCentre - e.axis * sceneRadius * 1.01f;
            e.flux = e.colour * kPi * sceneRadius * sceneRadius;
        } else if (hasFrom || name.find("point") != std::string::npos) {
            e.kind = Emitter::Kind::Point;
            e.flux = e.colour * 4.0f * kPi;
        } else {
            warnOnce("photons: light shader \"" + name +
                         "\" is not one photons can leave (a point, spot, distant or area light); "
                         "it emits none",
                     b.loc);
            continue;
        }
        emitters.push_back(e);
    }
    // Surfaces that glow without being lights (a shader that reads no light, Attribute
    // "irradiance" "color emission"): what rays see of them, they send as photons too, from
    // both sides (as rays see them), as light one bounce deep (it reaches points only along
    // rays). Their flux: the mean of what they send at a few points, times both sides' area.
    const Mat4& worldToCamera = ts.worldToCamera();
    auto emission = [&](const Emitter& em, const std::vector<Vec3>& points,
                        const std::vector<Vec3>& normals, const std::vector<Vec3>& where) {
        std::vector<raytrace::SurfacePoint> hits(points.size());
        std::vector<ShadeVec> I(points.size()), L(points.size(), ShadeVec(0.0f));
        std::vector<size_t> idx(points.size());
        const raytrace::Mesh* mesh = nullptr;
        for (size_t i = 0; i < scene.worldMeshCount() && !mesh; ++i)
            if (const raytrace::Mesh* m = scene.worldMesh(i); m && m->user == em.user) mesh = m;
        for (size_t k = 0; k < points.size(); ++k) {
            hits[k].P = transformPoint(worldToCamera, points[k]);
            hits[k].N = hits[k].Ng =
                glm::normalize(Vec3(glm::transpose(cameraToWorld) * Vec4(normals[k], 0.0f)));
            hits[k].user = em.user;
            hits[k].mesh = mesh;
            hits[k].triangle = uint32_t(where[k].x);
            hits[k].b1 = where[k].y;
            hits[k].b2 = where[k].z;
            if (mesh && !mesh->uv.empty()) {
                const uint32_t* tri = &mesh->triangles[size_t(hits[k].triangle) * 3];
                hits[k].uv = (1 - where[k].y - where[k].z) * mesh->uv[tri[0]] +
                             where[k].y * mesh->uv[tri[1]] + where[k].z * mesh->uv[tri[2]];
            }
            I[k] = -hits[k].N;
            idx[k] = k;
        }
        if (!points.empty()) hitEmission(*em.prim, hits.data(), idx, I.data(), L.data());
        return L;
    };
    for (size_t i = 0; i < scene.worldMeshCount(); ++i) {
        const raytrace::Mesh* mesh = scene.worldMesh(i);
        if (!mesh) continue;
        std::shared_ptr<const PrimitiveContext> ctx = ts.primitive(mesh->user);
        if (!ctx) continue;
        const PrimState& prim = *rayPrimitive(ctx);
        if (glowOf(*ctx->attrs) == Vec3(0.0f) && !emitsByShader(prim)) continue;
        Emitter e;
        e.kind = Emitter::Kind::Surface;
        e.prim = &prim;
        e.user = mesh->user;
        e.offset = ts.sourceFor(ctx.get()).offset;
        const std::vector<Vec3> P = scene.worldVertices(i);
        for (size_t t = 0; t + 2 < mesh->triangles.size(); t += 3) {
            const Vec3 &a = P[mesh->triangles[t]], &b = P[mesh->triangles[t + 1]],
                       &c = P[mesh->triangles[t + 2]];
            const float area = 0.5f * glm::length(glm::cross(b - a, c - a));
            if (!(area > 0)) continue;
            e.corners.insert(e.corners.end(), {a, b, c});
            e.triangleOf.push_back(uint32_t(t / 3));
            e.area += area;
            e.cdf.push_back(e.area);
        }
        if (!(e.area > 0)) continue;
        std::vector<Vec3> points(64), normals(64), where(64);
        for (int k = 0; k < 64; ++k) {
            float u1, u2;
            stratified2D(0x2545f491u, k, 64, u1, u2);
            e.samplePoint(u1, u2, points[size_t(k)], normals[size_t(k)], &where[size_t(k)]);
        }
        Vec3 mean(0.0f);
        for (const ShadeVec& l : emission(e, points, normals, where)) mean += l / 64.0f;
        e.flux = 2.0f * e.area * mean;
        if (mean != Vec3(0.0f)) emitters.push_back(std::move(e));
    }

    // Photons in proportion to each light's flux.
    double total = 0;
    for (const Emitter& e : emitters) total += double(e.flux.x + e.flux.y + e.flux.z);
    const size_t emit = size_t(std::max(1, emitCount));
    // Option "photon" "int maxdiffusedepth" / "maxspeculardepth" (PRMan, 3Delight): the most
    // diffuse and specular bounces a photon makes (unset: until Russian roulette or 32 in all).
    auto depthOption = [&](const char* name) {
        auto it = frame_.options.values.find(std::string("photon:") + name);
        if (it == frame_.options.values.end()) return kMaxPhotonBounces;
        const Param& p = it->second;
        return std::max(0, !p.ints.empty()     ? p.ints[0]
                           : !p.floats.empty() ? int(p.floats[0])
                                               : kMaxPhotonBounces);
    };
    const int maxDiffuse = depthOption("maxdiffusedepth"),
              maxSpecular = depthOption("maxspeculardepth");
    size_t next = 0;
    for (Emitter& e : emitters) {
        const double share = total > 0 ? double(e.flux.x + e.flux.y + e.flux.z) / total : 0.0;
        e.first = next;
        e.count = size_t(std::llround(share * double(emit)));
        if (share > 0 && e.count == 0) e.count = 1;
        next += e.count;
    }
    const size_t photons = next;

    // Traced in chunks (in parallel), gathered in chunk order: the maps do not depend on the
    // threads.
    using Stored = std::map<std::string, std::vector<icache::Photon>>;
    const size_t grain = 4096;
    std::vector<Stored> global((photons + grain - 1) / grain), caustic(global.size());
    std::atomic<uint64_t> bounces{0};
    struct Launch {
        raytrace::Ray ray;
        Vec3 power{0.0f};
        uint32_t bounces = 0;  // what its first landing counts as
        PhotonRandom rng{0};
    };
    parallel::forEach(0, global.size(), [&](size_t chunk) {
        const size_t first = chunk * grain, end = std::min(photons, (chunk + 1) * grain);
        std::vector<Launch> launches(end - first);
        // Glowing surfaces' photons: where they leave, then what the surface sends there.
        std::map<size_t, std::vector<size_t>> fromSurface;
        std::map<size_t, std::vector<Vec3>> surfacePoints, surfaceNormals, surfaceWhere;
        size_t e = 0;
        for (size_t i = first; i < end; ++i) {
            while (e + 1 < emitters.size() && i >= emitters[e].first + emitters[e].count) ++e;
            const Emitter& em = emitters[e];
            const int k = int(i - em.first);
            float u1, u2;
            stratified2D(hash32(uint32_t(e) * 7919u + 17u), k, int(em.count), u1, u2);
            Launch& launch = launches[i - first];
            PhotonRandom& rng = launch.rng;
            rng.state = hash32(uint32_t(i) ^ 0x5bd1e995u);
            Vec3 org, dir, power = em.flux / float(em.count);
            raytrace::Ray& ray = launch.ray;
            ray.mask = raytrace::kTraceRays | raytrace::kIndirectRays;
            ray.time = ts.rayTime(open);
            switch (em.kind) {
                case Emitter::Kind::Point: {
                    const float z = 1 - 2 * u1, r = std::sqrt(std::max(0.0f, 1 - z * z));
                    org = em.from;
                    dir = Vec3(r * std::cos(2 * kPi * u2), r * std::sin(2 * kPi * u2), z);
                    break;
                }
                case Emitter::Kind::Spot: {
                    // Uniform over the cone's solid angle, weighted by the falloff.
                    const float c = 1 - u1 * (1 - em.cosCone),
                                s = std::sqrt(std::max(0.0f, 1 - c * c));
                    const icache::Frame f = icache::Frame::around(em.axis);
                    org = em.from;
                    dir = s * std::cos(2 * kPi * u2) * f.t + s * std::sin(2 * kPi * u2) * f.b +
                          c * em.axis;
                    const float solid = 2 * kPi * (1 - em.cosCone);
                    power = em.colour * spotFalloff(em, c) * solid / float(em.count);
                    break;
                }
                case Emitter::Kind::Distant: {
                    const icache::Frame f = icache::Frame::around(em.axis);
                    const float r = em.radius * std::sqrt(u1), phi = 2 * kPi * u2;
                    org = em.centre + r * std::cos(phi) * f.t + r * std::sin(phi) * f.b;
                    dir = em.axis;
                    break;
                }
                case Emitter::Kind::Area: {
                    Vec3 n;
                    em.shape->sample(u1, u2, org, n);
                    dir = cosineAround(n, rng.next(), rng.next());
                    ray.offset = em.shape->offset;
                    ray.normal = n;
                    break;
                }
                case Emitter::Kind::Surface: {
                    Vec3 n, where;
                    em.samplePoint(u1, u2, org, n, &where);
                    surfaceWhere[e].push_back(where);
                    fromSurface[e].push_back(i - first);
                    surfacePoints[e].push_back(org);
                    surfaceNormals[e].push_back(n);
                    if (rng.next() < 0.5f) n = -n;
                    dir = cosineAround(n, rng.next(), rng.next());
                    ray.offset = em.offset;
                    ray.normal = n;
                    ray.from = em.user;
                    launch.bounces = 1;
                    break;
                }
            }
            ray.org = org;
            ray.dir = dir;
            launch.power = power;
        }
        for (auto& [which, list] : fromSurface) {
            const Emitter& em = emitters[which];
            const std::vector<ShadeVec> L =
                emission(em, surfacePoints[which], surfaceNormals[which], surfaceWhere[which]);
            for (size_t k = 0; k < list.size(); ++k)
                launches[list[k]].power = L[k] * (2.0f * em.area / float(em.count));
        }
        for (Launch& launch : launches) {
            raytrace::Ray& ray = launch.ray;
            PhotonRandom& rng = launch.rng;
            Vec3 power = launch.power;
            bool specularOnly = true;
            int diffuseDepth = 0, specularDepth = 0;
            for (int depth = 0; depth < kMaxPhotonBounces; ++depth) {
                const raytrace::Hit hit = scene.intersect(ray);
                if (!hit.valid()) break;
                bounces.fetch_add(1, std::memory_order_relaxed);
                const raytrace::SurfacePoint sp = scene.surface(ray, hit);
                std::shared_ptr<const PrimitiveContext> ctx = ts.primitive(sp.user);
                if (!ctx) break;
                const Attributes& a = *ctx->attrs;
                const Vec3 d = glm::normalize(ray.dir);
                Vec3 N = glm::length(sp.N) > 0 ? glm::normalize(sp.N) : glm::normalize(sp.Ng);
                const Vec3 facing = glm::dot(N, d) < 0 ? N : -N;
                Vec3 Cs = a.color;
                if (const raytrace::Mesh* mesh = sp.mesh)
                    for (size_t v = 0; v < mesh->vars.size(); ++v)
                        if (mesh->vars[v].name == "Cs" && mesh->vars[v].components == 3) {
                            float c[3];
                            raytrace::Scene::interpolate(sp, v, c);
                            Cs = Vec3(c[0], c[1], c[2]);
                        }
                auto vis = a.values.find("visibility:photon");
                Model model = modelOf(a);
                if (!model.known)
                    warnOnce("photons: Attribute \"photon\" \"shadingmodel\" \"" +
                                 a.stringValue("photon:shadingmodel") +
                                 "\" is none of matte, chrome, glass, water, dielectric, "
                                 "refractive:ior=N, transparent, absorbing; matte",
                             SourceLoc{});
                if (vis != a.values.end() &&
                    ((!vis->second.ints.empty() && vis->second.ints[0] == 0) ||
                     (!vis->second.floats.empty() && vis->second.floats[0] == 0)))
                    model.kind = Model::Kind::Transparent;
                Vec3 newDir = d;
                switch (model.kind) {
                    case Model::Kind::Absorbing:
                        depth = kMaxPhotonBounces;
                        break;
                    case Model::Kind::Transparent:
                        break;
                    case Model::Kind::Matte: {
                        icache::Photon ph;
                        ph.P = sp.P;
                        ph.power = power;
                        ph.dir = d;
                        ph.N = facing;
                        ph.bounces = uint32_t(depth) + launch.bounces;
                        const std::string g = a.stringValue("photon:globalmap");
                        if (!g.empty()) global[chunk][g].push_back(ph);
                        const std::string c = a.stringValue("photon:causticmap");
                        if (!c.empty() && specularOnly && depth > 0)
                            caustic[chunk][c].push_back(ph);
                        // Russian roulette by the albedo: the flux of the survivors stays what the
                        // surface reflects on average (the renderer's matte: Cs times what lands).
                        const float albedo = std::min(1.0f, std::max({Cs.x, Cs.y, Cs.z}));
                        if (!(albedo > 0) || rng.next() >= albedo) {
                            depth = kMaxPhotonBounces;
                            break;
                        }
                        power *= Cs / albedo;
                        newDir = cosineAround(facing, rng.next(), rng.next());
                        specularOnly = false;
                        if (++diffuseDepth > maxDiffuse) depth = kMaxPhotonBounces;
                        break;
                    }
                    case Model::Kind::Chrome:
                        newDir = d - 2 * glm::dot(d, facing) * facing;
                        power *= Cs;
                        break;
                    case Model::Kind::Refractive: {
                        // Into the surface against its normal (N is the outside's), out along it.
                        const bool entering = glm::dot(d, N) < 0;
                        const float eta = entering ? 1.0f / model.ior : model.ior;
                        const float cosi = -glm::dot(d, facing);
                        const float sin2t = eta * eta * std::max(0.0f, 1 - cosi * cosi);
                        const Vec3 reflected = d + 2 * cosi * facing;
                        if (sin2t >= 1) {
                            newDir = reflected;  // total internal reflection
                            break;
                        }
                        const float cost = std::sqrt(1 - sin2t);
                        if (rng.next() < fresnel(cosi, cost, eta)) {
                            newDir = reflected;
                        } else {
                            newDir = eta * d + (eta * cosi - cost) * facing;
                            power *= Cs;  // only what goes through is coloured
                        }
                        break;
                    }
                }
                if ((model.kind == Model::Kind::Chrome || model.kind == Model::Kind::Refractive) &&
                    ++specularDepth > maxSpecular)
                    break;
                if (depth >= kMaxPhotonBounces) break;
                ray.org = sp.P;
                ray.dir = glm::normalize(newDir);
                ray.from = sp.user;
                ray.offset = ts.sourceFor(ctx.get()).offset;
                ray.normal = glm::dot(newDir, facing) >= 0 ? facing : -facing;
                ray.tmax = std::numeric_limits<float>::infinity();
            }
        }
    });
    // The maps, each photons in order of emission, in its kd-tree and to its file.
    // Every map a surface names is written, empty if no photon landed there (a matte sphere
    // makes no caustics: its caustic map holds none).
    std::map<std::string, bool> named[2];
    for (size_t u = 0; u < ts.primitiveCount(); ++u)
        if (std::shared_ptr<const PrimitiveContext> ctx = ts.primitive(uint32_t(u))) {
            const std::string g = ctx->attrs->stringValue("photon:globalmap");
            const std::string c = ctx->attrs->stringValue("photon:causticmap");
            if (!g.empty()) named[0][g] = true;
            if (!c.empty()) named[1][c] = true;
        }
    auto finish = [&](std::vector<Stored>& chunks, const char* kind) {
        std::map<std::string, icache::PhotonMap> maps;
        for (const auto& [file, yes] : named[kind[0] == 'c' ? 1 : 0]) maps[file];
        for (Stored& s : chunks)
            for (auto& [file, list] : s) maps[file].add(list);
        for (auto& [file, map] : maps) {
            map.emitted = photons;
            map.build();
            std::string why;
            if (keep) {
                // Option "photon" "emit" (3Delight's automatic photon maps): the frame's own
                // maps, in memory under their names, for its photonmap() and gathering.
                std::lock_guard lock(photonMutex_);
                LoadedPhotons& slot = photonMaps_[file];
                slot.map = std::make_unique<icache::PhotonMap>(std::move(map));
                slot.typicalRadius = icache::typicalRadius(*slot.map, 100);
            } else if (!map.save(file, &why)) {
                diag_.report(ErrorCode::System, Severity::Error, SourceLoc{},
                             std::string("photons: cannot write the ") + kind + " map " + why);
            }
            if (Stats* st = settings_.stats) {
                // Per map too, by its file's name ("." and "/" would nest the JSON).
                std::string name = std::filesystem::path(file).filename().string();
                for (char& c : name)
                    if (c == '.' || c == '/') c = '_';
                const icache::PhotonMap& held = keep ? *photonMaps_[file].map : map;
                st->add("photon.stored_in." + name, int64_t(held.size()));
                st->add(std::string("photon.") + kind + "_stored", int64_t(held.size()));
                st->add(std::string("photon.") + kind + "_maps", int64_t(1));
                st->add(std::string("photon.") + kind + "_bytes", int64_t(held.memoryBytes()));
            }
        }
    };
    finish(global, "global");
    finish(caustic, "caustic");
    if (Stats* st = settings_.stats) {
        st->add("photon.emitted", int64_t(photons));
        st->add("photon.lights", int64_t(emitters.size()));
        st->add("photon.surface_hits", int64_t(bounces.load()));
        st->add("time.photon_pass_s", std::chrono::duration<double>(Clock::now() - start).count());
    }
}

FrameRenderer::PhotonTarget FrameRenderer::photonTarget(const std::string& file,
                                                        int bounces) const {
    std::lock_guard lock(photonMutex_);
    auto it = photonMaps_.find(file);
    if (it == photonMaps_.end()) {
        LoadedPhotons& slot = photonMaps_[file];
        auto map = std::make_unique<icache::PhotonMap>();
        std::string why;
        if (map->load(file, &why)) {
            slot.typicalRadius = icache::typicalRadius(*map, 100);
            slot.map = std::move(map);
        } else {
            diag_.report(ErrorCode::System, Severity::Warning, SourceLoc{},
                         "photons: " + why + "; its lookups give black");
        }
        it = photonMaps_.find(file);
    }
    PhotonTarget target;
    if (!it->second.map) return target;
    target.map = it->second.map.get();
    if (bounces < 0) return target;
    auto& cache = estimateCaches_[{file, bounces}];
    if (!cache) cache = std::make_unique<icache::EstimateCache>(it->second.typicalRadius);
    target.estimates = cache.get();
    return target;
}

const icache::PhotonMap* FrameRenderer::photonMap(const std::string& file) const {
    return photonTarget(file, -1).map;
}

}  // namespace reyes
