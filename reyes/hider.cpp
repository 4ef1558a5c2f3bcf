#include "hider.h"

#include "reyes/frame.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <numeric>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "reyes/geometry/nurbs.h"

namespace reyes {

namespace {

// A small deterministic generator (PCG32), seeded per pixel so that a pixel's samples do not
// depend on which bucket or thread makes them.
struct Pcg {
    uint64_t state, inc;
    Pcg(uint64_t seed, uint64_t stream) : state(0), inc((stream << 1u) | 1u) {
        next();
        state += seed;
        next();
    }
    uint32_t next() {
        uint64_t old = state;
        state = old * 6364136223846793005ull + inc;
        uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
        uint32_t rot = uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((-rot) & 31));
    }
    float uniform() { return float(next() >> 8) * (1.0f / 16777216.0f); }
};

// Concentric mapping of the unit square onto the unit disk (Shirley and Chiu).
void squareToDisk(float u, float v, float& x, float& y) {
    float a = 2 * u - 1, b = 2 * v - 1;
    if (a == 0 && b == 0) {
        x = y = 0;
        return;
    }
    // Which of the two wedges by selects, not a branch (random: half would mispredict).
    const bool wide = std::fabs(a) > std::fabs(b);
    const float r = wide ? a : b, q = (wide ? b : a) / r;
    const float phi = wide ? (kPi / 4) * q : (kPi / 2) - (kPi / 4) * q;
    x = r * std::cos(phi);
    y = r * std::sin(phi);
}

// The edge function of a -> b at p, evaluated with the edge's endpoints in a canonical order
// so that two triangles sharing an edge get exactly opposite values (watertight sampling).
struct Edge {
    Vec2 lo, d;
    float sign;
    Edge() = default;
    Edge(const Vec2& a, const Vec2& b) {
        bool swap = b.x < a.x || (b.x == a.x && b.y < a.y);
        lo = swap ? b : a;
        d = (swap ? a : b) - lo;
        sign = swap ? -1.0f : 1.0f;
    }
    float operator()(float px, float py) const {
        return sign * (d.x * (py - lo.y) - d.y * (px - lo.x));
    }
};

// One triangle of a micropolygon, ready for sample tests.
struct Triangle {
    Edge e0, e1, e2;   // opposite v0, v1, v2: (v1,v2), (v2,v0), (v0,v1)
    float orient = 0;  // sign of the area; 0: degenerate
    bool valid() const { return orient != 0; }
    void set(const Vec2& a, const Vec2& b, const Vec2& c) {
        e0 = Edge(b, c);
        e1 = Edge(c, a);
        e2 = Edge(a, b);
        float area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        orient = area > 0 ? 1.0f : area < 0 ? -1.0f : 0.0f;
    }
    // Inside test with barycentric weights; a sample exactly on an edge belongs to the
    // triangle that runs the edge in its canonical direction (one of the two neighbours).
    bool inside(float x, float y, float& w0, float& w1, float& w2) const {
        float a = orient * e0(x, y), b = orient * e1(x, y), c = orient * e2(x, y);
        if (a < 0 || b < 0 || c < 0) return false;
        if ((a == 0 && orient * e0.sign < 0) || (b == 0 && orient * e1.sign < 0) ||
            (c == 0 && orient * e2.sign < 0))
            return false;
        float sum = a + b + c;
        if (!(sum > 0)) return false;
        w0 = a / sum;
        w1 = b / sum;
        w2 = c / sum;
        return true;
    }
};

// Motion keys whose bounds are kept per micropolygon for quick sample rejection.
constexpr size_t kMaxKeyBoxes = 16;

// Visits of a row of strata samples, four at a time: `mask(i)` says which of samples i..i+3
// may be inside (bit l for sample i + l), `visit(i)` tests one. Sample positions are random, so
// one test of all conditions beats a branch per condition (half of which would mispredict).
template <class Mask, class Visit>
inline void visitRow(size_t first, int count, Mask&& mask, Visit&& visit) {
    for (int k = 0; k < count; k += 4) {
        int bits = mask(first + size_t(k));
        if (count - k < 4) bits &= (1 << (count - k)) - 1;
        while (bits) {
            int l = __builtin_ctz(unsigned(bits));
            bits &= bits - 1;
            visit(first + size_t(k + l));
        }
    }
}

#if defined(__SSE2__)
inline __m128 load4(const std::vector<float>& v, size_t i) { return _mm_loadu_ps(&v[i]); }
inline __m128 splat(float f) { return _mm_set1_ps(f); }
inline __m128 inRange(__m128 v, __m128 lo, __m128 hi) {
    return _mm_and_ps(_mm_cmpge_ps(v, lo), _mm_cmple_ps(v, hi));
}
#endif

// Samples i..i+3 inside box b and not yet hidden nearer than zCut.
template <class Strata>
inline int boxInside(const Strata& S, size_t i, const Box2& b, float zCut) {
#if defined(__SSE2__)
    __m128 m = _mm_and_ps(inRange(load4(S.x, i), splat(b.min.x), splat(b.max.x)),
                          inRange(load4(S.y, i), splat(b.min.y), splat(b.max.y)));
    return _mm_movemask_ps(_mm_and_ps(m, _mm_cmpgt_ps(load4(S.z, i), splat(zCut))));
#else
    int m = 0;
    for (size_t l = 0; l < 4; ++l)
        m |= int((S.x[i + l] >= b.min.x) & (S.x[i + l] <= b.max.x) & (S.y[i + l] >= b.min.y) &
                 (S.y[i + l] <= b.max.y) & (S.z[i + l] > zCut))
             << l;
    return m;
#endif
}

// Samples i..i+3 inside a bound moving linearly from [lo, hi] at t0 by (dMin, dMax) per unit
// of f = (time - t0) * invSpan, tested at each sample's own time.
template <class Strata>
inline int linearInside(const Strata& S, size_t i, Vec2 lo, Vec2 hi, Vec2 dMin, Vec2 dMax,
                        float t0, float invSpan, float zCut) {
#if defined(__SSE2__)
    __m128 f = _mm_mul_ps(_mm_sub_ps(load4(S.time, i), splat(t0)), splat(invSpan));
    f = _mm_min_ps(_mm_max_ps(f, _mm_setzero_ps()), splat(1.0f));
    __m128 x = load4(S.x, i), y = load4(S.y, i);
    __m128 m = _mm_and_ps(
        inRange(x, _mm_add_ps(splat(lo.x), _mm_mul_ps(splat(dMin.x), f)),
                _mm_add_ps(splat(hi.x), _mm_mul_ps(splat(dMax.x), f))),
        inRange(y, _mm_add_ps(splat(lo.y), _mm_mul_ps(splat(dMin.y), f)),
                _mm_add_ps(splat(hi.y), _mm_mul_ps(splat(dMax.y), f))));
    return _mm_movemask_ps(_mm_and_ps(m, _mm_cmpgt_ps(load4(S.z, i), splat(zCut))));
#else
    int m = 0;
    for (size_t l = 0; l < 4; ++l) {
        float f = std::clamp((S.time[i + l] - t0) * invSpan, 0.0f, 1.0f);
        float x = S.x[i + l], y = S.y[i + l];
        m |= int((x >= lo.x + dMin.x * f) & (x <= hi.x + dMax.x * f) & (y >= lo.y + dMin.y * f) &
                 (y <= hi.y + dMax.y * f) & (S.z[i + l] > zCut))
             << l;
    }
    return m;
#endif
}

// The samples of rows of one lens stratum inside a micropolygon's bound moved by each one's
// lens position (a point at depth z moves by cocScale(z) * lens, so the box moves between the
// shifts at its nearest and farthest depths), appended to `out`: a scan with nothing but the
// bound in it, so that its constants stay in registers (the sample tests, calls, come after).
struct LensScan {
    const float *x, *y, *z, *lensX, *lensY;
    Box2 base;
    float cocLo, cocHi, cocAspect, zCut;

