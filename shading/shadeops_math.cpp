// Mathematical built-ins (RISpec 3.2 §15.1): each over the active points of a grid.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "shading/shadeops.h"
#include "shading/shading.h"
#include "shading/vm.h"
#include "util/constants.h"
#include "util/hash.h"

namespace reyes::sl {

namespace {

// Component-wise functions of one, two or three arguments: the result register decides how
// many components; float arguments (t of mix, edges of step) are read as one component.
template <class F>
void map1(Vm& vm, const Instr& in, F f) {
    const int a = in.args[0];
    const int ca = components(vm.program().regs[size_t(a)].type);
    // Pointers and strides hoisted out of the loop (a register does not move while it runs).
    float* d = vm.data(in.dst);
    const float* x = vm.data(a);
    const size_t sd = vm.stride(in.dst), sa = vm.stride(a), comps = size_t(in.comps);
    const size_t step = ca > 1 ? 1 : 0;
    vm.forResult(in.dst, [&](size_t i) {
        for (size_t c = 0; c < comps; ++c) d[i * sd + c] = f(x[i * sa + c * step]);
    });
}

template <class F>
void mapN(Vm& vm, const Instr& in, F f) {
    int regs[3] = {-1, -1, -1}, comps[3] = {1, 1, 1};
    for (size_t k = 0; k < in.args.size() && k < 3; ++k) {
        regs[k] = in.args[k];
        comps[k] = components(vm.program().regs[size_t(regs[k])].type);
    }
    static const float kZero[16] = {};
    const float* from[3];
    size_t strides[3], steps[3];
    for (int k = 0; k < 3; ++k) {
        from[k] = regs[k] >= 0 ? vm.data(regs[k]) : kZero;
        strides[k] = regs[k] >= 0 ? vm.stride(regs[k]) : 0;
        steps[k] = comps[k] > 1 ? 1 : 0;
    }
    float* d = vm.data(in.dst);
    const size_t sd = vm.stride(in.dst), n = size_t(in.comps);
    vm.forResult(in.dst, [&](size_t i) {
        for (size_t c = 0; c < n; ++c)
            d[i * sd + c] =
                f(from[0][i * strides[0] + c * steps[0]], from[1][i * strides[1] + c * steps[1]],
                  from[2][i * strides[2] + c * steps[2]]);
    });
}

#define UNARY(NAME, EXPR)                                             \
    void NAME(Vm& vm, const Instr& in) {                              \
        map1(vm, in, [](float x) { return float(EXPR); });            \
    }
UNARY(opSin, std::sin(x))
UNARY(opCos, std::cos(x))
UNARY(opTan, std::tan(x))
UNARY(opAsin, std::asin(std::clamp(x, -1.0f, 1.0f)))
UNARY(opAcos, std::acos(std::clamp(x, -1.0f, 1.0f)))
UNARY(opAtan, std::atan(x))
// Below -104 expf underflows to 0 anyway, through glibc's slow errno path (a tenth of a
// volume march's time): the same 0 without it.
UNARY(opExp, x < -104.0f ? 0.0f : std::exp(x))
UNARY(opLog, x > 0 ? std::log(x) : -HUGE_VALF)
UNARY(opSqrt, x > 0 ? std::sqrt(x) : 0.0f)
UNARY(opInverseSqrt, x > 0 ? 1.0f / std::sqrt(x) : 0.0f)
UNARY(opAbs, std::fabs(x))
UNARY(opSign, x > 0 ? 1.0f : x < 0 ? -1.0f : 0.0f)
UNARY(opFloor, std::floor(x))
UNARY(opCeil, std::ceil(x))
UNARY(opRound, std::round(x))
UNARY(opRadians, x * (kPi / 180.0f))
UNARY(opDegrees, x * (180.0f / kPi))
#undef UNARY

#define NARY(NAME, EXPR)                                                            \
    void NAME(Vm& vm, const Instr& in) {                                            \
        mapN(vm, in, [](float a, float b, float c) {                                \
            (void)a;                                                                \
            (void)b;                                                                \
            (void)c;                                                                \
            return float(EXPR);                                                     \
        });                                                                         \
    }
NARY(opAtan2, std::atan2(a, b))
NARY(opPow, std::pow(a, b))
NARY(opLogBase, a > 0 && b > 0 && b != 1 ? std::log(a) / std::log(b) : 0.0f)
// mod: RISpec's a - b floor(a / b), always of the sign of b.
NARY(opMod, b != 0 ? a - b * std::floor(a / b) : 0.0f)
NARY(opMin, std::min(a, b))
NARY(opMax, std::max(a, b))
// clamp as RISpec words it (min when a < min, else max when a > max), not min(max()): the two
// differ when min > max, and the Advanced RenderMan book's smoke march ends only this way.
NARY(opClamp, a < b ? b : (a > c ? c : a))
NARY(opMix, a * (1 - c) + b * c)
NARY(opStep, b < a ? 0.0f : 1.0f)
#undef NARY

// filterstep(edge, s1 [, s2] [, "width", w]) (RISpec 3.2 §15.1): step(edge, s) box-filtered
// over [s1, s2], or over s1's own footprint on the grid (its change across a micropolygon in u
// and in v) times "width".
void opFilterstep(Vm& vm, const Instr& in) {
    const int edge = in.args[0], s1 = in.args[1];
    const bool range = in.args.size() >= 3 && vm.program().regs[size_t(in.args[2])].type ==
                                                  Type::Float && (in.args.size() % 2 == 1);
    float widthScale = 1;
    for (size_t k = range ? 3 : 2; k + 1 < in.args.size(); k += 2)
        if (vm.str(in.args[k]) == "width") widthScale = at(vm, in.args[k + 1], 0);
    std::vector<float> lo(vm.points()), hi(vm.points());
    ShadingGrid& g = vm.grid();
    std::vector<float> values(vm.points());
    for (size_t i = 0; i < vm.points(); ++i) values[i] = at(vm, s1, vm.varying(s1) ? i : 0);
    std::vector<float> du, dv;
    const bool grid = !range && g.count() == vm.points() && vm.points() > 1;
    if (grid) gridDerivatives(g, values, du, dv);
    for (size_t i = 0; i < vm.points(); ++i) {
        if (range) {
            lo[i] = values[i];
            hi[i] = at(vm, in.args[2], vm.varying(in.args[2]) ? i : 0);
        } else {
            float w = grid ? (std::fabs(du[i] * g.du) + std::fabs(dv[i] * g.dv)) * widthScale : 0.0f;
            lo[i] = values[i] - 0.5f * w;
            hi[i] = values[i] + 0.5f * w;
        }
    }
    vm.forResult(in.dst, [&](size_t i) {
        float e = at(vm, edge, vm.varying(edge) ? i : 0);
        float a = std::min(lo[i], hi[i]), b = std::max(lo[i], hi[i]);
        at(vm, in.dst, i) = b > a ? std::clamp((b - e) / (b - a), 0.0f, 1.0f) : (a < e ? 0.0f : 1.0f);
    });
}

// smoothstep(min, max, x): 0 below min, 1 above max, the Hermite cubic between.
void opSmoothstep(Vm& vm, const Instr& in) {
    mapN(vm, in, [](float lo, float hi, float x) {
        if (x < lo) return 0.0f;
        if (x >= hi) return 1.0f;
        float t = (x - lo) / (hi - lo);
        return t * t * (3 - 2 * t);
    });
}

// random(): uniform in [0, 1), a hash of where the point is, which call this is in the run and
// the component, so that images do not depend on thread or bucket order.
void opRandom(Vm& vm, const Instr& in) {
    uint32_t salt = (++vm.randomCalls) * 0x9e3779b9u;
    const std::vector<ShadeVec>& P = vm.grid().P;
    vm.forResult(in.dst, [&](size_t i) {
        uint32_t h = salt;
        if (i < P.size()) {
            uint32_t bits[3];
            std::memcpy(bits, &P[i], sizeof bits);
            h ^= bits[0] * 0x85ebca6bu ^ bits[1] * 0xc2b2ae35u ^ bits[2] * 0x27d4eb2fu;
        }
        h ^= uint32_t(i) * 0x165667b1u;
        for (int c = 0; c < in.comps; ++c) {
            const uint32_t k = hash32(h + uint32_t(c) * 0x9e3779b9u);
            at(vm, in.dst, i, c) = unitFloat(k);
        }
    });
}

}  // namespace

void addMathBuiltins(std::vector<Builtin>& out) {
    using A = Arg;
    auto both1 = [&](const char* name, ShadeOp op) {
        out.push_back({name, A::Float, {A::Float}, op});
        out.push_back({name, A::Triple, {A::Triple}, op});
    };
    for (auto [name, op] : std::initializer_list<std::pair<const char*, ShadeOp>>{
             {"sin", opSin}, {"cos", opCos}, {"tan", opTan}, {"asin", opAsin}, {"acos", opAcos},
             {"radians", opRadians}, {"degrees", opDegrees}})
        out.push_back({name, A::Float, {A::Float}, op});
    // Component by component on colours and points too, as PRMan's and 3Delight's compilers
    // take them (Ci = pow(gain * Ci, 1 / gamma) in exposure imagers).
    both1("exp", opExp);
    both1("sqrt", opSqrt);
    both1("inversesqrt", opInverseSqrt);
    out.push_back({"atan", A::Float, {A::Float}, opAtan});
    out.push_back({"atan", A::Float, {A::Float, A::Float}, opAtan2});
    out.push_back({"log", A::Float, {A::Float}, opLog});
    out.push_back({"log", A::Float, {A::Float, A::Float}, opLogBase});
    out.push_back({"pow", A::Float, {A::Float, A::Float}, opPow});
    out.push_back({"pow", A::Triple, {A::Triple, A::Float}, opPow});
    out.push_back({"pow", A::Triple, {A::Triple, A::Triple}, opPow});
    both1("abs", opAbs);
    both1("sign", opSign);
    both1("floor", opFloor);
    both1("ceil", opCeil);
    both1("round", opRound);
    out.push_back({"mod", A::Float, {A::Float, A::Float}, opMod});
    out.push_back({"mod", A::Triple, {A::Triple, A::Triple}, opMod});
    out.push_back({"min", A::Float, {A::Float, A::Float}, opMin});
    out.push_back({"min", A::Triple, {A::Triple, A::Triple}, opMin});
    out.push_back({"max", A::Float, {A::Float, A::Float}, opMax});
    out.push_back({"max", A::Triple, {A::Triple, A::Triple}, opMax});
    out.push_back({"clamp", A::Float, {A::Float, A::Float, A::Float}, opClamp});
    out.push_back({"clamp", A::Triple, {A::Triple, A::Triple, A::Triple}, opClamp});
    out.push_back({"mix", A::Float, {A::Float, A::Float, A::Float}, opMix});
    out.push_back({"mix", A::Triple, {A::Triple, A::Triple, A::Float}, opMix});
    out.push_back({"mix", A::Triple, {A::Triple, A::Triple, A::Triple}, opMix});
    out.push_back({"step", A::Float, {A::Float, A::Float}, opStep});
    out.push_back({"smoothstep", A::Float, {A::Float, A::Float, A::Float}, opSmoothstep});
    out.push_back({"filterstep", A::Float, {A::Float, A::Float}, opFilterstep, true, true});
    out.push_back({"filterstep", A::Float, {A::Float, A::Float, A::Float}, opFilterstep, true, true});
    out.push_back({"random", A::Float, {}, opRandom, true});
    out.push_back({"random", A::Color, {}, opRandom, true});
}

}  // namespace reyes::sl

