#include "shading/vm.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <glm/gtc/matrix_inverse.hpp>
#include <string>

#include "shading/shadeops.h"
#include "shading/stratified.h"
#include "util/diagnostics.h"

namespace reyes::sl {

namespace {

// Grid arrays that global variables start from (and surface and displacement results go back to).
std::vector<ShadeVec>* tripleOf(ShadingGrid& g, const std::string& name) {
    // Lights: Ps is the point being lit; P and N are the light's own point (area lights: the
    // point sampled on their shape), the lit point when the light has none.
    if (name == "Ps") return &g.P;
    if (name == "Ns") return &g.N;
    if (name == "P") return g.areaP.empty() ? &g.P : &g.areaP;
    if (name == "N") return g.areaN.empty() ? &g.N : &g.areaN;
    if (name == "Ng") return &g.Ng;
    if (name == "I") return &g.I;
    if (name == "dPdu") return &g.dPdu;
    if (name == "dPdv") return &g.dPdv;
    if (name == "Cs") return &g.Cs;
    if (name == "Os") return &g.Os;
    if (name == "Ci") return &g.Ci;
    if (name == "Oi") return &g.Oi;
    return nullptr;
}

std::vector<float>* floatOf(ShadingGrid& g, const std::string& name) {
    if (name == "s") return &g.s;
    if (name == "t") return &g.t;
    if (name == "u") return &g.u;
    if (name == "v") return &g.v;
    if (name == "alpha") return &g.alpha;
    return nullptr;
}

glm::mat4 loadMatrix(const float* m) {
    glm::mat4 r;
    for (int i = 0; i < 16; ++i) r[i / 4][i % 4] = m[i];
    return r;
}

void storeMatrix(const glm::mat4& r, float* m) {
    for (int i = 0; i < 16; ++i) m[i] = r[i / 4][i % 4];
}

}  // namespace

namespace {

// illuminance("cat", ...) (RISpec 3.2 §15.4, the PRMan convention): "" takes every light; a
// name takes the lights whose comma-separated __category holds it; "-name" those that do not.
bool inCategory(const std::string& lightCategories, const std::string& wanted) {
    if (wanted.empty()) return true;
    const bool exclude = wanted[0] == '-';
    const std::string name = exclude ? wanted.substr(1) : wanted;
    bool found = false;
    for (size_t a = 0; a <= lightCategories.size() && !found;) {
        size_t e = std::min(lightCategories.find(',', a), lightCategories.size());
        std::string c = lightCategories.substr(a, e - a);
        while (!c.empty() && c.front() == ' ') c.erase(c.begin());
        while (!c.empty() && c.back() == ' ') c.pop_back();
        found = c == name;
        a = e + 1;
    }
    return exclude ? !found : found;
}

// Per thread: one scratch per nesting level of running programs.
struct ScratchPool {
    std::vector<std::unique_ptr<Vm::Scratch>> levels;
    size_t depth = 0;
};
thread_local ScratchPool tlPool;

Vm::Scratch& acquireScratch() {
    if (tlPool.depth == tlPool.levels.size()) tlPool.levels.push_back(std::make_unique<Vm::Scratch>());
    return *tlPool.levels[tlPool.depth++];
}

}  // namespace

Vm::Vm(const Program& program, ShadingGrid& grid, const ShadingServices* services)
    : prog_(program),
      grid_(grid),
      services_(services),
      n_(std::max<size_t>(1, grid.count())),
      scratch_(acquireScratch()),
      base_(scratch_.base),
      block_(scratch_.block),
      stride_(scratch_.stride),
      strings_(scratch_.strings),
      mask_(scratch_.mask),
      framePool_(scratch_.frames),
      illum_(scratch_.illum),
      active_(scratch_.active),
      aliased_(scratch_.aliased),
      lights_(scratch_.lights) {
    const size_t regs = prog_.regs.size();
    block_.resize(regs);
    stride_.resize(regs);
    std::vector<size_t>& offset = scratch_.offset;
    offset.resize(regs);
    size_t total = 0;
    for (size_t r = 0; r < regs; ++r) {
        const RegInfo& ri = prog_.regs[r];
        const size_t comps = size_t(components(ri.type));
        stride_[r] = ri.varying ? comps : 0;
        block_[r] = comps * (ri.varying ? n_ : 1);
        offset[r] = total;
        total += block_[r] * size_t(ri.elements());
    }
    // Kept from run to run: only named variables start at zero (temporaries are always
    // written before they are read; RSL leaves uninitialised variables undefined, zero here).
    if (scratch_.floats.size() < total) scratch_.floats.resize(total);
    base_.resize(regs);
    for (size_t r = 0; r < regs; ++r) {
        base_[r] = scratch_.floats.data() + offset[r];
        // (Globals are mostly the grid's own arrays: see bindGlobals, which zeroes the rest.)
        if (!prog_.regs[r].name.empty() && !prog_.regs[r].global)
            std::fill(base_[r], base_[r] + block_[r] * size_t(prog_.regs[r].elements()), 0.0f);
    }
    strings_.resize(regs);
    for (std::string& str : strings_) str.clear();
    for (const auto& [reg, values] : prog_.floatConstants)
        std::copy(values.begin(), values.end(), data(reg));
    for (const auto& [reg, text] : prog_.stringConstants) strings_[size_t(reg)] = text;
    mask_.assign(n_, 1);
    allActive_ = true;
    listValid_ = false;
    illumCount_ = 0;
    bindGlobals();
}

Vm::~Vm() { --tlPool.depth; }


// One ray per active point for sample st.sample: cosine-weighted in the cone around the
// axis, stratified over the samples (a Hammersley set rotated per point, seeded by the
// point's position so that it does not depend on the thread), traced, and the outputs set.
void Vm::gatherRays(const Instr& begin, GatherState& st) {
    auto at = [&](int r, size_t i, int c = 0) -> float& {
        return data(r)[i * stride(r) + size_t(c)];
    };
    const int Preg = begin.args[0], Dreg = begin.args[1];
    const float angle = std::clamp(at(begin.args[2], 0), 0.0f, 1.5707963f);
    const float sin2Cone = std::sin(angle) * std::sin(angle);
    bool wantColour = false;
    for (size_t k = 4; k + 1 < begin.args.size(); k += 2)
        wantColour = wantColour || begin.args[k] == int(GatherOutput::SurfaceCi);
    std::vector<size_t> active;
    for (size_t i = 0; i < n_; ++i)
        if (mask_[i]) active.push_back(i);
    std::vector<ShadeVec> P(active.size()), R(active.size()), colour(active.size(), ShadeVec(0.0f));
    std::vector<float> dist(active.size(), 1e30f);
    for (size_t k = 0; k < active.size(); ++k) {
        const size_t i = active[k];
        P[k] = ShadeVec(at(Preg, varying(Preg) ? i : 0, 0), at(Preg, varying(Preg) ? i : 0, 1),
                        at(Preg, varying(Preg) ? i : 0, 2));
        ShadeVec axis = normalized(ShadeVec(at(Dreg, varying(Dreg) ? i : 0, 0),
                                            at(Dreg, varying(Dreg) ? i : 0, 1),
                                            at(Dreg, varying(Dreg) ? i : 0, 2)));
        float u1, u2;
        stratified2D(pointSeed(P[k], 0x5bd1e995u), st.sample, st.samples, u1, u2);
        float sin2 = u1 * sin2Cone, sinT = std::sqrt(sin2), cosT = std::sqrt(1 - sin2);
        float phi = 6.2831853f * u2;
        ShadeVec a = std::fabs(axis.x) < 0.9f ? ShadeVec(1, 0, 0) : ShadeVec(0, 1, 0);
        ShadeVec t = normalized(glm::cross(a, axis)), b = glm::cross(axis, t);
        R[k] = sinT * std::cos(phi) * t + sinT * std::sin(phi) * b + cosT * axis;
    }
    const RayServices* rays = services_ ? services_->rays() : nullptr;
    if (rays && !active.empty()) {
        std::vector<ShadeVec> Ng;
        if (grid_.Ng.size() >= n_)
            for (size_t i : active) Ng.push_back(grid_.Ng[i]);
        rays->trace(P.data(), R.data(), active.size(), colour.data(), dist.data(), wantColour,
                    Ng.empty() ? nullptr : Ng.data());
    }
    st.hit.assign(n_, 0);
    for (size_t k = 0; k < active.size(); ++k) {
        const size_t i = active[k];
        const bool hit = dist[k] < 1e29f;
        st.hit[i] = hit ? 1 : 0;
        for (size_t a = 4; a + 1 < begin.args.size(); a += 2) {
            const int reg = begin.args[a + 1];
            ShadeVec v(0.0f);
            switch (GatherOutput(begin.args[a])) {
                case GatherOutput::SurfaceCi: v = colour[k]; break;
                case GatherOutput::SurfaceOi: v = ShadeVec(hit ? 1.0f : 0.0f); break;
                case GatherOutput::RayLength: at(reg, i, 0) = dist[k]; continue;
                case GatherOutput::RayDirection: v = R[k]; break;
                case GatherOutput::HitP: v = P[k] + R[k] * (hit ? dist[k] : 0.0f); break;
            }
            at(reg, i, 0) = v.x;
            at(reg, i, 1) = v.y;
            at(reg, i, 2) = v.z;
        }
    }
}

Vm::IlluminanceState& Vm::pushIllum() {
    if (illumCount_ == illum_.size()) illum_.emplace_back();
    return illum_[illumCount_++];
}

Vm::Frame& Vm::pushFrame(Op kind) {
    if (frames_ == framePool_.size()) framePool_.emplace_back();
    Frame& f = framePool_[frames_++];
    f.kind = kind;
    return f;
}

// Global variables read and write the grid's own arrays where those hold every point (a
// ShadeVec is three packed floats): no copies in or out. Others are copied in, and the
// results (Ci, Oi, N, P) copied back after the run.
static_assert(sizeof(ShadeVec) == 3 * sizeof(float), "ShadeVec must be three packed floats");

void Vm::bindGlobals() {
    aliased_.assign(prog_.regs.size(), 0);
    for (const auto& [name, reg] : prog_.globals) {
        size_t st = stride(reg);
        const bool ownCopy =
            st == 3 && ((prog_.shaderType == "light" && name == "N") ||
                        (prog_.shaderType == "surface" && name == "I" &&
                         size_t(reg) < prog_.written.size() && prog_.written[size_t(reg)]));
        if (ownCopy) {
            // A light may set N (Pixie's arealight normalises it), a surface I (Pixie's mirror):
            // their own copies, so that the lit surface's normals and the atmosphere's I stay.
            const auto* t = tripleOf(grid_, name);
            float* d = data(reg);
            for (size_t i = 0; i < n_; ++i)
                for (int c = 0; c < 3; ++c)
                    d[i * 3 + size_t(c)] = t && i < t->size() ? (*t)[i][c] : 0.0f;
            continue;
        }
        if (auto* t = tripleOf(grid_, name); t && t->size() >= n_ && st == 3) {
            base_[size_t(reg)] = reinterpret_cast<float*>(t->data());
            aliased_[size_t(reg)] = 1;
        } else if (auto* f = floatOf(grid_, name); f && f->size() >= n_ && st == 1) {
            base_[size_t(reg)] = f->data();
            aliased_[size_t(reg)] = 1;
        } else {
            float* d = data(reg);
            float value = name == "du" ? grid_.du : name == "dv" ? grid_.dv
                          : name == "ncomps"                   ? 3.0f
                                                               : 0.0f;
            std::fill(d, d + block_[size_t(reg)], value);
        }
    }
}

void Vm::storeGlobals() {
    if (prog_.shaderType != "surface" && prog_.shaderType != "displacement" &&
        prog_.shaderType != "volume" && prog_.shaderType != "imager")
        return;
    for (const auto& [name, reg] : prog_.globals) {
        if (aliased_[size_t(reg)]) continue;
        if (name != "Ci" && name != "Oi" && name != "N" && name != "P") continue;
        auto* t = tripleOf(grid_, name);
        if (!t) continue;
        t->resize(n_);
        const float* d = data(reg);
        size_t st = stride(reg);
        for (size_t i = 0; i < n_; ++i)
            (*t)[i] = ShadeVec(d[i * st], d[i * st + 1], d[i * st + 2]);
    }
}

bool Vm::any() {
    active_.resize(n_);
    size_t on = 0;
    for (size_t i = 0; i < n_; ++i) {
        active_[on] = uint32_t(i);
        on += mask_[i];
    }
    activeCount_ = on;
    listValid_ = true;
    allActive_ = on == n_;
    return on != 0;
}

void Vm::restore(std::vector<uint8_t>& m) {
    for (size_t k = 0; k < frames_; ++k) {
        const Frame& f = framePool_[k];
        if (f.kind == Op::IfBegin) continue;
        const bool skips = f.kind == Op::LoopBegin && f.anySkip;
        if (!f.anyGone && !skips) continue;  // nothing left this frame: the usual case
        for (size_t i = 0; i < n_; ++i) {
            if (f.gone[i]) m[i] = 0;
            if (skips && f.skip[i]) m[i] = 0;
        }
    }
}

void Vm::runDefaults(const std::vector<uint8_t>* bound) {
    if (!bound) {
        exec(prog_.defaults);
        return;
    }
    // Defaults are straight-line code, one range per parameter (a default may use earlier
    // parameters, which are set by then either way).
    for (size_t k = 0; k < prog_.params.size(); ++k) {
        const ShaderParam& p = prog_.params[k];
        if (k < bound->size() && (*bound)[k]) continue;
        exec(prog_.defaults, size_t(p.defaultBegin), size_t(p.defaultEnd));
    }
}

const std::vector<LightSample>& Vm::lightsAtP() {
    if (!lightsGathered_) {
        lightsGathered_ = true;
        // (A light asking for lights would run itself again.)
        size_t count = services_ && prog_.shaderType != "light" ? services_->lightCount() : 0;
        lights_.resize(count);
        for (size_t l = 0; l < count; ++l) services_->illuminate(l, grid_, lights_[l]);
        auto& dirs = scratch_.directions;
        dirs.resize(count);
        for (size_t l = 0; l < count; ++l) {
            const LightSample& ls = lights_[l];
            dirs[l].resize(ls.L.size());
            for (size_t i = 0; i < ls.L.size(); ++i) {
                dirs[l][i] = normalized(ls.L[i]);
            }
        }
    }
    return lights_;
}

const std::vector<std::vector<ShadeVec>>& Vm::lightDirections() {
    lightsAtP();
    return scratch_.directions;
}

void Vm::run() {
    exec(prog_.code);
    storeGlobals();
}

// dst = f(a, b) component by component. With every point active, varying operands are flat
// arrays the compiler vectorises; otherwise the mask is consulted per point.
template <class F>
void Vm::binary(const Instr& in, F f) {
    float* d = data(in.dst);
    const float* a = data(in.a);
    const float* b = in.b >= 0 ? data(in.b) : a;
    const size_t sd = stride(in.dst), sa = stride(in.a), sb = in.b >= 0 ? stride(in.b) : sa;
    const size_t comps = size_t(in.comps);
    // A scalar operand (a float beside a triple) is read once per point, whatever component.
    const size_t ca = in.scalarA ? 0 : 1, cb = in.scalarB ? 0 : 1;
    if (!sd) {
        for (size_t c = 0; c < comps; ++c) d[c] = f(a[c * ca], b[c * cb]);
        return;
    }
    if (allActive_ && sa && sb && ca && cb) {
        const size_t total = n_ * comps;
        for (size_t k = 0; k < total; ++k) d[k] = f(a[k], b[k]);
        return;
    }
    // A varying operand with a uniform one (k * dtau, 0.5 * ss): flat loops too.
    if (allActive_ && comps == 1 && sd == 1) {
        if (sa == 1 && sb == 0) {
            const float y = b[0];
            for (size_t i = 0; i < n_; ++i) d[i] = f(a[i], y);
            return;
        }
        if (sa == 0 && sb == 1) {
            const float x = a[0];
            for (size_t i = 0; i < n_; ++i) d[i] = f(x, b[i]);
            return;
        }
    }
    if (allActive_ && comps == 3 && sd == 3 && sa == 3 && ca && sb == 0) {
        const float y[3] = {b[0], b[cb], b[2 * cb]};
        for (size_t i = 0; i < n_; ++i)
            for (size_t c = 0; c < 3; ++c) d[i * 3 + c] = f(a[i * 3 + c], y[c]);
        return;
    }
    if (allActive_ && comps == 3) {
        for (size_t i = 0; i < n_; ++i)
            for (size_t c = 0; c < 3; ++c) d[i * 3 + c] = f(a[i * sa + c * ca], b[i * sb + c * cb]);
        return;
    }
    if (!allActive_ && listValid_) {
        for (size_t k = 0; k < activeCount_; ++k) {
            const size_t i = active_[k];
            for (size_t c = 0; c < comps; ++c)
                d[i * sd + c] = f(a[i * sa + c * ca], b[i * sb + c * cb]);
        }
        return;
    }
    for (size_t i = 0; i < n_; ++i) {
        if (!allActive_ && !mask_[i]) continue;
        for (size_t c = 0; c < comps; ++c)
            d[i * sd + c] = f(a[i * sa + c * ca], b[i * sb + c * cb]);
    }
}

void Vm::exec(const std::vector<Instr>& code, size_t begin, size_t end) {
    const std::vector<Builtin>& table = builtins();
    auto at = [&](int r, size_t i, int c = 0) -> float& {
        return data(r)[i * stride(r) + size_t(c)];
    };
    auto innermost = [&](Op kind, int levels = 1) -> Frame* {
        for (size_t k = frames_; k-- > 0;)
            if (framePool_[k].kind == kind && --levels == 0) return &framePool_[k];
        return nullptr;
    };
    size_t pc = begin;
    const size_t stop = std::min(end, code.size());
    while (pc < stop) {
        const Instr& in = code[pc];
        const int comps = in.comps;
        switch (in.op) {
            case Op::Copy:
                binary(in, [](float x, float) { return x; });
                break;
            case Op::Make3:
                forResult(in.dst, [&](size_t i) {
                    at(in.dst, i, 0) = at(in.a, i);
                    at(in.dst, i, 1) = at(in.b, i);
                    at(in.dst, i, 2) = at(in.c, i);
                });
                break;
            case Op::MakeMatrix:
                forResult(in.dst, [&](size_t i) {
                    for (int c = 0; c < 16; ++c) at(in.dst, i, c) = at(in.args[size_t(c)], i);
                });
                break;
            case Op::Splat:
                forResult(in.dst, [&](size_t i) {
                    float v = at(in.a, i);
                    for (int c = 0; c < comps; ++c) at(in.dst, i, c) = v;
                });
                break;
            case Op::SplatMatrix:
                forResult(in.dst, [&](size_t i) {
                    float v = at(in.a, i);
                    for (int c = 0; c < 16; ++c) at(in.dst, i, c) = c % 5 == 0 ? v : 0.0f;
                });
                break;
            case Op::Neg:
                binary(in, [](float x, float) { return -x; });
                break;
#define REYES_BINARY(OP, EXPR) \
    case Op::OP:               \
        binary(in, [](float x, float y) { return (EXPR); }); \
        break;
                REYES_BINARY(Add, x + y)
                REYES_BINARY(Sub, x - y)
                REYES_BINARY(Mul, x * y)
                REYES_BINARY(Div, y != 0 ? x / y : 0.0f)  // RISpec leaves it open; 0, not inf
#undef REYES_BINARY
            case Op::Dot:
                forResult(in.dst, [&](size_t i) {
                    at(in.dst, i) = at(in.a, i, 0) * at(in.b, i, 0) + at(in.a, i, 1) * at(in.b, i, 1) +
                                    at(in.a, i, 2) * at(in.b, i, 2);
                });
                break;
            case Op::Cross:
                forResult(in.dst, [&](size_t i) {
                    float ax = at(in.a, i, 0), ay = at(in.a, i, 1), az = at(in.a, i, 2);
                    float bx = at(in.b, i, 0), by = at(in.b, i, 1), bz = at(in.b, i, 2);
                    at(in.dst, i, 0) = ay * bz - az * by;
                    at(in.dst, i, 1) = az * bx - ax * bz;
                    at(in.dst, i, 2) = ax * by - ay * bx;
                });
                break;
            case Op::MatMul:
            case Op::MatDiv:
                forResult(in.dst, [&](size_t i) {
                    // RISpec matrices are row-major with row vectors: a * b applies a first.
                    glm::mat4 a = loadMatrix(&at(in.a, i)), b = loadMatrix(&at(in.b, i));
                    if (in.op == Op::MatDiv) b = glm::inverse(b);
                    storeMatrix(b * a, &at(in.dst, i));
                });
                break;
#define REYES_COMPARE(OP, EXPR)                                                \
    case Op::OP:                                                               \
        forResult(in.dst, [&](size_t i) {                                      \
            float x = at(in.a, i), y = at(in.b, i);                            \
            at(in.dst, i) = (EXPR) ? 1.0f : 0.0f;                              \
        });                                                                    \
        break;
                REYES_COMPARE(Lt, x < y)
                REYES_COMPARE(Le, x <= y)
                REYES_COMPARE(Gt, x > y)
                REYES_COMPARE(Ge, x >= y)
                REYES_COMPARE(And, x != 0 && y != 0)
                REYES_COMPARE(Or, x != 0 || y != 0)
#undef REYES_COMPARE
            case Op::Eq:
            case Op::Ne:
                forResult(in.dst, [&](size_t i) {
                    bool same = true;
                    for (int c = 0; c < comps; ++c) same = same && at(in.a, i, c) == at(in.b, i, c);
                    at(in.dst, i) = (same == (in.op == Op::Eq)) ? 1.0f : 0.0f;
                });
                break;
            case Op::StrEq:
            case Op::StrNe: {
                bool same = str(in.a) == str(in.b);
                float v = (same == (in.op == Op::StrEq)) ? 1.0f : 0.0f;
                forResult(in.dst, [&](size_t i) { at(in.dst, i) = v; });
                break;
            }
            case Op::Not:
                forResult(in.dst, [&](size_t i) { at(in.dst, i) = at(in.a, i) == 0 ? 1.0f : 0.0f; });
                break;
            case Op::Select:
                forResult(in.dst, [&](size_t i) {
                    int from = at(in.a, i) != 0 ? in.b : in.c;
                    for (int c = 0; c < comps; ++c) at(in.dst, i, c) = at(from, i, c);
                });
                break;
            case Op::StrCopy: str(in.dst) = str(in.a); break;
            case Op::IndexGet: {
                const int elements = prog_.regs[size_t(in.a)].elements();
                forResult(in.dst, [&](size_t i) {
                    int e = std::clamp(int(at(in.b, i)), 0, elements - 1);
                    const float* src = data(in.a, e) + i * stride(in.a);
                    for (int c = 0; c < comps; ++c) at(in.dst, i, c) = src[c];
                });
                break;
            }
            case Op::IndexSet: {
                const int elements = prog_.regs[size_t(in.dst)].elements();
                forResult(in.dst, [&](size_t i) {
                    int e = std::clamp(int(at(in.b, i)), 0, elements - 1);
                    float* dst = data(in.dst, e) + i * stride(in.dst);
                    for (int c = 0; c < comps; ++c) dst[c] = at(in.a, i, c);
                });
                break;
            }
            case Op::Call: table[size_t(in.fn)].op(*this, in); break;
            case Op::Jump: pc = size_t(in.target); continue;
            case Op::JumpIfNot:
                if (data(in.a)[0] == 0) {
                    pc = size_t(in.target);
                    continue;
                }
                break;
            case Op::IfBegin: {
                Frame& f = pushFrame(Op::IfBegin);
                f.saved = mask_;
                f.cond.resize(n_);
                for (size_t i = 0; i < n_; ++i) {
                    f.cond[i] = mask_[i] && at(in.a, i) != 0;
                    mask_[i] = f.cond[i];
                }
                if (!any()) {
                    pc = size_t(in.target);
                    continue;
                }
                break;
            }
            case Op::Else: {
                Frame& f = framePool_[frames_ - 1];
                for (size_t i = 0; i < n_; ++i) mask_[i] = f.saved[i] && !f.cond[i];
                restore(mask_);
                if (!any()) {
                    pc = size_t(in.target);
                    continue;
                }
                break;
            }
            case Op::IfEnd:
            case Op::LoopEnd:
            case Op::FuncEnd:
                mask_ = framePool_[--frames_].saved;
                restore(mask_);
                any();
                break;
            case Op::LoopBegin:
            case Op::FuncBegin: {
                Frame& f = pushFrame(in.op);
                f.saved = mask_;
                f.gone.assign(n_, 0);
                f.anyGone = f.anySkip = false;
                f.iterations = 0;
                if (in.op == Op::LoopBegin) f.skip.assign(n_, 0);
                break;
            }
            case Op::LoopCond: {
                Frame& f = *innermost(Op::LoopBegin);
                // A loop that never ends (a march whose step came out 0) would hang the
                // render: past the limit its points leave it, with a warning.
                const bool runaway = ++f.iterations > kMaxLoopIterations;
                if (runaway)
                    runtimeWarningOnce(in.loc, "loop ran " + std::to_string(kMaxLoopIterations) +
                                                   " times on one grid without ending; its points "
                                                   "leave it");
                for (size_t i = 0; i < n_; ++i)
                    if (mask_[i] && (runaway || at(in.a, i) == 0)) {
                        mask_[i] = 0;
                        f.gone[i] = 1;
                        f.anyGone = true;
                    }
                if (!any()) {
                    pc = size_t(in.target);
                    continue;
                }
                break;
            }
            case Op::LoopStep: {
                Frame& f = *innermost(Op::LoopBegin);
                std::fill(f.skip.begin(), f.skip.end(), 0);
                f.anySkip = false;
                mask_ = f.saved;
                restore(mask_);
                any();
                break;
            }
            case Op::Break:
            case Op::Continue: {
                // The active points leave the inner loops; a break leaves the b-th too, a
                // continue only skips the rest of its iteration.
                for (int level = 1; level <= in.b; ++level) {
                    Frame* f = innermost(Op::LoopBegin, level);
                    if (!f) break;
                    bool leaves = level < in.b || in.op == Op::Break;
                    for (size_t i = 0; i < n_; ++i)
                        if (mask_[i]) (leaves ? f->gone : f->skip)[i] = 1;
                    (leaves ? f->anyGone : f->anySkip) = true;
                }
                std::fill(mask_.begin(), mask_.end(), 0);
                allActive_ = false;
                activeCount_ = 0;
                listValid_ = true;
                break;
            }
            case Op::Return: {
                Frame* f = innermost(Op::FuncBegin);
                for (size_t i = 0; i < n_; ++i)
                    if (mask_[i]) f->gone[i] = 1;
                f->anyGone = true;
                std::fill(mask_.begin(), mask_.end(), 0);
                allActive_ = false;
                activeCount_ = 0;
                listValid_ = true;
                break;
            }
            case Op::IllumBegin: {
                IlluminanceState& st = pushIllum();
                st.light = 0;
                st.lightKind = 0;
                st.category = in.args[0];
                st.P = in.args[1];
                st.axis = in.args[2];
                st.angle = in.args[3];
                st.saved = mask_;
                break;
            }
            case Op::IllumNext: {
                IlluminanceState& st = illum_[illumCount_ - 1];
                bool found = false;
                const size_t lights = services_ ? services_->lightCount() : 0;
                // The lights see the position illuminance names as their surface point: the
                // grid's own P (no copy) or another one.
                const bool ownP = aliased_[size_t(st.P)] && !grid_.P.empty() &&
                                  base_[size_t(st.P)] == &grid_.P[0].x;
                ShadingGrid otherP;
                if (!ownP && st.light < lights) {
                    otherP = grid_;
                    otherP.P.resize(n_);
                    for (size_t i = 0; i < n_; ++i)
                        otherP.P[i] = ShadeVec(at(st.P, i, 0), at(st.P, i, 1), at(st.P, i, 2));
                }
                while (!found && st.light < lights) {
                    services_->illuminate(st.light++, ownP ? grid_ : otherP, st.sample);
                    if (st.sample.ambient) continue;  // ambient lights are not in illuminance
                    if (st.category >= 0 && !inCategory(st.sample.category, str(st.category)))
                        continue;
                    mask_ = st.saved;
                    restore(mask_);
                    int L = prog_.globals.at("L"), Cl = prog_.globals.at("Cl");
                    float cosAngle = st.angle >= 0 ? std::cos(at(st.angle, 0)) : -1.0f;
                    for (size_t i = 0; i < n_; ++i) {
                        ShadeVec l = i < st.sample.L.size() ? st.sample.L[i] : ShadeVec(0.0f);
                        ShadeVec c = i < st.sample.Cl.size() ? st.sample.Cl[i] : ShadeVec(0.0f);
                        at(L, i, 0) = l.x;
                        at(L, i, 1) = l.y;
                        at(L, i, 2) = l.z;
                        at(Cl, i, 0) = c.x;
                        at(Cl, i, 1) = c.y;
                        at(Cl, i, 2) = c.z;
                        if (mask_[i] && st.axis >= 0) {
                            ShadeVec axis(at(st.axis, i, 0), at(st.axis, i, 1), at(st.axis, i, 2));
                            float la = glm::length(l) * glm::length(axis);
                            float cosine = la > 0 ? glm::dot(l, axis) / la : -1.0f;
                            if (cosine < cosAngle) mask_[i] = 0;
                        }
                    }
                    found = any();
                }
                if (!found) {
                    pc = size_t(in.target);
                    continue;
                }
                break;
            }
            case Op::IllumEnd:
                mask_ = illum_[--illumCount_].saved;
                restore(mask_);
                any();
                break;
            case Op::GatherBegin: {
                GatherState& st = gathers_.emplace_back();
                st.saved = mask_;
                st.sample = 0;
                st.samples = std::max(0, int(std::lround(at(in.args[3], 0))));
                break;
            }
            case Op::GatherNext: {
                GatherState& st = gathers_.back();
                if (st.sample >= st.samples) {
                    pc = size_t(in.target);
                    continue;
                }
                mask_ = st.saved;
                restore(mask_);
                // The GatherBegin is the instruction before this one.
                gatherRays(code[pc - 1], st);
                for (size_t i = 0; i < n_; ++i) mask_[i] = mask_[i] && st.hit[i];
                ++st.sample;
                if (!any()) {
                    pc = size_t(in.b);
                    continue;
                }
                break;
            }
            case Op::GatherElse: {
                GatherState& st = gathers_.back();
                mask_ = st.saved;
                restore(mask_);
                for (size_t i = 0; i < n_; ++i) mask_[i] = mask_[i] && !st.hit[i];
                if (!any()) {
                    pc = size_t(in.target);
                    continue;
                }
                break;
            }
            case Op::GatherEnd:
                mask_ = gathers_.back().saved;
                gathers_.pop_back();
                restore(mask_);
                any();
                break;
            case Op::IlluminateBegin:
            case Op::SolarBegin: {
                IlluminanceState& st = pushIllum();
                st.saved = mask_;
                illuminated_ = true;
                const bool solar = in.op == Op::SolarBegin;
                st.lightKind = solar ? 2 : 1;
                int from = solar ? -1 : in.args[0];
                int axis = in.args[solar ? 0 : 1], angle = in.args[solar ? 1 : 2];
                int L = prog_.globals.at("L"), Ps = prog_.globals.at("Ps");
                float cosAngle = angle >= 0 ? std::cos(at(angle, 0)) : -1.0f;
                for (size_t i = 0; i < n_; ++i) {
                    // L runs from the light to the surface point.
                    ShadeVec l(0.0f);
                    if (solar) {
                        if (axis >= 0) l = ShadeVec(at(axis, i, 0), at(axis, i, 1), at(axis, i, 2));
                    } else {
                        l = ShadeVec(at(Ps, i, 0) - at(from, i, 0), at(Ps, i, 1) - at(from, i, 1),
                                     at(Ps, i, 2) - at(from, i, 2));
                    }
                    at(L, i, 0) = l.x;
                    at(L, i, 1) = l.y;
                    at(L, i, 2) = l.z;
                    if (!solar && axis >= 0 && mask_[i]) {
                        ShadeVec ax(at(axis, i, 0), at(axis, i, 1), at(axis, i, 2));
                        float la = glm::length(l) * glm::length(ax);
                        float cosine = la > 0 ? glm::dot(l, ax) / la : 1.0f;
                        if (cosine < cosAngle) mask_[i] = 0;
                    }
                }
                any();
                break;
            }
            case Op::LightEnd:
                mask_ = illum_[--illumCount_].saved;
                restore(mask_);
                any();
                break;
        }
        ++pc;
    }
}

}  // namespace reyes::sl
