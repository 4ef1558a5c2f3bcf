// Lighting built-ins (RISpec 3.2 §15.4): ambient, diffuse, specular, specularbrdf, phong, and
// the ray-traced calls, answered by the renderer's RayServices; without a trace scene they
// give their documented neutral values (trace: black, transmission: fully visible,
// occlusion: none).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>

#include "shading/shadeops.h"
#include "shading/vm.h"
#include "util/diagnostics.h"

namespace reyes::sl {

namespace {

// ambient(): the sum of the ambient lights.
void opAmbient(Vm& vm, const Instr& in) {
    const auto& lights = vm.lightsAtP();
    vm.forResult(in.dst, [&](size_t i) {
        ShadeVec c(0.0f);
        for (const LightSample& l : lights)
            if (l.ambient && i < l.Cl.size()) c += l.Cl[i];
        setVec(vm, in.dst, i, c);
    });
}

// The non-ambient lights in the hemisphere around N (illuminance(P, N, PI/2)): f(Cl, Ln, Nn)
// summed, where `prepare(i)` runs first at each point (for what does not depend on the light).
template <class Prepare, class F>
void sumLights(Vm& vm, const Instr& in, int normal, Prepare prepare, F f) {
    const auto& lights = vm.lightsAtP();
    const auto& dirs = vm.lightDirections();
    const TripleView nv(vm, normal), d(vm, in.dst);
    vm.forResult(in.dst, [&](size_t i) {
        ShadeVec Nn = unitLength(nv[i]), c(0.0f);
        prepare(i);
        for (size_t l = 0; l < lights.size(); ++l) {
            const LightSample& ls = lights[l];
            if (ls.ambient || i >= ls.Cl.size() || i >= dirs[l].size()) continue;
            const ShadeVec& Ln = dirs[l][i];
            float cosine = glm::dot(Nn, Ln);
            if (cosine <= 0) continue;
            c += f(ls.Cl[i], Ln, Nn, cosine);
        }
        d.set(i, c);
    });
}

// diffuse(N) = sum of Cl (normalize(L) . N)
void opDiffuse(Vm& vm, const Instr& in) {
    sumLights(
        vm, in, in.args[0], [](size_t) {},
        [](const ShadeVec& Cl, const ShadeVec&, const ShadeVec&, float cosine) { return Cl * cosine; });
}

// specularbrdf(L, N, V, roughness) = pow(max(0, N . H), 8 / roughness), H = normalize(L + V).
// RISpec's example writes 1 / roughness; PRMan's highlight (BMRT's "prmanspecular", Aqsis's
// specular and specularbrdf) is the narrower 8 / roughness, which the shaders and scenes
// written for them (plastic's roughness 0.1) are tuned to.
float specularExponent(float roughness) { return 8.0f / std::max(roughness, 1e-4f); }

float brdf(const ShadeVec& Ln, const ShadeVec& Nn, const ShadeVec& V, float roughness) {
    ShadeVec H = normalized(Ln + V);
    return std::pow(std::max(0.0f, glm::dot(Nn, H)), specularExponent(roughness));
}

void opSpecular(Vm& vm, const Instr& in) {
    const int Vr = in.args[1], rough = in.args[2];
    // Uniform operands once, varying ones at each point.
    const bool Vvaries = vm.varying(Vr), roughVaries = vm.varying(rough);
    const TripleView Vv(vm, Vr);
    ShadeVec V = unitLength(Vv[0]);
    float exponent = specularExponent(at(vm, rough, 0));
    sumLights(
        vm, in, in.args[0],
        [&](size_t i) {
            if (Vvaries) V = unitLength(Vv[i]);
            if (roughVaries) exponent = specularExponent(at(vm, rough, i));
        },
        [&](const ShadeVec& Cl, const ShadeVec& Ln, const ShadeVec& Nn, float) {
            ShadeVec H = normalized(Ln + V);
            return Cl * std::pow(std::max(0.0f, glm::dot(Nn, H)), exponent);
        });
}

void opSpecularbrdf(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) {
        float b = brdf(normalized(vec(vm, in.args[0], i)), normalized(vec(vm, in.args[1], i)),
                       normalized(vec(vm, in.args[2], i)), at(vm, in.args[3], i));
        setVec(vm, in.dst, i, ShadeVec(b));
    });
}