namespace reyes::sl {

namespace {

// spline([basis,] x, v0, v1, ... vn) (RISpec 3.2 §15.1): the value at x in [0, 1] of the
// piecewise cubic with these control values in that basis ("catmull-rom" when not named;
// "bezier", "bspline"/"b-spline", "hermite", "power", "linear"), segments spread evenly over x.
struct SplineBasis {
    float m[4][4];
    int step;
};

bool basisNamed(const std::string& name, SplineBasis& b) {
    static const SplineBasis catmull{{{-0.5f, 1.5f, -1.5f, 0.5f},
                                      {1, -2.5f, 2, -0.5f},
                                      {-0.5f, 0, 0.5f, 0},
                                      {0, 1, 0, 0}},
                                     1};
    static const SplineBasis bezier{{{-1, 3, -3, 1}, {3, -6, 3, 0}, {-3, 3, 0, 0}, {1, 0, 0, 0}}, 3};
    static const SplineBasis bspline{{{-1.0f / 6, 3.0f / 6, -3.0f / 6, 1.0f / 6},
                                      {3.0f / 6, -1, 3.0f / 6, 0},
                                      {-3.0f / 6, 0, 3.0f / 6, 0},
                                      {1.0f / 6, 4.0f / 6, 1.0f / 6, 0}},
                                     1};
    static const SplineBasis hermite{{{2, 1, -2, 1}, {-3, -2, 3, -1}, {0, 1, 0, 0}, {1, 0, 0, 0}}, 2};
    static const SplineBasis power{{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}, 4};
    if (name == "catmull-rom" || name.empty()) b = catmull;
    else if (name == "bezier") b = bezier;
    else if (name == "bspline" || name == "b-spline") b = bspline;
    else if (name == "hermite") b = hermite;
    else if (name == "power") b = power;
    else return false;
    return true;
}

float evalSpline(const std::string& basis, float x, const float* v, int n) {
    if (n <= 0) return 0;
    // NaN passes std::clamp and would index before the values: it reads as 0.
    x = std::isnan(x) ? 0.0f : std::clamp(x, 0.0f, 1.0f);
    if (basis == "linear") {
        if (n == 1) return v[0];
        float f = x * float(n - 1);
        int k = std::min(int(f), n - 2);
        return v[k] + (v[k + 1] - v[k]) * (f - float(k));
    }
    if (basis == "constant") return v[std::min(int(x * float(n)), n - 1)];
    SplineBasis b;
    if (!basisNamed(basis, b) || n < 4) return v[0];
    int segments = (n - 4) / b.step + 1;
    float f = x * float(segments);
    int seg = std::min(int(f), segments - 1);
    float t = f - float(seg);
    const float* p = v + seg * b.step;
    float T[4] = {t * t * t, t * t, t, 1};
    float out = 0;
    for (int r = 0; r < 4; ++r) {
        float coeff = 0;
        for (int c = 0; c < 4; ++c) coeff += T[c] * b.m[c][r];
        out += coeff * p[r];
    }
    return out;
}

void opSpline(Vm& vm, const Instr& in) {
    const bool named = vm.program().regs[size_t(in.args[0])].type == Type::String;
    const std::string basis = named ? vm.str(in.args[0]) : std::string();
    const size_t first = named ? 2 : 1;
    const int x = in.args[first - 1];
    const int n = int(in.args.size() - first);
    std::vector<float> values(size_t(std::max(0, n)));
    vm.forResult(in.dst, [&](size_t i) {
        float xv = at(vm, x, vm.varying(x) ? i : 0);
        for (int c = 0; c < in.comps; ++c) {
            for (int k = 0; k < n; ++k) {
                int r = in.args[first + size_t(k)];
                int comps = components(vm.program().regs[size_t(r)].type);
                values[size_t(k)] = at(vm, r, vm.varying(r) ? i : 0, comps > 1 ? c : 0);
            }
            at(vm, in.dst, i, c) = evalSpline(basis, xv, values.data(), n);
        }
    });
}

}  // namespace

void addSplineBuiltins(std::vector<Builtin>& out) {
    using A = Arg;
    for (const std::vector<Arg>& head :
         {std::vector<Arg>{A::Float, A::Float}, std::vector<Arg>{A::String, A::Float, A::Float}}) {
        Builtin f{"spline", A::Float, head, opSpline};
        f.variadic = true;
        out.push_back(f);
        std::vector<Arg> triple = head;
        triple.back() = A::Triple;
        Builtin t{"spline", A::Triple, triple, opSpline};
        t.variadic = true;
        out.push_back(t);
    }
}

}  // namespace reyes::sl