    // Samples first .. first + count - 1; `out` has room for count + 7 more.
    uint32_t* row(size_t first, int count, uint32_t* out) const {
#if defined(__x86_64__)
        if (kHaveAvx2) return rowAvx2(first, count, out);
#endif
#if defined(__SSE2__)
        const __m128 lo = _mm_set1_ps(cocLo), hi = _mm_set1_ps(cocHi),
                     aspect = _mm_set1_ps(cocAspect), cut = _mm_set1_ps(zCut);
        const __m128 minX = _mm_set1_ps(base.min.x), maxX = _mm_set1_ps(base.max.x),
                     minY = _mm_set1_ps(base.min.y), maxY = _mm_set1_ps(base.max.y);
        for (int k = 0; k < count; k += 4) {
            const size_t i = first + size_t(k);
            __m128 lx = _mm_loadu_ps(lensX + i), ly = _mm_loadu_ps(lensY + i);
            __m128 dx0 = _mm_mul_ps(lo, lx), dx1 = _mm_mul_ps(hi, lx);
            __m128 dy0 = _mm_mul_ps(_mm_mul_ps(lo, ly), aspect);
            __m128 dy1 = _mm_mul_ps(_mm_mul_ps(hi, ly), aspect);
            __m128 m =
                _mm_and_ps(inRange(_mm_loadu_ps(x + i), _mm_add_ps(minX, _mm_min_ps(dx0, dx1)),
                                   _mm_add_ps(maxX, _mm_max_ps(dx0, dx1))),
                           inRange(_mm_loadu_ps(y + i), _mm_add_ps(minY, _mm_min_ps(dy0, dy1)),
                                   _mm_add_ps(maxY, _mm_max_ps(dy0, dy1))));
            int bits = _mm_movemask_ps(_mm_and_ps(m, _mm_cmpgt_ps(_mm_loadu_ps(z + i), cut)));
            if (count - k < 4) bits &= (1 << (count - k)) - 1;
            while (bits) {
                *out++ = uint32_t(i + size_t(__builtin_ctz(unsigned(bits))));
                bits &= bits - 1;
            }
        }
#else
        for (int k = 0; k < count; ++k) {
            const size_t i = first + size_t(k);
            float dx0 = cocLo * lensX[i], dx1 = cocHi * lensX[i];
            float dy0 = cocLo * lensY[i] * cocAspect, dy1 = cocHi * lensY[i] * cocAspect;
            if (x[i] >= base.min.x + std::min(dx0, dx1) &&
                x[i] <= base.max.x + std::max(dx0, dx1) &&
                y[i] >= base.min.y + std::min(dy0, dy1) &&
                y[i] <= base.max.y + std::max(dy0, dy1) && z[i] > zCut)
                *out++ = uint32_t(i);
        }
#endif
        return out;
    }

#if defined(__x86_64__)
    static inline const bool kHaveAvx2 = __builtin_cpu_supports("avx2");
    // The same test eight at a time (the same operations in each lane: the same results).
    __attribute__((target("avx2"))) uint32_t* rowAvx2(size_t first, int count,
                                                      uint32_t* out) const {
        const __m256 lo = _mm256_set1_ps(cocLo), hi = _mm256_set1_ps(cocHi),
                     aspect = _mm256_set1_ps(cocAspect), cut = _mm256_set1_ps(zCut);
        const __m256 minX = _mm256_set1_ps(base.min.x), maxX = _mm256_set1_ps(base.max.x),
                     minY = _mm256_set1_ps(base.min.y), maxY = _mm256_set1_ps(base.max.y);
        for (int k = 0; k < count; k += 8) {
            const size_t i = first + size_t(k);
            __m256 lx = _mm256_loadu_ps(lensX + i), ly = _mm256_loadu_ps(lensY + i);
            __m256 dx0 = _mm256_mul_ps(lo, lx), dx1 = _mm256_mul_ps(hi, lx);
            __m256 dy0 = _mm256_mul_ps(_mm256_mul_ps(lo, ly), aspect);
            __m256 dy1 = _mm256_mul_ps(_mm256_mul_ps(hi, ly), aspect);
            __m256 x8 = _mm256_loadu_ps(x + i), y8 = _mm256_loadu_ps(y + i);
            __m256 m = _mm256_and_ps(
                _mm256_and_ps(
                    _mm256_cmp_ps(x8, _mm256_add_ps(minX, _mm256_min_ps(dx0, dx1)), _CMP_GE_OQ),
                    _mm256_cmp_ps(x8, _mm256_add_ps(maxX, _mm256_max_ps(dx0, dx1)), _CMP_LE_OQ)),
                _mm256_and_ps(
                    _mm256_cmp_ps(y8, _mm256_add_ps(minY, _mm256_min_ps(dy0, dy1)), _CMP_GE_OQ),
                    _mm256_cmp_ps(y8, _mm256_add_ps(maxY, _mm256_max_ps(dy0, dy1)), _CMP_LE_OQ)));
            m = _mm256_and_ps(m, _mm256_cmp_ps(_mm256_loadu_ps(z + i), cut, _CMP_GT_OQ));
            int bits = _mm256_movemask_ps(m);
            if (count - k < 8) bits &= (1 << (count - k)) - 1;
            while (bits) {
                *out++ = uint32_t(i + size_t(__builtin_ctz(unsigned(bits))));
                bits &= bits - 1;
            }
        }
        return out;
    }
#endif
};

}  // namespace