// phong(N, V, size) = sum of Cl pow(max(0, R . Ln), size), R = reflect(-V, N)
void opPhong(Vm& vm, const Instr& in) {
    const int Vr = in.args[1], size = in.args[2];
    ShadeVec v;
    float power = 1;
    sumLights(
        vm, in, in.args[0],
        [&](size_t i) {
            v = normalized(vec(vm, Vr, vm.varying(Vr) ? i : 0));
            power = at(vm, size, vm.varying(size) ? i : 0);
        },
        [&](const ShadeVec& Cl, const ShadeVec& Ln, const ShadeVec& Nn, float) {
            ShadeVec R = -v - 2.0f * glm::dot(-v, Nn) * Nn;
            return Cl * std::pow(std::max(0.0f, glm::dot(R, Ln)), power);
        });
}

// The active points' values of a triple argument, compacted.
std::vector<ShadeVec> activeTriples(Vm& vm, int r, const std::vector<size_t>& active) {
    std::vector<ShadeVec> out(active.size());
    const bool v = vm.varying(r);
    for (size_t k = 0; k < active.size(); ++k) out[k] = vec(vm, r, v ? active[k] : 0);
    return out;
}

std::vector<size_t> activePoints(Vm& vm, int dst) {
    std::vector<size_t> active;
    vm.forResult(dst, [&](size_t i) { active.push_back(i); });
    return active;
}

// transmission(Psrc, Pdst): the light that gets through from one point to the other.
void opTransmission(Vm& vm, const Instr& in) {
    const RayServices* rays = vm.services() ? vm.services()->rays() : nullptr;
    std::vector<size_t> active = activePoints(vm, in.dst);
    std::vector<ShadeVec> out(active.size(), ShadeVec(1.0f));
    if (rays) {
        std::vector<ShadeVec> from = activeTriples(vm, in.args[0], active),
                              to = activeTriples(vm, in.args[1], active);
        rays->transmission(from.data(), to.data(), active.size(), out.data());
    }
    for (size_t k = 0; k < active.size(); ++k) setVec(vm, in.dst, active[k], out[k]);
}

// The cache options both calls take: "weight", "minpixeldist", "maxpixeldist". True when
// `name` was one of them.
bool cacheOption(Vm& vm, const std::string& name, int value, CacheOverrides& o) {
    const bool isString = vm.program().regs[size_t(value)].type == Type::String;
    if (name == "coordsystem" && isString) {
        const std::string& space = vm.str(value);
        if (space.empty() || space == "world") return true;
        glm::mat4 m(1.0f);
        if (vm.services() && vm.services()->transformMatrix("world", space, m)) {
            o.coordsystem = space;
            o.cacheFromWorld = m;
        } else {
            runtimeWarningOnce(SourceLoc{}, "unknown coordsystem \"" + space + "\"; world");
        }
        return true;
    }
    if (name == "weight" && isString) {
        const std::string& w = vm.str(value);
        if (w == "ward") o.weighting = 0;
        else if (w == "tabellion") o.weighting = 1;
        return true;
    }
    if (isString) return false;
    // (Negative values: unset, the frame's.)
    const float v = at(vm, value, 0);
    if (name == "minpixeldist") o.minPixels = v >= 0 ? v : o.minPixels;
    else if (name == "maxpixeldist") o.maxPixels = v >= 0 ? v : o.maxPixels;
    else return false;
    return true;
}

// occlusion(P, N, samples [, "maxdist", d, "coneangle", a]): the blocked fraction of a
// cosine-weighted cone of rays (brute force; the irradiance cache answers it later).
// Hemisphere rays from a grid's border points: a REYES grid's borders lie on its mesh's
// edges, so at a concave crease the face beside passes through the ray origin, and a ray
// toward it would meet it at distance 0, which ray offsetting cannot tell from the origin's
// own surface: it leaked through to whatever lay behind. From a quarter of a micropolygon
// inside the grid such rays meet the neighbouring face ahead of them. `points` are the call's
// points (active ones), stepped by `grid`'s own (its P, or its undisplaced Pbase).
}  // namespace

