// The grid-SIMD interpreter: runs a Program over every point of a ShadingGrid at once. Each
// instruction loops over the active points (uniform values are computed once); varying
// conditions narrow the run mask. Private to shading.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "shading/shading.h"
#include "shading/sl_program.h"

namespace reyes::sl {

/// A loop that has tested its condition this many times on one grid stops (with a warning):
/// a shader's endless loop must not hang the render.
inline constexpr uint64_t kMaxLoopIterations = 1000000;

class Vm {
public:
    Vm(const Program& program, ShadingGrid& grid, const ShadingServices* services);
    ~Vm();
    Vm(const Vm&) = delete;
    Vm& operator=(const Vm&) = delete;

    /// Runs the parameter defaults (call before binding values, then run()); `bound[k]` true
    /// skips parameter k's, whose value the binding gives.
    void runDefaults(const std::vector<uint8_t>* bound = nullptr);
    void run();

    const Program& program() const { return prog_; }
    /// A light shader ran illuminate or solar (it is not an ambient light).
    bool illuminated() const { return illuminated_; }
    /// The running shader's own space ("shader": where RIB gave its parameters) to "current".
    glm::mat4 shaderToCurrent{1.0f};
    /// random() calls so far in this run (each call draws new numbers).
    uint32_t randomCalls = 0;
    /// The light the innermost illuminance is on (null outside illuminance).
    const LightSample* currentLight() const {
        return illumCount_ > 0 && illum_[illumCount_ - 1].P >= 0 ? &illum_[illumCount_ - 1].sample
                                                                  : nullptr;
    }
    /// The lights at the grid's own P, gathered once for ambient(), diffuse(), specular().
    const std::vector<LightSample>& lightsAtP();
    /// normalize(L) of each of those lights at each point (shared by diffuse and specular).
    const std::vector<std::vector<ShadeVec>>& lightDirections();
    ShadingGrid& grid() { return grid_; }
    const ShadingServices* services() const { return services_; }
    size_t points() const { return n_; }

    /// Register storage: element `e` of register r; point i is at data + i * stride.
    float* data(int r, int e = 0) { return base_[size_t(r)] + size_t(e) * block_[size_t(r)]; }
    size_t stride(int r) const { return stride_[size_t(r)]; }
    std::string& str(int r) { return strings_[size_t(r)]; }
    bool varying(int r) const { return stride_[size_t(r)] != 0; }

    /// Active points, as 0/1 per point.
    const std::vector<uint8_t>& mask() const { return mask_; }
    template <class F>
    void forActive(F&& f) {
        if (allActive_) {
            for (size_t i = 0; i < n_; ++i) f(i);
            return;
        }
        // A loop where few points are still going (a volume march, a light's own march)
        // costs what its active points cost, not the grid's size.
        if (listValid_) {
            for (size_t k = 0; k < activeCount_; ++k) f(size_t(active_[k]));
            return;
        }
        for (size_t i = 0; i < n_; ++i)
            if (mask_[i]) f(i);
    }
    /// Loops over the points a result register needs: all active ones if it is varying, one
    /// (index 0) if uniform.
    template <class F>
    void forResult(int dst, F&& f) {
        if (!varying(dst)) {
            f(size_t(0));
            return;
        }
        forActive(f);
    }

    /// Lights for illuminance: what the current light gives.
    struct IlluminanceState {
        size_t light = 0;
        LightSample sample;
        std::vector<uint8_t> saved;
        int P = -1, axis = -1, angle = -1, category = -1;
        int lightKind = 0;  ///< illuminate (1) or solar (2) in a light shader
    };
    /// The light construct the shader is inside: 0 none, 1 illuminate, 2 solar.
    int lightKind() const {
        for (size_t k = illumCount_; k > 0; --k)
            if (illum_[k - 1].lightKind) return illum_[k - 1].lightKind;
        return 0;
    }