SampleBuffer::SampleBuffer(const Camera& camera, int margin, int xs, int ys, bool jitter,
                           int aovSize, uint32_t seed)
    : camera_(camera),
      margin_(margin),
      xs_(std::max(1, xs)),
      ys_(std::max(1, ys)),
      aovSize_(aovSize),
      jitter_(jitter),
      seed_(seed) {
    spp_ = xs_ * ys_;
    modulo_.resize(size_t(spp_) + 1);
    for (int d = 1; d <= spp_; ++d) modulo_[size_t(d)] = FastModulo(uint32_t(d));
    // The part of the lens disk each lens stratum maps to, bounded by its mapped edges.
    lensCell_.resize(size_t(spp_));
    for (int lk = 0; lk < spp_; ++lk) {
        float u0 = float(lk % xs_) / float(xs_), u1 = float(lk % xs_ + 1) / float(xs_);
        float v0 = float(lk / xs_) / float(ys_), v1 = float(lk / xs_ + 1) / float(ys_);
        Box2 b;
        const int steps = 16;
        for (int e = 0; e <= steps; ++e) {
            float t = float(e) / float(steps);
            const float pts[4][2] = {{u0 + (u1 - u0) * t, v0},
                                     {u0 + (u1 - u0) * t, v1},
                                     {u0, v0 + (v1 - v0) * t},
                                     {u1, v0 + (v1 - v0) * t}};
            for (const auto& q : pts) {
                float x, y;
                squareToDisk(q[0], q[1], x, y);
                b.extend(Vec2(x, y));
            }
        }
        // Between the edge samples the mapped edge bulges by at most about this much.
        float pad = 2.0f / float(steps) / float(std::min(xs_, ys_));
        b.min -= Vec2(pad);
        b.max += Vec2(pad);
        lensCell_[size_t(lk)] = b;
    }
}

SampleBuffer::SampleBuffer(const Camera& camera, int x0, int y0, int x1, int y1, int margin, int xs,
                           int ys, bool jitter, int aovSize, uint32_t seed)
    : SampleBuffer(camera, margin, xs, ys, jitter, aovSize, seed) {
    start(x0, y0, x1, y1);
}

void SampleBuffer::start(int x0, int y0, int x1, int y1) {
    x0_ = x0;
    y0_ = y0;
    x1_ = x1;
    y1_ = y1;
    sx0_ = x0 - margin_;
    sy0_ = y0 - margin_;
    sx1_ = x1 + margin_;
    sy1_ = y1 + margin_;
    // The samples are placed when the first grid comes: a bucket nothing reaches (an empty
    // sky) costs nothing but its empty pixels.
    placed_ = false;
}

void SampleBuffer::place() {
    placed_ = true;
    // Buffers keep their capacity from bucket to bucket (no page faults per bucket).
    size_t pixels = size_t(sx1_ - sx0_) * size_t(sy1_ - sy0_);
    samples_.assign(pixels * size_t(spp_), Sample{});
    info_.assign(samples_.size(), SampleInfo{});
    pixelMaxZ_.assign(pixels, kInfinity);
    unhit_.assign(pixels, spp_);
    pixelCount_ = pixels;
    strataFilled_ = false;  // byStratum_ is filled when the first moving grid comes
    aov_.assign(samples_.size() * size_t(aovSize_), 0.0f);
    firstLayer_.assign(samples_.size(), kNoLayer);
    layers_.clear();
    layerAov_.clear();
    const bool jitter = jitter_, dof = camera_.depthOfField();
    byLens_.resize(dof ? samples_.size() : 0, true);
    float open = camera_.shutterOpen(), span = camera_.shutterClose() - camera_.shutterOpen();
    timePerm_.resize(size_t(spp_));
    lensPerm_.resize(size_t(spp_));
    std::vector<int>& timePerm = timePerm_;
    std::vector<int>& lensPerm = lensPerm_;
    for (int py = sy0_; py < sy1_; ++py) {
        for (int px = sx0_; px < sx1_; ++px) {
            // Stratified positions; times and lens positions stratified too, with strata
            // shuffled per pixel so that position, time and lens are not correlated.
            Pcg rng(uint64_t(uint32_t(px)) * 0x9e3779b97f4a7c15ull ^
                        (uint64_t(uint32_t(py)) << 32) ^ seed_,
                    0x5851f42d4c957f2dull);
            std::iota(timePerm.begin(), timePerm.end(), 0);
            std::iota(lensPerm.begin(), lensPerm.end(), 0);
            for (int i = spp_ - 1; i > 0; --i) {
                std::swap(timePerm[size_t(i)], timePerm[modulo_[size_t(i + 1)](rng.next())]);
                std::swap(lensPerm[size_t(i)], lensPerm[modulo_[size_t(i + 1)](rng.next())]);
            }
            size_t pixel = size_t(py - sy0_) * size_t(sx1_ - sx0_) + size_t(px - sx0_);
            Sample* s = &samples_[pixel * size_t(spp_)];
            SampleInfo* si = &info_[pixel * size_t(spp_)];

            // Antithetic jitter: the stratum opposite (i, j) through the pixel's centre takes
            // the mirrored offset, so the samples' mean is the centre and a pixel of a smoothly
            // shaded surface gets its mean without noise (linear change cancels in each pair);
            // edges see stratified samples as before.
            jitterX_.resize(size_t(spp_));
            jitterY_.resize(size_t(spp_));
            for (int k = 0; k < spp_; ++k) {
                const int mirror = spp_ - 1 - k;
                if (!jitter) {
                    jitterX_[size_t(k)] = jitterY_[size_t(k)] = 0.5f;
                } else if (mirror >= k) {  // the middle stratum of an odd count: its own
                    jitterX_[size_t(k)] = rng.uniform();
                    jitterY_[size_t(k)] = rng.uniform();
                } else {
                    jitterX_[size_t(k)] = 1.0f - jitterX_[size_t(mirror)];
                    jitterY_[size_t(k)] = 1.0f - jitterY_[size_t(mirror)];
                }
            }
            for (int j = 0; j < ys_; ++j) {
                for (int i = 0; i < xs_; ++i) {
                    int k = j * xs_ + i;
                    float jx = jitterX_[size_t(k)], jy = jitterY_[size_t(k)];
                    s[k].x = float(px) + (float(i) + jx) / float(xs_);
                    s[k].y = float(py) + (float(j) + jy) / float(ys_);
                    float jt = jitter ? rng.uniform() : 0.5f;
                    s[k].time = open + span * (float(timePerm[size_t(k)]) + jt) / float(spp_);
                    int lk = lensPerm[size_t(k)];
                    float lu = (float(lk % xs_) + (jitter ? rng.uniform() : 0.5f)) / float(xs_);
                    float lv = (float(lk / xs_) + (jitter ? rng.uniform() : 0.5f)) / float(ys_);
                    // The square's point for now: mapped to the disk below.
                    si[k].lensX = dof ? lu : 0.0f;
                    si[k].lensY = dof ? lv : 0.0f;
                    const uint32_t index = uint32_t(pixel * size_t(spp_) + size_t(k));
                    si[k].stratumIndex = uint32_t(size_t(timePerm[size_t(k)]) * pixels + pixel);
                    if (dof) {
                        byLens_.set(size_t(lk) * pixels + pixel, s[k], 0, 0, index);
                        si[k].lensIndex = uint32_t(size_t(lk) * pixels + pixel);
                    }
                }
            }
        }
    }
    // The lens positions onto the disk in a loop of their own: its iterations are independent
    // (the divisions and sincos of one overlap the next), the generator's chain above is not.
    if (dof)
        for (SampleInfo& si : info_) {
            squareToDisk(si.lensX, si.lensY, si.lensX, si.lensY);
            byLens_.lensX[si.lensIndex] = si.lensX;
            byLens_.lensY[si.lensIndex] = si.lensY;
        }
}

