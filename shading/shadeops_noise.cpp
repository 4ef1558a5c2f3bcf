// Noise built-ins (RISpec 3.2 §15.1): noise (gradient noise in 1 to 4 dimensions, values in
// [0, 1] around 0.5), pnoise (the same, periodic), cellnoise (one random value per integer
// cell, in [0, 1)). Triple results draw each component from its own noise. Deterministic: a
// hash of the lattice point, no tables that depend on the run.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "shading/shadeops.h"
#include "shading/vm.h"
#include "util/hash.h"

namespace reyes::sl {

namespace {

uint32_t hash(const int* c, int dims, uint32_t seed) {
    uint32_t h = seed * 0x9e3779b9u + 0x7f4a7c15u;
    for (int k = 0; k < dims; ++k) {
        h ^= uint32_t(c[k]) * 0x85ebca6bu;
        h = (h << 13) | (h >> 19);
        h = h * 5 + 0xe6546b64u;
    }
    return hash32(h);
}

float fade(float t) { return t * t * t * (t * (t * 6 - 15) + 10); }

// Gradient noise in [-1, 1]: at each lattice corner a pseudo-random gradient (components in
// [-1, 1] from the corner's hash), blended with the quintic fade. `period` (when given) wraps
// the lattice so that the noise repeats.
float gradientNoise(const float* x, int dims, const int* period, uint32_t seed) {
    int i0[4];
    float f[4], u[4];
    for (int k = 0; k < dims; ++k) {
        float fl = std::floor(x[k]);
        i0[k] = int(fl);
        f[k] = x[k] - fl;
        u[k] = fade(f[k]);
    }
    float sum = 0;
    for (int corner = 0; corner < (1 << dims); ++corner) {
        int c[4];
        float w = 1, dot = 0;
        uint32_t h0;
        for (int k = 0; k < dims; ++k) {
            int bit = (corner >> k) & 1;
            c[k] = i0[k] + bit;
            if (period && period[k] > 0) c[k] = ((c[k] % period[k]) + period[k]) % period[k];
            w *= bit ? u[k] : 1 - u[k];
        }
        h0 = hash(c, dims, seed);
        for (int k = 0; k < dims; ++k) {
            int bit = (corner >> k) & 1;
            uint32_t hk = h0 * (2u * uint32_t(k) + 1u) + uint32_t(k) * 0x632be5abu;
            hk ^= hk >> 15;
            float g = float(hk >> 8) * (2.0f / 16777216.0f) - 1.0f;
            dot += g * (f[k] - float(bit));
        }
        sum += w * dot;
    }
    // The extremes of a sum of d gradient terms grow about as sqrt(d) / 2.
    const float scale[5] = {1, 2.0f, 1.6f, 1.35f, 1.2f};
    return std::clamp(sum * scale[dims], -1.0f, 1.0f);
}

// The noise domain of a call: 1 to 4 floats from its arguments (float; float, float; point;
// point, float), and for pnoise the periods that follow.
struct Domain {
    int dims = 0;
    int regs[2] = {-1, -1};
    int periodRegs[2] = {-1, -1};
};

Domain domainOf(Vm& vm, const Instr& in, bool periodic) {
    Domain d;
    size_t nargs = in.args.size();
    size_t domainArgs = periodic ? nargs / 2 : nargs;
    for (size_t k = 0; k < domainArgs && k < 2; ++k) {
        d.regs[k] = in.args[k];
        d.dims += components(vm.program().regs[size_t(in.args[k])].type);
        if (periodic) d.periodRegs[k] = in.args[domainArgs + k];
    }
    return d;
}

void gather(Vm& vm, const Domain& d, size_t i, float* x, int* period) {
    int k = 0;
    for (int a = 0; a < 2; ++a) {
        if (d.regs[a] < 0) continue;
        int comps = components(vm.program().regs[size_t(d.regs[a])].type);
        size_t pi = vm.varying(d.regs[a]) ? i : 0;
        for (int c = 0; c < comps; ++c, ++k) {
            x[k] = at(vm, d.regs[a], pi, c);
            if (period) {
                int pr = d.periodRegs[a];
                period[k] = pr >= 0 ? int(std::lround(at(vm, pr, vm.varying(pr) ? i : 0, c))) : 0;
            }
        }
    }
}

template <bool kPeriodic>
void opNoise(Vm& vm, const Instr& in) {
    Domain d = domainOf(vm, in, kPeriodic);
    vm.forResult(in.dst, [&](size_t i) {
        float x[4];
        int period[4] = {0, 0, 0, 0};
        gather(vm, d, i, x, kPeriodic ? period : nullptr);
        for (int c = 0; c < in.comps; ++c)
            at(vm, in.dst, i, c) =
                0.5f + 0.5f * gradientNoise(x, d.dims, kPeriodic ? period : nullptr, uint32_t(c));
    });
}

void opCellnoise(Vm& vm, const Instr& in) {
    Domain d = domainOf(vm, in, false);
    vm.forResult(in.dst, [&](size_t i) {
        float x[4];
        gather(vm, d, i, x, nullptr);
        int cell[4];
        for (int k = 0; k < d.dims; ++k) cell[k] = int(std::floor(x[k]));
        for (int c = 0; c < in.comps; ++c)
            at(vm, in.dst, i, c) =
                float(hash(cell, d.dims, 0x51ed27u + uint32_t(c)) >> 8) * (1.0f / 16777216.0f);
    });
}

}  // namespace

void addNoiseBuiltins(std::vector<Builtin>& out) {
    using A = Arg;
    const std::vector<std::vector<Arg>> domains = {
        {A::Float}, {A::Float, A::Float}, {A::Point}, {A::Point, A::Float}};
    for (Arg result : {A::Float, A::Color, A::Point}) {
        for (const auto& dom : domains) {
            out.push_back({"noise", result, dom, opNoise<false>, false});
            out.push_back({"cellnoise", result, dom, opCellnoise, false});
            std::vector<Arg> periodic = dom;
            periodic.insert(periodic.end(), dom.begin(), dom.end());
            out.push_back({"pnoise", result, periodic, opNoise<true>, false});
        }
    }
}

}  // namespace reyes::sl
