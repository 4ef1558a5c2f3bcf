// Message passing and renderer queries (RISpec 3.2 §15.7): attribute(), option() and
// rendererinfo() set their output variable and return 1 when the name is known (0 and the
// variable untouched otherwise). A value fits the variable when it has as many numbers as the
// variable's type and array size (or one string for a string).
#include <algorithm>

#include "shading/shadeops.h"
#include "shading/vm.h"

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

}  // namespace

void addMessageBuiltins(std::vector<Builtin>& out) {
    using A = Arg;
    out.push_back({"attribute", A::Float, {A::String, A::Output}, opAttribute});
    out.push_back({"option", A::Float, {A::String, A::Output}, opOption});
    out.push_back({"rendererinfo", A::Float, {A::String, A::Output}, opRendererinfo});
}

}  // namespace reyes::sl
