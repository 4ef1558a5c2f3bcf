// Message passing and renderer queries (RISpec 3.2 §15.7): attribute(), option() and
// rendererinfo() set their output variable and return 1 when the name is known (0 and the
// variable untouched otherwise). A value fits the variable when it has as many numbers as the
// variable's type and array size (or one string for a string).
#include <algorithm>
#include <atomic>
#include <cstdio>

#include "shading/shadeops.h"
#include "shading/vm.h"
#include "util/diagnostics.h"

namespace reyes::sl {

namespace {

bool store(Vm& vm, int reg, const ShaderValue& v) {
    const RegInfo& ri = vm.program().regs[size_t(reg)];
    if (ri.type == Type::String) {
        if (v.strings.empty()) return false;
        vm.str(reg) = v.strings[0];
        return true;
    }
    const size_t comps = size_t(components(ri.type));
    if (v.floats.size() != comps * size_t(ri.elements())) return false;
    const size_t n = ri.varying ? vm.points() : 1;
    for (int e = 0; e < ri.elements(); ++e) {
        float* d = vm.data(reg, e);
        for (size_t i = 0; i < n; ++i) {
            if (ri.varying && !vm.mask()[i]) continue;
            for (size_t c = 0; c < comps; ++c) d[i * comps + c] = v.floats[size_t(e) * comps + c];
        }
    }
    return true;
}

void answer(Vm& vm, const Instr& in, bool found, const ShaderValue& v) {
    float ok = found && store(vm, in.args[1], v) ? 1.0f : 0.0f;
    vm.forResult(in.dst, [&](size_t i) { at(vm, in.dst, i) = ok; });
}

void opAttribute(Vm& vm, const Instr& in) {
    ShaderValue v;
    bool found = vm.services() && vm.services()->attribute(vm.str(in.args[0]), v);
    answer(vm, in, found, v);
}

void opOption(Vm& vm, const Instr& in) {
    ShaderValue v;
    bool found = vm.services() && vm.services()->option(vm.str(in.args[0]), v);
    answer(vm, in, found, v);
}

void opRendererinfo(Vm& vm, const Instr& in) {
    const std::string& name = vm.str(in.args[0]);
    ShaderValue v;
    bool found = true;
    if (name == "renderer") v.strings = {"reyes"};
    else if (name == "version") v.floats = {0, 1, 0, 0};
    else if (name == "versionstring") v.strings = {"0.1.0"};
    else found = false;
    answer(vm, in, found, v);
}

// A named uniform value from a list of shader variables, as a ShaderValue.
bool fromVars(const std::vector<ShadingVar>& vars, const std::string& name, ShaderValue& v) {
    for (const ShadingVar& var : vars) {
        if (var.name != name) continue;
        v.floats.assign(var.values.begin(),
                        var.values.begin() + std::min<long>(long(var.values.size()), var.components));
        return true;
    }
    return false;
}

// lightsource("param", var): inside illuminance, the current light's parameter.
void opLightsource(Vm& vm, const Instr& in) {
    ShaderValue v;
    const LightSample* light = vm.currentLight();
    bool found = light && fromVars(light->params, vm.str(in.args[0]), v);
    answer(vm, in, found, v);
}

// surface("param", var): in a volume shader, an output of the surface shader of the grid,
// point by point when both vary.
void opSurface(Vm& vm, const Instr& in) {
    const ShadingVar* var = nullptr;
    for (const ShadingVar& o : vm.grid().outputs)
        if (o.name == vm.str(in.args[0])) var = &o;
    const int reg = in.args[1];
    const RegInfo& ri = vm.program().regs[size_t(reg)];
    if (var && !var->uniform && ri.varying && ri.type != Type::String &&
        var->components == components(ri.type) && var->values.size() >= vm.points() * size_t(var->components)) {
        const size_t comps = size_t(var->components);
        vm.forActive([&](size_t i) {
            for (size_t c = 0; c < comps; ++c) at(vm, reg, i, int(c)) = var->values[i * comps + c];
        });
        vm.forResult(in.dst, [&](size_t i) { at(vm, in.dst, i) = 1; });
        return;
    }
    ShaderValue v;
    bool found = fromVars(vm.grid().outputs, vm.str(in.args[0]), v);
    answer(vm, in, found, v);
}

// atmosphere("param", var), incident(...), opposite(...): a parameter of a volume shader
// around the surface being shaded (RISpec 3.2 §15.7).
template <VolumeRole kRole>
void opVolume(Vm& vm, const Instr& in) {
    ShaderValue v;
    const Shader* volume = vm.services() ? vm.services()->volume(kRole) : nullptr;
    bool found = volume && volume->parameter(vm.str(in.args[0]), v);
    answer(vm, in, found, v);
}

// How many trace() calls deep this grid is: 0 for what the camera sees.
int rayDepth(const Vm& vm) {
    const RayServices* rays = vm.services() ? vm.services()->rays() : nullptr;
    return rays ? rays->depth() : 0;
}

// rayinfo("name", var) (PRMan): what the ray being shaded is. Shadow rays run no shaders here
// (opacity is the Os attribute), so every shaded ray is a camera ray or a traced one.
void opRayinfo(Vm& vm, const Instr& in) {
    const std::string& name = vm.str(in.args[0]);
    const int depth = rayDepth(vm);
    ShaderValue v;
    bool found = true;
    if (name == "depth") v.floats = {float(depth)};
    else if (name == "type") v.strings = {depth > 0 ? "specular" : "camera"};
    else if (name == "shadow") v.floats = {0};
    else found = false;
    answer(vm, in, found, v);
}

// raylevel() and isshadowray() (BMRT): the same questions as calls.
void opRaylevel(Vm& vm, const Instr& in) {
    const float depth = float(rayDepth(vm));
    vm.forResult(in.dst, [&](size_t i) { at(vm, in.dst, i) = depth; });
}

void opIsshadowray(Vm& vm, const Instr& in) {
    vm.forResult(in.dst, [&](size_t i) { at(vm, in.dst, i) = 0; });
}

// bake3d(), texture3d() (PRMan point clouds) and bake() (Aqsis's 2D bake): no point clouds or
// bake files yet. A warning once; bake3d and texture3d return 0 (texture3d leaves its output
// variables as they are), so shaders that fall back when nothing was found still run.
void opNoPointClouds(Vm& vm, const Instr& in) {
    warnOnce("point clouds", in.loc,
             "point clouds and bake files are not supported yet; bake3d(), texture3d() and "
             "bake() do nothing");
    if (in.dst >= 0) vm.forResult(in.dst, [&](size_t i) { at(vm, in.dst, i) = 0; });
}

}  // namespace

void addMessageBuiltins(std::vector<Builtin>& out) {
    using A = Arg;
    out.push_back({"bake3d", A::Float, {A::String, A::String, A::Point, A::Point}, opNoPointClouds,
                   true, true});
    out.push_back({"texture3d", A::Float, {A::String, A::Point, A::Point}, opNoPointClouds, true,
                   true});
    out.push_back({"bake", A::Void, {A::String, A::Float, A::Float, A::Triple}, opNoPointClouds});
    out.push_back({"bake", A::Void, {A::String, A::Float, A::Float, A::Float}, opNoPointClouds});
    out.push_back({"rayinfo", A::Float, {A::String, A::Output}, opRayinfo});
    out.push_back({"raylevel", A::Float, {}, opRaylevel});
    out.push_back({"isshadowray", A::Float, {}, opIsshadowray});
    out.push_back({"attribute", A::Float, {A::String, A::Output}, opAttribute});
    out.push_back({"option", A::Float, {A::String, A::Output}, opOption});
    out.push_back({"rendererinfo", A::Float, {A::String, A::Output}, opRendererinfo});
    out.push_back({"lightsource", A::Float, {A::String, A::Output}, opLightsource});
    out.push_back({"surface", A::Float, {A::String, A::Output}, opSurface});
    // In a surface shader: the displacement shader's outputs (it ran first on the same grid).
    out.push_back({"displacement", A::Float, {A::String, A::Output}, opSurface});
    out.push_back({"atmosphere", A::Float, {A::String, A::Output}, opVolume<VolumeRole::Atmosphere>});
    out.push_back({"incident", A::Float, {A::String, A::Output}, opVolume<VolumeRole::Incident>});
    out.push_back({"opposite", A::Float, {A::String, A::Output}, opVolume<VolumeRole::Opposite>});
}

}  // namespace reyes::sl