    struct Frame {
        Op kind;                    // IfBegin, LoopBegin, FuncBegin
        std::vector<uint8_t> saved; // the mask on entry
        std::vector<uint8_t> cond;  // if: the condition's points (for else)
        std::vector<uint8_t> gone;  // loop/function: points that broke or returned
        std::vector<uint8_t> skip;  // loop: points that continued this iteration
        bool anyGone = false, anySkip = false;  // whether gone / skip hold a point at all
        uint64_t iterations = 0;                // loop: conditions tested so far
    };
    /// Storage reused from run to run on each thread (nested runs, lights inside surfaces,
    /// take the next one): no allocation per grid.
    struct Scratch {
        std::vector<float> floats;
        std::vector<float*> base;
        std::vector<size_t> block, stride, offset;
        std::vector<uint8_t> aliased;  // registers that are the grid's own arrays
        std::vector<std::string> strings;
        std::vector<uint8_t> mask;
        std::vector<uint32_t> active;  // the active points' indices, when listed
        std::vector<Frame> frames;
        std::vector<IlluminanceState> illum;
        std::vector<LightSample> lights;
        std::vector<std::vector<ShadeVec>> directions;
    };

private:
    void exec(const std::vector<Instr>& code, size_t begin = 0, size_t end = ~size_t(0));
    /// True when some point is active; also notes whether all are.
    bool any();
    template <class F>
    void binary(const Instr& in, F f);
    void bindGlobals();
    void storeGlobals();

    void restore(std::vector<uint8_t>& m);  // and-not every enclosing loop's gone points
    Frame& pushFrame(Op kind);

    const Program& prog_;
    ShadingGrid& grid_;
    const ShadingServices* services_;
    size_t n_;
    Scratch& scratch_;
    std::vector<float*>& base_;
    std::vector<size_t>& block_;
    std::vector<size_t>& stride_;
    std::vector<std::string>& strings_;
    std::vector<uint8_t>& mask_;
    std::vector<Frame>& framePool_;
    size_t frames_ = 0;  // frames in use, innermost last
    std::vector<IlluminanceState>& illum_;
    size_t illumCount_ = 0;
    IlluminanceState& pushIllum();
    struct GatherState {
        std::vector<uint8_t> saved, hit;
        int sample = 0, samples = 0;
    };
    std::vector<GatherState> gathers_;
    void gatherRays(const Instr& begin, GatherState& st);
    bool illuminated_ = false;
    bool allActive_ = true;
    // The active points listed by the last any(); invalid until then and after a change of
    // the mask that any() did not see.
    std::vector<uint32_t>& active_;
    size_t activeCount_ = 0;
    bool listValid_ = false;
    std::vector<uint8_t>& aliased_;
    bool lightsGathered_ = false;
    std::vector<LightSample>& lights_;
};

// Shadeop helpers: component c of register r at point i, and triples as vectors.
inline float& at(Vm& vm, int r, size_t i, int c = 0) {
    return vm.data(r)[i * vm.stride(r) + size_t(c)];
}
inline ShadeVec vec(Vm& vm, int r, size_t i) {
    const float* d = vm.data(r) + i * vm.stride(r);
    return ShadeVec(d[0], d[1], d[2]);
}
inline ShadeVec normalized(const ShadeVec& v) {
    // One division, not three (as glm::normalize does it).
    float l = glm::length(v);
    return l > 0 ? v * (1.0f / l) : ShadeVec(0.0f);
}
/// normalized(v), skipping the square root for vectors already of unit length (to within a
/// few float roundings: what normalize() itself leaves). diffuse() and specular() get normals
/// and view vectors the shader mostly normalised already.
inline ShadeVec unitLength(const ShadeVec& v) {
    float l2 = glm::dot(v, v);
    if (std::fabs(l2 - 1.0f) < 1e-6f) return v;
    return l2 > 0 ? v * (1.0f / std::sqrt(l2)) : ShadeVec(0.0f);
}
/// Point i of a triple register through pointers hoisted out of a loop (a register's storage
/// does not move while an instruction runs).
struct TripleView {
    float* d;
    size_t stride;
    TripleView(Vm& vm, int r) : d(vm.data(r)), stride(vm.stride(r)) {}
    ShadeVec operator[](size_t i) const {
        const float* p = d + i * stride;
        return ShadeVec(p[0], p[1], p[2]);
    }
    void set(size_t i, const ShadeVec& v) const {
        float* p = d + i * stride;
        p[0] = v.x;
        p[1] = v.y;
        p[2] = v.z;
    }
};
inline void setVec(Vm& vm, int r, size_t i, const ShadeVec& v) {
    float* d = vm.data(r) + i * vm.stride(r);
    d[0] = v.x;
    d[1] = v.y;
    d[2] = v.z;
}

}  // namespace reyes::sl