void stepOffBorders(const ShadingGrid& g, const std::vector<ShadeVec>& grid,
                    const std::vector<size_t>& active, std::vector<ShadeVec>& points) {
    if (!g.surface || g.nu < 1 || g.nv < 1 || grid.size() != g.count()) return;
    const int rowLength = g.nu + 1;
    for (size_t k = 0; k < active.size(); ++k) {
        const size_t i = active[k];
        const int u = int(i % size_t(rowLength)), v = int(i / size_t(rowLength));
        ShadeVec step(0.0f);
        if (u == 0) step += grid[g.index(1, v)] - grid[i];
        if (u == g.nu) step += grid[g.index(g.nu - 1, v)] - grid[i];
        if (v == 0) step += grid[g.index(u, 1)] - grid[i];
        if (v == g.nv) step += grid[g.index(u, g.nv - 1)] - grid[i];
        points[k] += 0.25f * step;
    }
}

namespace {

// `first`: where P is among the arguments (1 after an occlusion map's name).
void occlusionFrom(Vm& vm, const Instr& in, size_t first) {
    const RayServices* rays = vm.services() ? vm.services()->rays() : nullptr;
    std::vector<size_t> active = activePoints(vm, in.dst);
    std::vector<float> out(active.size(), 0.0f);
    if (rays) {
        OcclusionRequest req;
        if (first == 0) req.samples = std::max(1, int(at(vm, in.args[2], 0)));
        for (size_t k = first + 3; k + 1 < in.args.size(); k += 2) {
            const std::string& name = vm.str(in.args[k]);
            if (cacheOption(vm, name, in.args[k + 1], req)) continue;
            if (name == "maxdist") req.maxdist = at(vm, in.args[k + 1], 0);
            else if (name == "coneangle") req.coneangle = at(vm, in.args[k + 1], 0);
            else if (name == "maxerror") req.maxerror = at(vm, in.args[k + 1], 0);
            else if (name == "samples") req.samples = std::max(1, int(at(vm, in.args[k + 1], 0)));
        }
        std::vector<ShadeVec> P = activeTriples(vm, in.args[first], active),
                              N = activeTriples(vm, in.args[first + 1], active);
        stepOffBorders(vm.grid(), vm.grid().P, active, P);
        rays->occlusion(P.data(), N.data(), active.size(), req, out.data());
    }
    for (size_t k = 0; k < active.size(); ++k) at(vm, in.dst, active[k]) = out[k];
}

void opOcclusion(Vm& vm, const Instr& in) { occlusionFrom(vm, in, 0); }

// occlusion("map", P, N, samples, ...) (Aqsis, PRMan 11): occlusion read from a map of shadow
// maps made by MakeOcclusion. There are no such maps here: the rays answer the same question
// over the whole hemisphere (the map's "blur" and "bias" have nothing to act on).
void opOcclusionMap(Vm& vm, const Instr& in) {
    warnOnce("occlusion map", in.loc,
             "occlusion maps are not supported; occlusion(\"" + vm.str(in.args[0]) +
                 "\", ...) is ray traced");
    occlusionFrom(vm, in, 1);
}

// indirectdiffuse(P, N, samples [, "maxdist", d, "maxerror", e]): one bounce of diffuse light.
void opIndirectdiffuse(Vm& vm, const Instr& in) {
    const RayServices* rays = vm.services() ? vm.services()->rays() : nullptr;
    std::vector<size_t> active = activePoints(vm, in.dst);
    std::vector<ShadeVec> out(active.size(), ShadeVec(0.0f));
    if (rays && !active.empty()) {
        IndirectRequest req;
        req.samples = std::max(1, int(at(vm, in.args[2], 0)));
        std::string environmentSpace = "world";
        // Hair (book §3.2.4): the lookup is made at the hair's root on the surface it grows
        // from, with that surface's normal, and darkened towards the root.
        int hairRoot = -1, hairNormal = -1, selfShadow = -1;
        for (size_t k = 3; k + 1 < in.args.size(); k += 2) {
            const std::string& name = vm.str(in.args[k]);
            const int value = in.args[k + 1];
            if (cacheOption(vm, name, value, req)) continue;
            const Type type = vm.program().regs[size_t(value)].type;
            if (name == "hairroot" && components(type) == 3) {
                hairRoot = value;
                continue;
            }
            if (name == "hairnormal" && components(type) == 3) {
                hairNormal = value;
                continue;
            }
            if (name == "selfshadow" && type == Type::Float) {
                selfShadow = value;
                continue;
            }
            if (type == Type::String) {
                if (name == "environmentmap") req.environmentMap = vm.str(value);
                else if (name == "environmentspace") environmentSpace = vm.str(value);
                continue;
            }
            if ((name == "environmentcolor" || name == "background") && components(type) == 3) {
                req.hasBackground = true;
                req.background = vec(vm, value, 0);
            } else if (name == "maxdist") {
                req.maxdist = at(vm, value, 0);
            } else if (name == "maxerror") {
                req.maxerror = at(vm, value, 0);
            } else if (name == "samples") {
                req.samples = std::max(1, int(at(vm, value, 0)));
            } else if (name == "bounces") {
                req.bounces = std::clamp(int(at(vm, value, 0)), 0, 64);
            } else if (name == "pathtrace") {
                req.pathTrace = at(vm, value, 0) != 0 ? 1 : 0;
            }
        }
        if (!req.environmentMap.empty() && environmentSpace != "world" &&
            !vm.services()->transformMatrix("world", environmentSpace, req.environmentFromWorld)) {
            warnOnce("environmentspace", in.loc,
                     "unknown environmentspace \"" + environmentSpace + "\"; world");
        }
        std::vector<ShadeVec> P = activeTriples(vm, in.args[0], active),
                              N = activeTriples(vm, in.args[1], active);
        if (hairRoot >= 0) {
            const std::vector<ShadeVec> shaded = P;
            req.shadedPositions = shaded.data();
            P = activeTriples(vm, hairRoot, active);
            if (hairNormal >= 0) N = activeTriples(vm, hairNormal, active);
            for (ShadeVec& n : N) n = normalized(n);
            req.readOnly = true;
            // A strand's points share its root: one lookup for all of them.
            bool oneRoot = !active.empty();
            for (size_t k = 1; k < active.size() && oneRoot; ++k) oneRoot = P[k] == P[0] && N[k] == N[0];
            if (oneRoot) {
                // Seen if any point of the strand may be.
                req.shadedCount = shaded.size();
                rays->indirectDiffuse(P.data(), N.data(), 1, req, out.data());
                std::fill(out.begin(), out.end(), out[0]);
            } else {
                rays->indirectDiffuse(P.data(), N.data(), active.size(), req, out.data());
            }
            // The fake self-shadowing of the book: mix(1 - k, 1, v), v along the hair.
            const std::vector<float>& v = vm.grid().v;
            if (selfShadow >= 0)
                for (size_t k = 0; k < active.size(); ++k) {
                    const float ks = std::clamp(at(vm, selfShadow, active[k]), 0.0f, 1.0f);
                    const float along = active[k] < v.size() ? std::clamp(v[active[k]], 0.0f, 1.0f) : 1.0f;
                    out[k] *= (1.0f - ks) + ks * along;
                }
            for (size_t k = 0; k < active.size(); ++k) setVec(vm, in.dst, active[k], out[k]);
            return;
        }
        stepOffBorders(vm.grid(), vm.grid().P, active, P);
        // The grid's geometric normals, turned to the side N is on (§3.2.2); on displaced
        // grids the undisplaced surface's points and normals (§3.2.3).
        std::vector<ShadeVec> Ng, base, farSideI;
        const ShadingGrid& g = vm.grid();
        const bool displaced = g.Pbase.size() == vm.points() && g.Nbase.size() == vm.points();
        const std::vector<ShadeVec>& normals = displaced ? g.Nbase : g.Ng;
        if (normals.size() == vm.points() && vm.varying(in.args[1])) {
            Ng.resize(active.size());
            const bool haveI = g.I.size() == vm.points();
            if (haveI) farSideI.assign(active.size(), ShadeVec(0.0f));
            for (size_t k = 0; k < active.size(); ++k) {
                ShadeVec ng = normalized(normals[active[k]]);
                if (haveI && glm::dot(ng, g.I[active[k]]) > 0) farSideI[k] = g.I[active[k]];
                Ng[k] = glm::dot(ng, N[k]) < 0 ? -ng : ng;
            }
            req.geometricNormals = Ng.data();
            if (haveI) req.farSideI = farSideI.data();
            if (displaced) {
                base.resize(active.size());
                for (size_t k = 0; k < active.size(); ++k) base[k] = g.Pbase[active[k]];
                stepOffBorders(g, g.Pbase, active, base);
                req.basePositions = base.data();
            }
        }
        rays->indirectDiffuse(P.data(), N.data(), active.size(), req, out.data());
    }
    for (size_t k = 0; k < active.size(); ++k) setVec(vm, in.dst, active[k], out[k]);
}

// photonmap(file, P, N [, "estimator", n, "maxdist", d, "filter", "cone"]) and caustic(P, N)
// (PRMan): the irradiance a photon map estimates at P from its nearest photons (book
// §4.3.3.2), in diffuse()'s units. caustic() reads the map the surface's Attribute "photon"
// "causticmap" names (none: black, since the scene asked for no caustics); "estimator"
// defaults to Attribute "photon" "estimator" (else 100).
void photonLookup(Vm& vm, const Instr& in, const std::string& file, int pointArg, int normalArg,
                  size_t firstPair) {
    const RayServices* rays = vm.services() ? vm.services()->rays() : nullptr;
    std::vector<size_t> active = activePoints(vm, in.dst);
    std::vector<ShadeVec> out(active.size(), ShadeVec(0.0f));
    if (rays && !file.empty() && !active.empty()) {
        PhotonLookup req;
        ShaderValue estimator;
        if (vm.services()->attribute("photon:estimator", estimator) && !estimator.floats.empty())
            req.count = std::max(1, int(estimator.floats[0]));
        for (size_t k = firstPair; k + 1 < in.args.size(); k += 2) {
            const std::string& name = vm.str(in.args[k]);
            const int value = in.args[k + 1];
            const Type type = vm.program().regs[size_t(value)].type;
            if (name == "estimator" && type == Type::Float)
                req.count = std::max(1, int(at(vm, value, 0)));
            else if (name == "maxdist" && type == Type::Float)
                req.maxDistance = at(vm, value, 0);
            else if (name == "filter" && type == Type::String) {
                const std::string& f = vm.str(value);
                req.filter = f == "cone" ? 1 : f == "epanechnikov" ? 2 : 0;
                if (f != "cone" && f != "epanechnikov" && f != "box")
                    warnOnce(
                        "photonfilter", in.loc,
                        "photon map filter \"" + f + "\": box, cone or epanechnikov; using box");
            }
        }
        std::vector<ShadeVec> P = activeTriples(vm, in.args[size_t(pointArg)], active);
        std::vector<ShadeVec> N = normalArg >= 0
                                      ? activeTriples(vm, in.args[size_t(normalArg)], active)
                                      : std::vector<ShadeVec>();
        if (normalArg < 0) {
            N.resize(active.size());
            for (size_t k = 0; k < active.size(); ++k) N[k] = vm.grid().N[active[k]];
        }
        for (ShadeVec& n : N) n = normalized(n);
        if (!rays->photonIrradiance(file, P.data(), N.data(), active.size(), req, out.data()))
            std::fill(out.begin(), out.end(), ShadeVec(0.0f));
    }
    for (size_t k = 0; k < active.size(); ++k) setVec(vm, in.dst, active[k], out[k]);
}

void opPhotonmap(Vm& vm, const Instr& in) {
    const bool withNormal =
        in.args.size() >= 3 && components(vm.program().regs[size_t(in.args[2])].type) == 3;
    photonLookup(vm, in, vm.str(in.args[0]), 1, withNormal ? 2 : -1, withNormal ? 3 : 2);
}

void opCaustic(Vm& vm, const Instr& in) {
    ShaderValue map;
    std::string file;
    if (vm.services() && vm.services()->attribute("photon:causticmap", map) && !map.strings.empty())
        file = map.strings[0];
    photonLookup(vm, in, file, 0, 1, 2);
}

// irradiancecache("query", P, N, E, dir): 1 where the cache answers, with the interpolated
// irradiance in E (a color) and its dominant direction in dir (a vector); 0 elsewhere (E and
// dir untouched there).
void opIrradiancecache(Vm& vm, const Instr& in) {
    const RayServices* rays = vm.services() ? vm.services()->rays() : nullptr;
    std::vector<size_t> active = activePoints(vm, in.dst);
    const int Ereg = in.args[3], Dreg = in.args[4];
    const auto& regs = vm.program().regs;
    const bool ok = vm.str(in.args[0]) == "query" && components(regs[size_t(Ereg)].type) == 3 &&
                    components(regs[size_t(Dreg)].type) == 3 && vm.varying(Ereg) && vm.varying(Dreg);
    std::vector<ShadeVec> E(active.size()), dir(active.size());
    std::vector<uint8_t> found(active.size(), 0);
    if (rays && ok && !active.empty()) {
        std::vector<ShadeVec> P = activeTriples(vm, in.args[1], active),
                              N = activeTriples(vm, in.args[2], active);
        rays->queryIrradiance(P.data(), N.data(), active.size(), E.data(), dir.data(), found.data());
    }
    for (size_t k = 0; k < active.size(); ++k) {
        at(vm, in.dst, active[k]) = found[k] ? 1.0f : 0.0f;
        if (!found[k]) continue;
        setVec(vm, Ereg, active[k], E[k]);
        setVec(vm, Dreg, active[k], dir[k]);
    }
}

// trace(P, R): the colour seen along the ray.
void opTrace(Vm& vm, const Instr& in) {
    const RayServices* rays = vm.services() ? vm.services()->rays() : nullptr;
    std::vector<size_t> active = activePoints(vm, in.dst);
    std::vector<ShadeVec> out(active.size(), ShadeVec(0.0f));
    if (rays) {
        std::vector<float> dist(active.size());
        std::vector<ShadeVec> P = activeTriples(vm, in.args[0], active),
                              R = activeTriples(vm, in.args[1], active);
        // The grid's geometric normals say which side each ray leaves into.
        std::vector<ShadeVec> Ng;
        const ShadingGrid& g = vm.grid();
        if (g.Ng.size() >= vm.points())
            for (size_t i : active) Ng.push_back(g.Ng[i]);
        rays->trace(P.data(), R.data(), active.size(), out.data(), dist.data(), true,
                    Ng.empty() ? nullptr : Ng.data());
    }
    for (size_t k = 0; k < active.size(); ++k) setVec(vm, in.dst, active[k], out[k]);
}

template <int kValue>
void opConstant(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) {
        for (int c = 0; c < in.comps; ++c) at(vm, in.dst, i, c) = float(kValue);
    });
}

}  // namespace

