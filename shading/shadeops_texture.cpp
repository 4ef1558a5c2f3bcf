// Texture built-ins (RISpec 3.2 §15.5): texture(name [, s, t]) and environment(name, D), as float
// (the first channel) or colour, filtered over the footprint of each point on the grid (the
// derivatives of s and t, or of the direction, times du and dv), with the "blur", "width",
// "swidth" and "twidth" options. A texture that cannot be read is black (reported once).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>

#include "shading/shadeops.h"
#include "shading/texture.h"
#include "shading/vm.h"
#include "util/constants.h"
#include "util/diagnostics.h"

namespace reyes::sl {

namespace {

struct Options {
    TextureFilter filter = TextureFilter::Box;
    float blur = 0, swidth = 1, twidth = 1;
    int channel = 0;  // texture("map"[k]): the first channel read
    float fill = 0;   // what channels beyond the texture's own read as
};

Options readOptions(Vm& vm, const Instr& in, size_t first) {
    Options o;
    for (size_t k = first; k + 1 < in.args.size(); k += 2) {
        const std::string& name = vm.str(in.args[k]);
        if (vm.program().regs[size_t(in.args[k + 1])].type == Type::String) {
            const std::string& value = vm.str(in.args[k + 1]);
            if (name == "filter" && !textureFilterNamed(value, o.filter)) {
                warnOnce("texture filter", in.loc,
                         "texture filter \"" + value +
                             "\" unknown (box, gaussian, triangle, disk, radial-bspline); box");
            }
            continue;
        }
        float v = at(vm, in.args[k + 1], 0);
        if (name == "blur") o.blur = v;
        else if (name == "width") o.swidth = o.twidth = v;
        else if (name == "swidth") o.swidth = v;
        else if (name == "twidth") o.twidth = v;
        else if (name == "__channel") o.channel = std::clamp(int(v), 0, 3);
        else if (name == "fill") o.fill = v;
    }
    return o;
}

// The differences of f to the next grid point along u and v (zero off a grid).
void differences(ShadingGrid& g, const std::vector<float>& f, std::vector<float>& alongU,
                 std::vector<float>& alongV) {
    const size_t n = f.size();
    alongU.assign(n, 0.0f);
    alongV.assign(n, 0.0f);
    if (g.count() != n || n < 2) return;
    gridDerivatives(g, f, alongU, alongV);
    for (size_t i = 0; i < n; ++i) {
        alongU[i] *= g.du;
        alongV[i] *= g.dv;
    }
}

std::shared_ptr<const TextureImage> find(Vm& vm, const Instr& in) {
    TextureCache* cache = vm.services() ? vm.services()->textures() : nullptr;
    // No name: no texture, quietly (bumpy and paintedplastic default to "").
    if (!cache || vm.str(in.args[0]).empty()) return nullptr;
    std::string why;
    auto t = cache->get(vm.str(in.args[0]), &why);
    if (!t && !why.empty())
        runtimeWarning(in.loc, "texture \"" + vm.str(in.args[0]) + "\" " + why + "; black");
    return t;
}

// Values of a float register at every point, and their differences to the next point along u
// and along v (the footprint's edges).
void footprint(Vm& vm, int reg, std::vector<float>& v, std::vector<float>& alongU,
               std::vector<float>& alongV) {
    ShadingGrid& g = vm.grid();
    const size_t n = vm.points();
    v.resize(n);
    for (size_t i = 0; i < n; ++i) v[i] = at(vm, reg, vm.varying(reg) ? i : 0);
    differences(g, v, alongU, alongV);
}

void store(Vm& vm, const Instr& in, size_t i, const float rgba[4], const Options& o,
           const TextureImage* tex) {
    // A grey texture's one channel serves R, G and B; past its channels "fill" answers.
    const int have = !tex ? 4 : tex->channels == 1 ? 3 : tex->channels;
    for (int c = 0; c < in.comps; ++c) {
        int k = o.channel + c;
        at(vm, in.dst, i, c) = k < have ? rgba[std::min(3, k)] : o.fill;
    }
}

void lookupAll(Vm& vm, const Instr& in, const TextureImage* tex, const Options& o,
               const std::vector<TextureFootprint>& f) {
    vm.forResult(in.dst, [&](size_t i) {
        float rgba[4] = {0, 0, 0, 1};
        if (tex) {
            // swidth and twidth scale the footprint along s and t.
            TextureFootprint g = f[i];
            g.ds1 *= o.swidth;
            g.ds2 *= o.swidth;
            g.dt1 *= o.twidth;
            g.dt2 *= o.twidth;
            tex->filter(g, o.filter, o.blur, rgba);
        }
        store(vm, in, i, rgba, o, tex);
    });
}

// texture(name [, s, t] | [, s1, t1, s2, t2, s3, t3, s4, t4] [, options]).
void opTexture(Vm& vm, const Instr& in) {
    auto tex = find(vm, in);
    const auto& regs = vm.program().regs;
    auto isFloat = [&](size_t k) {
        return k < in.args.size() && regs[size_t(in.args[k])].type == Type::Float;
    };
    int coords = 0;  // s, t given: 2; a quadrilateral: 8
    if (isFloat(1) && isFloat(2)) {
        coords = 2;
        bool eight = true;
        for (size_t k = 3; k <= 8; ++k) eight = eight && isFloat(k);
        if (eight) coords = 8;
    }
    Options o = readOptions(vm, in, size_t(1 + coords));
    const size_t n = vm.points();
    std::vector<TextureFootprint> f(n);
    if (coords == 8) {
        // The four corners in a patch's order, (0,0) (1,0) (0,1) (1,1): the centre, and
        // the mean edges along each direction.
        std::vector<float> c[8];
        for (int k = 0; k < 8; ++k) {
            c[k].resize(n);
            const int r = in.args[size_t(1 + k)];
            for (size_t i = 0; i < n; ++i) c[k][i] = at(vm, r, vm.varying(r) ? i : 0);
        }
        for (size_t i = 0; i < n; ++i) {
            f[i].s = (c[0][i] + c[2][i] + c[4][i] + c[6][i]) / 4;
            f[i].t = (c[1][i] + c[3][i] + c[5][i] + c[7][i]) / 4;
            f[i].ds1 = (c[2][i] - c[0][i] + c[6][i] - c[4][i]) / 2;
            f[i].dt1 = (c[3][i] - c[1][i] + c[7][i] - c[5][i]) / 2;
            f[i].ds2 = (c[4][i] - c[0][i] + c[6][i] - c[2][i]) / 2;
            f[i].dt2 = (c[5][i] - c[1][i] + c[7][i] - c[3][i]) / 2;
        }
    } else {
        std::vector<float> s, t, su, sv, tu, tv;
        if (coords == 2) {
            footprint(vm, in.args[1], s, su, sv);
            footprint(vm, in.args[2], t, tu, tv);
        } else {
            // texture("name"): the surface's own s and t.
            ShadingGrid& g = vm.grid();
            s = g.s;
            t = g.t;
            s.resize(n, 0.0f);
            t.resize(n, 0.0f);
            differences(g, s, su, sv);
            differences(g, t, tu, tv);
        }
        for (size_t i = 0; i < n; ++i) f[i] = {s[i], t[i], su[i], tu[i], sv[i], tv[i]};
    }
    lookupAll(vm, in, tex.get(), o, f);
}

// environment(name, D): a lat-long map, +y up, s around from -z, t from the top.
void opEnvironment(Vm& vm, const Instr& in) {
    auto tex = find(vm, in);
    Options o = readOptions(vm, in, 2);
    const size_t n = vm.points();
    std::vector<float> s(n), t(n);
    for (size_t i = 0; i < n; ++i) {
        ShadeVec d = normalized(vec(vm, in.args[1], vm.varying(in.args[1]) ? i : 0));
        s[i] = 0.5f + std::atan2(d.x, -d.z) / (2 * kPi);
        t[i] = std::acos(std::clamp(d.y, -1.0f, 1.0f)) / kPi;
    }
    std::vector<float> su, sv, tu, tv;
    ShadingGrid& g = vm.grid();
    differences(g, s, su, sv);
    differences(g, t, tu, tv);
    std::vector<TextureFootprint> f(n);
    // Across the seam s jumps by 1: the short way round.
    auto shortWay = [](float d) { return d - std::round(d); };
    for (size_t i = 0; i < n; ++i) f[i] = {s[i], t[i], shortWay(su[i]), tu[i], shortWay(sv[i]), tv[i]};
    lookupAll(vm, in, tex.get(), o, f);
}

// shadow("raytrace", P): a shadow ray from P to the light: inside illuminate() to its
// position (Ps - L), inside solar() along -L without end, elsewhere to the origin of the
// light's shader space. 1 where blocked.
void shadowRaytraced(Vm& vm, const Instr& in) {
    const RayServices* rays = vm.services() ? vm.services()->rays() : nullptr;
    std::vector<size_t> active;
    vm.forResult(in.dst, [&](size_t i) { active.push_back(i); });
    std::vector<ShadeVec> through(active.size(), ShadeVec(1.0f));
    if (rays && !active.empty()) {
        const int kind = vm.lightKind();
        const auto& globals = vm.program().globals;
        auto Lit = globals.find("L"), Psit = globals.find("Ps");
        const int L = Lit != globals.end() ? Lit->second : -1;
        const int Ps = Psit != globals.end() ? Psit->second : -1;
        const int Parg = in.args[1];
        std::vector<ShadeVec> from(active.size()), to(active.size());
        ShadeVec origin = ShadeVec(vm.shaderToCurrent * glm::vec4(0, 0, 0, 1));
        for (size_t k = 0; k < active.size(); ++k) {
            size_t i = active[k];
            from[k] = vec(vm, Parg, vm.varying(Parg) ? i : 0);
            ShadeVec l = L >= 0 ? vec(vm, L, vm.varying(L) ? i : 0) : ShadeVec(0.0f);
            if (kind == 2) to[k] = -l;
            else if (kind == 1 && Ps >= 0) to[k] = vec(vm, Ps, vm.varying(Ps) ? i : 0) - l;
            else to[k] = origin;
        }
        // From a concave crease the face beside passes through a border point: it would
        // block the ray at its origin (the dashed dark line along a box's edges).
        stepOffBorders(vm.grid(), vm.grid().P, active, from);
        if (kind == 2)
            rays->transmissionToward(from.data(), to.data(), active.size(), through.data());
        else
            rays->transmission(from.data(), to.data(), active.size(), through.data());
    }
    for (size_t k = 0; k < active.size(); ++k) {
        float blocked = 1.0f - (through[k].x + through[k].y + through[k].z) / 3.0f;
        for (int c = 0; c < in.comps; ++c) at(vm, in.dst, active[k], c) = blocked;
    }
}

// shadow(name, P [, "samples", n, "bias", b, "width", w, "blur", b]): the fraction of the
// shadow map's percentage-closer samples around P that see something nearer the light.
void opShadow(Vm& vm, const Instr& in) {
    if (vm.str(in.args[0]) == "raytrace") {
        shadowRaytraced(vm, in);
        return;
    }
    TextureCache* cache = vm.services() ? vm.services()->textures() : nullptr;
    std::string why;
    auto map = cache ? cache->shadow(vm.str(in.args[0]), &why) : nullptr;
    if (!map && cache && !why.empty())
        runtimeWarning(in.loc, "shadow map \"" + vm.str(in.args[0]) + "\" " + why + "; unshadowed");
    int samples = 16;
    float bias = 0.01f, width = 1, blur = 0;
    for (size_t k = 2; k + 1 < in.args.size(); k += 2) {
        const std::string& name = vm.str(in.args[k]);
        float v = at(vm, in.args[k + 1], 0);
        if (name == "samples") samples = int(v);
        else if (name == "bias") bias = v;
        else if (name == "width") width = v;
        else if (name == "blur") blur = v;
    }
    glm::mat4 toWorld(1.0f);
    if (map && !vm.services()->transformMatrix("current", "world", toWorld)) map = nullptr;
    vm.forResult(in.dst, [&](size_t i) {
        float occluded = 0;
        if (map) {
            ShadeVec p = vec(vm, in.args[1], vm.varying(in.args[1]) ? i : 0);
            glm::vec4 w = toWorld * glm::vec4(p, 1.0f);
            float world[3] = {w.x, w.y, w.z};
            // The footprint: `width` texels of the map, widened by blur (a fraction of it).
            float footprint = width / float(std::max(map->width, map->height)) + blur;
            occluded = map->occlusion(world, footprint, samples, bias);
        }
        for (int c = 0; c < in.comps; ++c) at(vm, in.dst, i, c) = occluded;
    });
}

// textureinfo(name, "resolution" | "type" | "channels" | "viewingmatrix" | "projectionmatrix",
// output var): 1 when the texture exists and the value fits the variable.
void opTextureinfo(Vm& vm, const Instr& in) {
    TextureCache* cache = vm.services() ? vm.services()->textures() : nullptr;
    const std::string& name = vm.str(in.args[0]);
    const std::string& what = vm.str(in.args[1]);
    const int reg = in.args[2];
    const RegInfo& ri = vm.program().regs[size_t(reg)];
    std::vector<float> floats;
    std::string text;
    bool known = false;
    if (cache) {
        if (auto shadow = cache->shadow(name)) {
            known = true;
            if (what == "resolution") floats = {float(shadow->width), float(shadow->height)};
            else if (what == "type") text = "shadow";
            else if (what == "channels") floats = {1};
            else if (what == "viewingmatrix") floats.assign(shadow->worldToCamera, shadow->worldToCamera + 16);
            else if (what == "projectionmatrix") floats.assign(shadow->worldToNDC, shadow->worldToNDC + 16);
            else known = false;
        } else if (auto tex = cache->get(name)) {
            known = !tex->levels.empty();
            if (!known) {
            } else if (what == "resolution") {
                floats = {float(tex->levels[0].width), float(tex->levels[0].height)};
            } else if (what == "type") {
                text = "texture";
            } else if (what == "channels") {
                floats = {float(tex->channels)};
            } else {
                known = false;
            }
        }
    }
    bool ok = false;
    if (known && ri.type == Type::String && !text.empty()) {
        vm.str(reg) = text;
        ok = true;
    } else if (known && ri.type != Type::String && !floats.empty() &&
               floats.size() == size_t(components(ri.type)) * size_t(ri.elements())) {
        const size_t comps = size_t(components(ri.type));
        for (int e = 0; e < ri.elements(); ++e)
            for (size_t i = 0; i < (ri.varying ? vm.points() : 1); ++i)
                for (size_t c = 0; c < comps; ++c)
                    vm.data(reg, e)[i * comps + c] = floats[size_t(e) * comps + c];
        ok = true;
    }
    vm.forResult(in.dst, [&](size_t i) { at(vm, in.dst, i) = ok ? 1.0f : 0.0f; });
}

}  // namespace

void addTextureBuiltins(std::vector<Builtin>& out) {
    out.push_back({"textureinfo", Arg::Float, {Arg::String, Arg::String, Arg::Output}, opTextureinfo});
    out.push_back({"shadow", Arg::Float, {Arg::String, Arg::Point}, opShadow, true, true});
    out.push_back({"shadow", Arg::Color, {Arg::String, Arg::Point}, opShadow, true, true});
    using A = Arg;
    for (Arg result : {A::Color, A::Float}) {
        out.push_back({"texture", result, {A::String}, opTexture, true, true});
        out.push_back({"texture", result, {A::String, A::Float, A::Float}, opTexture, true, true});
        out.push_back({"texture", result,
                       {A::String, A::Float, A::Float, A::Float, A::Float, A::Float, A::Float,
                        A::Float, A::Float},
                       opTexture, true, true});
        out.push_back({"environment", result, {A::String, A::Point}, opEnvironment, true, true});
    }
}

}  // namespace reyes::sl