void SampleBuffer::fillStrata() {
    strataFilled_ = true;
    byStratum_.resize(samples_.size(), false);
    for (size_t s = 0; s < samples_.size(); ++s) {
        const size_t i = info_[s].stratumIndex;
        byStratum_.set(i, samples_[s], 0, 0, uint32_t(s));
        byStratum_.z[i] = samples_[s].z;  // what earlier grids hid
    }
}

// Seven floats of padding: four- and eight-wide loads at a row's last sample stay inside the
// arrays.
void SampleBuffer::StrataSamples::resize(size_t n, bool lens) {
    size_t padded = n ? n + 7 : 0;
    x.resize(padded);
    y.resize(padded);
    time.resize(padded);
    z.assign(padded, kInfinity);
    lensX.resize(lens ? padded : 0);
    lensY.resize(lens ? padded : 0);
    sample.resize(padded);
}

void SampleBuffer::StrataSamples::set(size_t i, const Sample& s, float lx, float ly,
                                      uint32_t index) {
    x[i] = s.x;
    y[i] = s.y;
    time[i] = s.time;
    z[i] = kInfinity;
    if (!lensX.empty()) {
        lensX[i] = lx;
        lensY[i] = ly;
    }
    sample[i] = index;
}

void SampleBuffer::hit(size_t s, float z, const Vec3& C, const Vec3& O, bool matte,
                       const float* aov, int csg, bool back) {
    Sample& S = samples_[s];
    if (z >= S.z) return;
    if (csg < 0 && O.x >= 1 && O.y >= 1 && O.z >= 1) {
        SampleInfo& I = info_[s];
        I.z2 = S.z;
        float old = S.z;
        S.z = z;
        // Keep the pixel's farthest depth: it changes when the farthest sample moves nearer.
        size_t pixel = s / size_t(spp_);
        bool recompute = old == kInfinity ? --unhit_[pixel] == 0 : old == pixelMaxZ_[pixel];
        if (recompute) {
            const Sample* first = &samples_[pixel * size_t(spp_)];
            float far = -kInfinity;
            for (int k = 0; k < spp_; ++k) far = std::max(far, first[k].z);
            pixelMaxZ_[pixel] = far;
        }
        if (strataFilled_) byStratum_.z[I.stratumIndex] = z;
        if (!byLens_.z.empty()) byLens_.z[I.lensIndex] = z;
        I.C = C;
        I.matte = matte;
        I.hit = true;
        if (aovSize_) std::copy(aov, aov + aovSize_, &aov_[s * size_t(aovSize_)]);
        return;
    }
    // Transparent hits, and every hit on a CSG solid's surface (whether it shows depends on
    // the hits in front of it), are kept in the sample's list.
    Layer l{z, C, O, matte, uint32_t(layerAov_.size()), firstLayer_[s], csg, back, false};
    if (aovSize_) layerAov_.insert(layerAov_.end(), aov, aov + aovSize_);
    firstLayer_[s] = uint32_t(layers_.size());
    layers_.push_back(l);
}

void prepareForSampling(ShadedGrid& g, const Camera& camera) {
    const int B = ShadedGrid::kBlock;
    g.blocksU = (g.nu + B - 1) / B;
    g.blocksV = (g.nv + B - 1) / B;
    g.blockBound.assign(size_t(g.blocksU) * size_t(g.blocksV), Box2{});
    g.blockZmin.assign(g.blockBound.size(), kInfinity);
    const size_t nverts = g.count(), T = g.times.size();
    const int nx = g.nu + 1;
    for (int bj = 0; bj < g.blocksV; ++bj)
        for (int bi = 0; bi < g.blocksU; ++bi) {
            Box2 b;
            float zlo = kInfinity, zhi = -kInfinity;
            bool any = false;
            for (int j = bj * B; j < std::min(g.nv, (bj + 1) * B); ++j)
                for (int i = bi * B; i < std::min(g.nu, (bi + 1) * B); ++i) {
                    if (!g.skip.empty() && g.skip[size_t(j) * size_t(g.nu) + size_t(i)]) continue;
                    any = true;
                    for (int c = 0; c < 4; ++c) {
                        size_t v = size_t(j + (c >> 1)) * size_t(nx) + size_t(i + (c & 1));
                        for (size_t t = 0; t < T; ++t) {
                            const Vec3& p = g.pos[t * nverts + v];
                            b.extend(Vec2(p));
                            zlo = std::min(zlo, p.z);
                            zhi = std::max(zhi, p.z);
                        }
                    }
                }
            if (any && camera.depthOfField()) {
                float r = camera.maxCoc(zlo, zhi);
                b.min -= Vec2(r, r * camera.cocAspect());
                b.max += Vec2(r, r * camera.cocAspect());
            }
            g.blockBound[size_t(bj) * size_t(g.blocksU) + size_t(bi)] = b;
            g.blockZmin[size_t(bj) * size_t(g.blocksU) + size_t(bi)] =
                zlo;  // empty when all skipped
        }
}