void addLightingBuiltins(std::vector<Builtin>& out) {
    using A = Arg;
    out.push_back({"ambient", A::Color, {}, opAmbient, true});
    out.push_back({"diffuse", A::Color, {A::Point}, opDiffuse, true});
    out.push_back({"specular", A::Color, {A::Point, A::Point, A::Float}, opSpecular, true});
    out.push_back({"specularbrdf", A::Color, {A::Point, A::Point, A::Point, A::Float},
                   opSpecularbrdf});
    out.push_back({"phong", A::Color, {A::Point, A::Point, A::Float}, opPhong, true});
    out.push_back({"trace", A::Color, {A::Point, A::Point}, opTrace, true, true});
    out.push_back({"transmission", A::Color, {A::Point, A::Point}, opTransmission, true, true});
    // Pixie's name for the same question (its area light shaders: visibility(P, Ps)).
    out.push_back({"visibility", A::Color, {A::Point, A::Point}, opTransmission, true});
    out.push_back({"occlusion", A::Float, {A::Point, A::Point, A::Float}, opOcclusion, true,
                   true});
    out.push_back({"occlusion", A::Float, {A::String, A::Point, A::Point, A::Float},
                   opOcclusionMap, true, true});
    out.push_back(
        {"photonmap", A::Color, {A::String, A::Point, A::Point}, opPhotonmap, true, true});
    out.push_back({"photonmap", A::Color, {A::String, A::Point}, opPhotonmap, true, true});
    out.push_back({"caustic", A::Color, {A::Point, A::Point}, opCaustic, true, true});
    out.push_back({"indirectdiffuse", A::Color, {A::Point, A::Point, A::Float}, opIndirectdiffuse,
                   true, true});
    out.push_back({"irradiancecache", A::Float, {A::String, A::Point, A::Point, A::Output, A::Output},
                   opIrradiancecache, true});


}

const std::vector<Builtin>& builtins() {
    static const std::vector<Builtin> table = [] {
        std::vector<Builtin> t;
        addMathBuiltins(t);
        addGeometryBuiltins(t);
        addMoreGeometryBuiltins(t);
        addLightingBuiltins(t);
        addNoiseBuiltins(t);
        addSplineBuiltins(t);
        addMessageBuiltins(t);
        addTextureBuiltins(t);
        addStringBuiltins(t);
        return t;
    }();
    return table;
}

}  // namespace reyes::sl