bool SampleBuffer::hiddenBehind(int px0, int py0, int px1, int py1, float zmin) const {
    if (trackSecond_) return false;
    const int width = sx1_ - sx0_;
    for (int py = py0; py <= py1; ++py) {
        const float* row = &pixelMaxZ_[size_t(py - sy0_) * size_t(width)];
        for (int px = px0; px <= px1; ++px)
            if (!(row[px - sx0_] <= zmin)) return false;
    }
    return true;
}

bool SampleBuffer::hidden(const Box2& box, float zmin) const {
    if (!placed_ || box.empty() || !(box.min.x >= float(sx0_)) || !(box.max.x < float(sx1_)) ||
        !(box.min.y >= float(sy0_)) || !(box.max.y < float(sy1_)))
        return false;
    return hiddenBehind(int(std::floor(box.min.x)), int(std::floor(box.min.y)),
                        int(std::floor(box.max.x)), int(std::floor(box.max.y)), zmin);
}

void SampleBuffer::sample(const ShadedGrid& g, HiderStats& stats) {
    if (!placed_) place();
    const int nx = g.nu + 1;
    const size_t nverts = g.count();
    const size_t T = g.times.size();
    const bool moving = T > 1;
    const bool dof = camera_.depthOfField();
    const bool fixed = !moving && !dof;
    const float cocAspect = camera_.cocAspect();
    const int width = sx1_ - sx0_;
    // Moving micropolygons are visited one time stratum at a time: each pixel's sample of that
    // stratum against the micropolygon's bound over the stratum's interval, instead of every
    // sample against its bound over the whole shutter.
    const bool byStratum = moving && T <= kMaxKeyBoxes && spp_ > 1;
    if (byStratum && !strataFilled_) fillStrata();
    const float open = camera_.shutterOpen(), span = camera_.shutterClose() - camera_.shutterOpen();
    std::vector<float> aovValue(static_cast<size_t>(aovSize_));
    Vec3 P[4];
    Triangle tri[2];
    const int corner[4][2] = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
    size_t v[4];
    Box2 keyBox[kMaxKeyBoxes];
    float zlo = 0, zhi = 0, cocLo = 0, cocHi = 0;
    Vec3 flatC(0.0f), flatO(0.0f);
    bool mpBack = false;
    Vec3 still[4];       // depth of field without motion: the vertices
    float stillCoc[4];   // and their blur per unit of lens

    // The segment of the motion path holding time `t`, and the fraction along it.
    auto segment = [&](float t, size_t& t0, float& f) {
        t0 = 0;
        f = 0;
        if (!moving) return;
        if (t <= g.times.front()) return;
        if (t >= g.times.back()) {
            t0 = T - 2;
            f = 1;
            return;
        }
        if (T == 2) {
            f = (t - g.times[0]) / (g.times[1] - g.times[0]);
            return;
        }
        t0 = size_t(std::upper_bound(g.times.begin(), g.times.end(), t) - g.times.begin()) - 1;
        t0 = std::min(t0, T - 2);
        f = (t - g.times[t0]) / (g.times[t0 + 1] - g.times[t0]);
    };
    // A bound of the micropolygon at time t (before the lens): linear motion keeps each
    // vertex inside the blend of the key bounds.
    auto boxAt = [&](float t) {
        size_t t0;
        float f;
        segment(t, t0, f);
        Box2 b = keyBox[t0];
        if (moving) {
            const Box2& b1 = keyBox[t0 + 1];
            b.min += (b1.min - b.min) * f;
            b.max += (b1.max - b.max) * f;
        }
        return b;
    };
    // The lens moves a point at depth z by cocScale(z) * lens, monotonic in z: a box at
    // lens position (lx, ly) lies between the shifts at the nearest and farthest depth.
    auto shiftByLens = [&](Box2& b, float lx, float ly) {
        float dx0 = cocLo * lx, dx1 = cocHi * lx;
        float dy0 = cocLo * ly * cocAspect, dy1 = cocHi * ly * cocAspect;
        b.min += Vec2(std::min(dx0, dx1), std::min(dy0, dy1));
        b.max += Vec2(std::max(dx0, dx1), std::max(dy0, dy1));
    };
    // The exact test of sample s against the micropolygon, and its hit.
    // A sample to test: where it is, when, and through which part of the lens.
    // zNear: its nearest opaque depth so far, from the caller's copy (the scans' arrays keep
    // one beside the positions: samples_ itself is a cache miss away).
    struct Probe {
        float x, y, time, lensX, lensY, zNear;
    };
    // `bounded`: the caller has tested the sample against the bound at its own time.
    auto test = [&](size_t s, const Probe& S, bool bounded) {
        if (!fixed) {
            if (!bounded && T <= kMaxKeyBoxes) {
                Box2 at = boxAt(S.time);
                if (dof) shiftByLens(at, S.lensX, S.lensY);
                if (S.x < at.min.x || S.x > at.max.x || S.y < at.min.y || S.y > at.max.y) return;
            }
            // Vertices at the sample's time, moved by its lens position.
            if (!moving) {
                // Depth of field alone: each vertex's blur was worked out once.
                const float ly = S.lensY * cocAspect;
                for (int c = 0; c < 4; ++c)
                    P[c] = Vec3(still[c].x + stillCoc[c] * S.lensX, still[c].y + stillCoc[c] * ly,
                                still[c].z);
            } else {
                size_t t0;
                float f;
                segment(S.time, t0, f);
                for (int c = 0; c < 4; ++c) {
                    Vec3 a = g.pos[t0 * nverts + v[c]];
                    a += (g.pos[(t0 + 1) * nverts + v[c]] - a) * f;
                    if (dof) {
                        float coc = camera_.cocScale(a.z);
                        a.x += coc * S.lensX;
                        a.y += coc * S.lensY * cocAspect;
                    }
                    P[c] = a;
                }
            }
            tri[0].set(Vec2(P[0]), Vec2(P[1]), Vec2(P[3]));
        }
        ++stats.sampleTests;
        float w0, w1, w2;
        int which = -1;
        if (tri[0].valid() && tri[0].inside(S.x, S.y, w0, w1, w2)) {
            which = 0;
        } else {
            // The second triangle only when the first misses (moving: set up per sample).
            if (!fixed) tri[1].set(Vec2(P[0]), Vec2(P[3]), Vec2(P[2]));
            if (tri[1].valid() && tri[1].inside(S.x, S.y, w0, w1, w2)) which = 1;
        }
        if (which < 0) return;
        static const int kTriangleCorners[2][3] = {{0, 1, 3}, {0, 3, 2}};
        const int* ids = kTriangleCorners[which];
        float z = w0 * P[ids[0]].z + w1 * P[ids[1]].z + w2 * P[ids[2]].z;
        if (z < camera_.hither() || z > camera_.yon()) return;
        if (!g.disk.empty()) {
            Vec2 d = w0 * g.disk[v[ids[0]]] + w1 * g.disk[v[ids[1]]] + w2 * g.disk[v[ids[2]]];
            if (glm::dot(d, d) > 1) return;
        }
        if (g.trim) {
            Vec2 uv = w0 * g.uv[v[ids[0]]] + w1 * g.uv[v[ids[1]]] + w2 * g.uv[v[ids[2]]];
            if (g.trim->trimmed(uv.x, uv.y)) return;
        }
        if (z >= S.zNear) {
            // Behind the nearest opaque hit: only the second depth may care.
            if (trackSecond_ && z < info_[s].z2 && g.opaque) info_[s].z2 = z;
            return;
        }
        ++stats.sampleHits;
        Vec3 C = flatC, O = flatO;
        if (g.smooth) {
            C = w0 * g.C[v[ids[0]]] + w1 * g.C[v[ids[1]]] + w2 * g.C[v[ids[2]]];
            // An opaque grid stays exactly opaque (weights summing to 1 - 1e-7 would let what
            // lies behind show through).
            O = g.opaque ? Vec3(1.0f)
                         : w0 * g.O[v[ids[0]]] + w1 * g.O[v[ids[1]]] + w2 * g.O[v[ids[2]]];
        }
        if (aovSize_) {
            for (int a = 0; a < aovSize_; ++a) {
                // AOVs are interpolated smoothly: they are data, not colour.
                aovValue[size_t(a)] = w0 * g.aov[v[ids[0]] * size_t(aovSize_) + size_t(a)] +
                                      w1 * g.aov[v[ids[1]] * size_t(aovSize_) + size_t(a)] +
                                      w2 * g.aov[v[ids[2]] * size_t(aovSize_) + size_t(a)];
            }
        }
        hit(s, z, C, O, g.matte, aovValue.data(), g.csg, mpBack);
    };
    // Pixels of the sample region that box b touches; false if none.
    auto pixelRange = [&](const Box2& b, int& px0, int& py0, int& px1, int& py1) {
        px0 = std::max(sx0_, int(std::floor(b.min.x)));
        py0 = std::max(sy0_, int(std::floor(b.min.y)));
        px1 = std::min(sx1_ - 1, int(std::floor(b.max.x)));
        py1 = std::min(sy1_ - 1, int(std::floor(b.max.y)));
        return px0 <= px1 && py0 <= py1;
    };

    // Blocks of micropolygons whose bound misses this bucket's samples are skipped whole.
    const bool blocks = !g.blockBound.empty();
    const int B = blocks ? ShadedGrid::kBlock : std::max(g.nu, g.nv);
    const int blocksU = blocks ? g.blocksU : 1, blocksV = blocks ? g.blocksV : 1;
    const Box2 sampled{Vec2(float(sx0_), float(sy0_)), Vec2(float(sx1_), float(sy1_))};
    for (int bj = 0; bj < blocksV; ++bj)
        for (int bi = 0; bi < blocksU; ++bi) {
            if (blocks) {
                const Box2& bb = g.blockBound[size_t(bj) * size_t(blocksU) + size_t(bi)];
                if (bb.empty() || !bb.overlaps(sampled)) continue;
                int bx0, by0, bx1, by1;
                if (!pixelRange(bb, bx0, by0, bx1, by1)) continue;
                if (hiddenBehind(bx0, by0, bx1, by1,
                                 g.blockZmin[size_t(bj) * size_t(blocksU) + size_t(bi)])) {
                    ++stats.culledBlocks;
                    continue;
                }
            }
            for (int j = bj * B; j < std::min(g.nv, (bj + 1) * B); ++j) {
                for (int i = bi * B; i < std::min(g.nu, (bi + 1) * B); ++i) {
                    size_t mp = size_t(j) * size_t(g.nu) + size_t(i);
                    if (!g.skip.empty() && g.skip[mp]) continue;
                    mpBack = !g.back.empty() && g.back[mp];
                    for (int c = 0; c < 4; ++c)
                        v[c] = size_t(j + corner[c][1]) * size_t(nx) + size_t(i + corner[c][0]);
                    ++stats.micropolygons;
                    // Raster bound over the shutter and the lens; per motion key for quick
                    // rejection.
                    Box2 box;
                    zlo = kInfinity;
                    zhi = -kInfinity;
                    for (size_t t = 0; t < T; ++t) {
                        Box2 kb;
                        for (int c = 0; c < 4; ++c) {
                            const Vec3& p = g.pos[t * nverts + v[c]];
                            kb.extend(Vec2(p));
                            zlo = std::min(zlo, p.z);
                            zhi = std::max(zhi, p.z);
                        }
                        if (t < kMaxKeyBoxes) keyBox[t] = kb;
                        box.extend(kb);
                    }
                    Vec2 lensPad(0.0f);
                    if (dof) {
                        cocLo = camera_.cocScale(std::max(zlo, camera_.hither()));
                        cocHi = camera_.cocScale(std::max(zhi, camera_.hither()));
                        float r = camera_.maxCoc(zlo, zhi);
                        lensPad = Vec2(r, r * cocAspect);
                        box.min -= lensPad;
                        box.max += lensPad;
                    }
                    int px0, py0, px1, py1;
                    if (!pixelRange(box, px0, py0, px1, py1)) continue;
                    if (hiddenBehind(px0, py0, px1, py1, zlo)) continue;
                    // Samples whose nearest opaque hit is nearer than all of the micropolygon
                    // are done with it (unless the midpoint depth filter wants second depths).
                    const float zCut = trackSecond_ ? -kInfinity : zlo;
                    // Depth of field visits lens strata unless motion moves the micropolygon
                    // farther than the lens does (then time strata, with the whole lens's reach).
                    bool useLens = false;
                    if (dof && spp_ > 1) {
                        float motion = 0;
                        for (size_t t = 1; t < std::min(T, kMaxKeyBoxes); ++t)
                            motion = std::max(motion, glm::length(keyBox[t].min - keyBox[0].min));
                        useLens = !byStratum || 2.0f * lensPad.x > motion;
                    }
                    // Flat shading: the micropolygon's average.
                    if (!g.smooth) {
                        flatC = flatO = Vec3(0.0f);
                        for (int c = 0; c < 4; ++c) {
                            flatC += g.C[v[c]];
                            flatO += g.O[v[c]];
                        }
                        flatC *= 0.25f;
                        flatO *= 0.25f;
                    }
                    if (fixed) {
                        for (int c = 0; c < 4; ++c) P[c] = g.pos[v[c]];
                        tri[0].set(Vec2(P[0]), Vec2(P[1]), Vec2(P[3]));
                        tri[1].set(Vec2(P[0]), Vec2(P[3]), Vec2(P[2]));
                    } else if (!moving) {
                        for (int c = 0; c < 4; ++c) {
                            still[c] = g.pos[v[c]];
                            stillCoc[c] = camera_.cocScale(still[c].z);
                        }
                    }
                    if (useLens) {
                        // Depth of field: one lens stratum at a time, each pixel's sample of that
                        // stratum against the bound moved by the stratum's part of the lens (the
                        // shift is bilinear in the lens position and cocScale, so its extremes are
                        // at the corners).
                        Box2 base = box;
                        base.min += lensPad;
                        base.max -= lensPad;
                        const LensScan scan{byLens_.x.data(),
                                            byLens_.y.data(),
                                            byLens_.z.data(),
                                            byLens_.lensX.data(),
                                            byLens_.lensY.data(),
                                            base,
                                            cocLo,
                                            cocHi,
                                            cocAspect,
                                            zCut};
                        size_t lensCount = 0;
                        for (int lk = 0; lk < spp_; ++lk) {
                            const Box2& L = lensCell_[size_t(lk)];
                            float sx[4] = {cocLo * L.min.x, cocLo * L.max.x, cocHi * L.min.x,
                                           cocHi * L.max.x};
                            float sy[4] = {cocLo * L.min.y, cocLo * L.max.y, cocHi * L.min.y,
                                           cocHi * L.max.y};
                            Box2 sb = base;
                            sb.min += Vec2(*std::min_element(sx, sx + 4),
                                           *std::min_element(sy, sy + 4) * cocAspect);
                            sb.max += Vec2(*std::max_element(sx, sx + 4),
                                           *std::max_element(sy, sy + 4) * cocAspect);
                            int qx0, qy0, qx1, qy1;
                            if (!pixelRange(sb, qx0, qy0, qx1, qy1)) continue;
                            const size_t first = size_t(lk) * pixelCount_;
                            // The bound moved by each sample's own lens position.
                            const size_t need = size_t(qy1 - qy0 + 1) * size_t(qx1 - qx0 + 8);
                            if (lensHits_.size() < lensCount + need)
                                lensHits_.resize(lensCount + need);
                            uint32_t* out = lensHits_.data() + lensCount;
                            for (int py = qy0; py <= qy1; ++py)
                                out = scan.row(
                                    first + size_t(py - sy0_) * size_t(width) + size_t(qx0 - sx0_),
                                    qx1 - qx0 + 1, out);
                            lensCount = size_t(out - lensHits_.data());
                        }
                        // Each sample is in one stratum: the order of the tests is free.
                        const StrataSamples& L4 = byLens_;
                        for (size_t h = 0; h < lensCount; ++h) {
                            const uint32_t i = lensHits_[h];
                            if (h + 8 < lensCount) {
                                // What a hit writes, a few tests ahead (each is in another
                                // pixel's block: a cache miss).
                                const uint32_t ahead = L4.sample[lensHits_[h + 8]];
                                __builtin_prefetch(&samples_[ahead]);
                                __builtin_prefetch(&info_[ahead]);
                            }
                            test(L4.sample[i],
                                 Probe{L4.x[i], L4.y[i], L4.time[i], L4.lensX[i], L4.lensY[i],
                                       L4.z[i]},
                                 !moving);
                        }
                        continue;
                    }
                    if (byStratum) {
                        // Only the strata of the times at which the bound is over this bucket's
                        // samples: along each motion segment the bound's sides move linearly, so
                        // that is an interval of the segment, found side by side.
                        float tFirst = kInfinity, tLast = -kInfinity;
                        const Box2 region{Vec2(float(sx0_), float(sy0_)) - lensPad,
                                          Vec2(float(sx1_), float(sy1_)) + lensPad};
                        for (size_t t = 0; t + 1 < T; ++t) {
                            const Box2 &a = keyBox[t], &b = keyBox[t + 1];
                            float lo = 0, hi = 1;
                            // Keep f where lerp(a.max, b.max, f) >= region.min and lerp(a.min,
                            // b.min, f) <= region.max.
                            auto keep = [&](float v0, float v1, float limit, bool above) {
                                // above: v(f) >= limit; else v(f) <= limit.
                                float d = v1 - v0;
                                float g = v0 - limit;
                                if (!above) {
                                    d = -d;
                                    g = -g;
                                }
                                // g + d f >= 0
                                if (d == 0) {
                                    if (g < 0) hi = -1;
                                } else if (d > 0) {
                                    lo = std::max(lo, -g / d);
                                } else {
                                    hi = std::min(hi, -g / d);
                                }
                            };
                            keep(a.max.x, b.max.x, region.min.x, true);
                            keep(a.max.y, b.max.y, region.min.y, true);
                            keep(a.min.x, b.min.x, region.max.x, false);
                            keep(a.min.y, b.min.y, region.max.y, false);
                            if (lo > hi) continue;
                            float t0 = g.times[t], t1 = g.times[t + 1];
                            // The first and last segments reach out over the rest of the shutter.
                            float ta = t == 0 && lo <= 0 ? -kInfinity : t0 + (t1 - t0) * lo;
                            float tb = t + 2 == T && hi >= 1 ? kInfinity : t0 + (t1 - t0) * hi;
                            tFirst = std::min(tFirst, ta);
                            tLast = std::max(tLast, tb);
                        }
                        if (!(tFirst <= tLast)) continue;
                        int st0 = 0, st1 = spp_ - 1;
                        if (span > 0) {
                            // A little slack for rounding at the strata edges.
                            float s0 = (tFirst - open) / span * float(spp_),
                                  s1 = (tLast - open) / span * float(spp_);
                            st0 = s0 <= 0 ? 0
                                          : int(std::min(float(spp_ - 1), std::floor(s0 - 1e-3f)));
                            st1 = s1 >= float(spp_) ? spp_ - 1
                                                    : std::max(0, int(std::floor(s1 + 1e-3f)));
                            st0 = std::max(0, st0);
                            st1 = std::min(spp_ - 1, st1);
                        }
                        // One motion segment (the common case): the bound at a time is a blend.
                        const bool linear = T == 2;
                        const float t0 = g.times[0],
                                    invSpan = T == 2 && g.times[1] > g.times[0]
                                                  ? 1.0f / (g.times[1] - g.times[0])
                                                  : 0.0f;
                        const Box2& k0 = keyBox[0];
                        const Vec2 dMin = keyBox[1].min - keyBox[0].min,
                                   dMax = keyBox[1].max - keyBox[0].max;
                        const Vec2 linLo = k0.min - lensPad, linHi = k0.max + lensPad;
                        for (int st = st0; st <= st1; ++st) {
                            // The bound over the stratum's interval: the ends, and any key between.
                            float ta = open + span * float(st) / float(spp_);
                            float tb = open + span * float(st + 1) / float(spp_);
                            Box2 sb = boxAt(ta);
                            sb.extend(boxAt(tb));
                            for (size_t t = 0; t < T; ++t)
                                if (g.times[t] > ta && g.times[t] < tb) sb.extend(keyBox[t]);
                            sb.min -= lensPad;
                            sb.max += lensPad;
                            int qx0, qy0, qx1, qy1;
                            if (!pixelRange(sb, qx0, qy0, qx1, qy1)) continue;
                            const StrataSamples& S4 = byStratum_;
                            const size_t first = size_t(st) * pixelCount_;
                            auto visit = [&](size_t i) {
                                const uint32_t s = S4.sample[i];
                                test(
                                    s,
                                    Probe{S4.x[i], S4.y[i], S4.time[i], dof ? info_[s].lensX : 0.0f,
                                          dof ? info_[s].lensY : 0.0f, S4.z[i]},
                                    linear && !dof);
                            };
                            for (int py = qy0; py <= qy1; ++py) {
                                const size_t row = first + size_t(py - sy0_) * size_t(width) +
                                                   size_t(qx0 - sx0_);
                                if (linear) {
                                    // The bound at each sample's own time.
                                    visitRow(row, qx1 - qx0 + 1,
                                             [&](size_t i) {
                                                 return linearInside(S4, i, linLo, linHi, dMin,
                                                                     dMax, t0, invSpan, zCut);
                                             },
                                             visit);
                                } else {
                                    visitRow(row, qx1 - qx0 + 1,
                                             [&](size_t i) { return boxInside(S4, i, sb, zCut); },
                                             visit);
                                }
                            }
                        }
                        continue;
                    }
                    if (fixed) {
                        // Sample k = j xs + i of a pixel lies in its cell (i, j) of xs x ys: visit
                        // only the cells the bound touches.
                        int cx0 =
                            std::max(0, int(std::floor((box.min.x - float(sx0_)) * float(xs_))));
                        int cy0 =
                            std::max(0, int(std::floor((box.min.y - float(sy0_)) * float(ys_))));
                        int cx1 = std::min(width * xs_ - 1,
                                           int(std::floor((box.max.x - float(sx0_)) * float(xs_))));
                        int cy1 = std::min((sy1_ - sy0_) * ys_ - 1,
                                           int(std::floor((box.max.y - float(sy0_)) * float(ys_))));
                        const int px0c = cx0 / xs_, i0c = cx0 % xs_;
                        for (int cy = cy0; cy <= cy1; ++cy) {
                            size_t rowBase = size_t(cy / ys_) * size_t(width);
                            int kRow = (cy % ys_) * xs_;
                            // Cells left to right: pixel px, column i within it.
                            int px = px0c, i = i0c;
                            for (int cx = cx0; cx <= cx1; ++cx) {
                                size_t s = (rowBase + size_t(px)) * size_t(spp_) + size_t(kRow + i);
                                if (++i == xs_) {
                                    i = 0;
                                    ++px;
                                }
                                const Sample& S = samples_[s];
                                bool in = (S.x >= box.min.x) & (S.x <= box.max.x) &
                                          (S.y >= box.min.y) & (S.y <= box.max.y) & (S.z > zCut);
                                if (!in) continue;
                                test(s, Probe{S.x, S.y, 0.0f, 0.0f, 0.0f, S.z}, true);
                            }
                        }
                        continue;
                    }
                    for (int py = py0; py <= py1; ++py) {
                        for (int px = px0; px <= px1; ++px) {
                            size_t base = (size_t(py - sy0_) * size_t(width) + size_t(px - sx0_)) *
                                          size_t(spp_);
                            for (int k = 0; k < spp_; ++k) {
                                const Sample& S = samples_[base + size_t(k)];
                                if (!(S.z > zCut)) continue;  // hidden already
                                const SampleInfo& I = info_[base + size_t(k)];
                                test(base + size_t(k),
                                     Probe{S.x, S.y, S.time, I.lensX, I.lensY, S.z}, false);
                            }
                        }
                    }
                }
            }
        }
}

}  // namespace reyes
