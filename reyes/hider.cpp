#include "hider.h"

#include "reyes/nurbs.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <numeric>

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
    float r, phi;
    if (std::fabs(a) > std::fabs(b)) {
        r = a;
        phi = (kPi / 4) * (b / a);
    } else {
        r = b;
        phi = (kPi / 2) - (kPi / 4) * (a / b);
    }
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
    Edge e0, e1, e2;  // opposite v0, v1, v2: (v1,v2), (v2,v0), (v0,v1)
    float orient = 0; // sign of the area; 0: degenerate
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

}  // namespace

SampleBuffer::SampleBuffer(const Camera& camera, int x0, int y0, int x1, int y1, int margin,
                           int xs, int ys, bool jitter, int aovSize, uint32_t seed)
    : camera_(camera), x0_(x0), y0_(y0), x1_(x1), y1_(y1), margin_(margin), xs_(std::max(1, xs)),
      ys_(std::max(1, ys)), aovSize_(aovSize) {
    spp_ = xs_ * ys_;
    sx0_ = x0 - margin;
    sy0_ = y0 - margin;
    sx1_ = x1 + margin;
    sy1_ = y1 + margin;
    size_t pixels = size_t(sx1_ - sx0_) * size_t(sy1_ - sy0_);
    samples_.resize(pixels * size_t(spp_));
    aov_.assign(samples_.size() * size_t(aovSize_), 0.0f);
    layers_.resize(samples_.size());
    float open = camera.shutterOpen(), span = camera.shutterClose() - camera.shutterOpen();
    std::vector<int> timePerm(static_cast<size_t>(spp_)), lensPerm(static_cast<size_t>(spp_));
    for (int py = sy0_; py < sy1_; ++py) {
        for (int px = sx0_; px < sx1_; ++px) {
            // Stratified positions; times and lens positions stratified too, with strata
            // shuffled per pixel so that position, time and lens are not correlated.
            Pcg rng(uint64_t(uint32_t(px)) * 0x9e3779b97f4a7c15ull ^ (uint64_t(uint32_t(py)) << 32) ^ seed,
                    0x5851f42d4c957f2dull);
            std::iota(timePerm.begin(), timePerm.end(), 0);
            std::iota(lensPerm.begin(), lensPerm.end(), 0);
            for (int i = spp_ - 1; i > 0; --i) {
                std::swap(timePerm[size_t(i)], timePerm[rng.next() % uint32_t(i + 1)]);
                std::swap(lensPerm[size_t(i)], lensPerm[rng.next() % uint32_t(i + 1)]);
            }
            Sample* s = &samples_[(size_t(py - sy0_) * size_t(sx1_ - sx0_) + size_t(px - sx0_)) *
                                  size_t(spp_)];
            for (int j = 0; j < ys_; ++j) {
                for (int i = 0; i < xs_; ++i) {
                    int k = j * xs_ + i;
                    float jx = jitter ? rng.uniform() : 0.5f, jy = jitter ? rng.uniform() : 0.5f;
                    s[k].x = float(px) + (float(i) + jx) / float(xs_);
                    s[k].y = float(py) + (float(j) + jy) / float(ys_);
                    float jt = jitter ? rng.uniform() : 0.5f;
                    s[k].time = open + span * (float(timePerm[size_t(k)]) + jt) / float(spp_);
                    int lk = lensPerm[size_t(k)];
                    float lu = (float(lk % xs_) + (jitter ? rng.uniform() : 0.5f)) / float(xs_);
                    float lv = (float(lk / xs_) + (jitter ? rng.uniform() : 0.5f)) / float(ys_);
                    squareToDisk(lu, lv, s[k].lensX, s[k].lensY);
                }
            }
        }
    }
}

void SampleBuffer::hit(size_t s, float z, const Vec3& C, const Vec3& O, bool matte,
                       const float* aov) {
    Sample& S = samples_[s];
    if (z >= S.z) return;
    if (O.x >= 1 && O.y >= 1 && O.z >= 1) {
        S.z2 = S.z;
        S.z = z;
        S.C = C;
        S.matte = matte;
        S.hit = true;
        if (aovSize_) std::copy(aov, aov + aovSize_, &aov_[s * size_t(aovSize_)]);
        return;
    }
    Layer l{z, C, O, matte, uint32_t(layerAov_.size())};
    if (aovSize_) layerAov_.insert(layerAov_.end(), aov, aov + aovSize_);
    layers_[s].push_back(l);
}

void SampleBuffer::sample(const ShadedGrid& g, HiderStats& stats) {
    const int nx = g.nu + 1;
    const size_t nverts = g.count();
    const size_t T = g.times.size();
    const bool moving = T > 1;
    const bool dof = camera_.depthOfField();
    const float cocAspect = camera_.cocAspect();
    const int width = sx1_ - sx0_;
    std::vector<float> aovValue(static_cast<size_t>(aovSize_));
    Vec3 P[4];
    Triangle tri[2];
    const int corner[4][2] = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
    for (int j = 0; j < g.nv; ++j) {
        for (int i = 0; i < g.nu; ++i) {
            size_t mp = size_t(j) * size_t(g.nu) + size_t(i);
            if (!g.skip.empty() && g.skip[mp]) continue;
            size_t v[4];
            for (int c = 0; c < 4; ++c) v[c] = size_t(j + corner[c][1]) * size_t(nx) + size_t(i + corner[c][0]);
            ++stats.micropolygons;
            // Raster bound over the shutter and the lens.
            Box2 box;
            float zlo = kInfinity, zhi = -kInfinity;
            for (size_t t = 0; t < T; ++t)
                for (int c = 0; c < 4; ++c) {
                    const Vec3& p = g.pos[t * nverts + v[c]];
                    box.extend(Vec2(p));
                    zlo = std::min(zlo, p.z);
                    zhi = std::max(zhi, p.z);
                }
            if (dof) {
                float r = camera_.maxCoc(zlo, zhi);
                box.min -= Vec2(r, r * cocAspect);
                box.max += Vec2(r, r * cocAspect);
            }
            int px0 = std::max(sx0_, int(std::floor(box.min.x)));
            int py0 = std::max(sy0_, int(std::floor(box.min.y)));
            int px1 = std::min(sx1_ - 1, int(std::floor(box.max.x)));
            int py1 = std::min(sy1_ - 1, int(std::floor(box.max.y)));
            if (px0 > px1 || py0 > py1) continue;
            // Flat shading: the micropolygon's average.
            Vec3 flatC(0.0f), flatO(0.0f);
            if (!g.smooth) {
                for (int c = 0; c < 4; ++c) {
                    flatC += g.C[v[c]];
                    flatO += g.O[v[c]];
                }
                flatC *= 0.25f;
                flatO *= 0.25f;
            }
            bool fixed = !moving && !dof;
            if (fixed) {
                for (int c = 0; c < 4; ++c) P[c] = g.pos[v[c]];
                tri[0].set(Vec2(P[0]), Vec2(P[1]), Vec2(P[3]));
                tri[1].set(Vec2(P[0]), Vec2(P[3]), Vec2(P[2]));
            }
            for (int py = py0; py <= py1; ++py) {
                for (int px = px0; px <= px1; ++px) {
                    size_t base = (size_t(py - sy0_) * size_t(width) + size_t(px - sx0_)) * size_t(spp_);
                    for (int k = 0; k < spp_; ++k) {
                        size_t s = base + size_t(k);
                        const Sample& S = samples_[s];
                        if (!fixed) {
                            // Vertices at the sample's time, moved by its lens position.
                            size_t t0 = 0;
                            float f = 0;
                            if (moving) {
                                if (S.time <= g.times.front()) t0 = 0, f = 0;
                                else if (S.time >= g.times.back()) t0 = T - 2, f = 1;
                                else {
                                    t0 = size_t(std::upper_bound(g.times.begin(), g.times.end(), S.time) -
                                                g.times.begin()) - 1;
                                    t0 = std::min(t0, T - 2);
                                    f = (S.time - g.times[t0]) / (g.times[t0 + 1] - g.times[t0]);
                                }
                            }
                            for (int c = 0; c < 4; ++c) {
                                Vec3 a = g.pos[t0 * nverts + v[c]];
                                if (moving) a += (g.pos[(t0 + 1) * nverts + v[c]] - a) * f;
                                if (dof) {
                                    float coc = camera_.cocScale(a.z);
                                    a.x += coc * S.lensX;
                                    a.y += coc * S.lensY * cocAspect;
                                }
                                P[c] = a;
                            }
                            tri[0].set(Vec2(P[0]), Vec2(P[1]), Vec2(P[3]));
                            tri[1].set(Vec2(P[0]), Vec2(P[3]), Vec2(P[2]));
                        }
                        ++stats.sampleTests;
                        float w0, w1, w2;
                        int which = -1;
                        if (tri[0].valid() && tri[0].inside(S.x, S.y, w0, w1, w2)) which = 0;
                        else if (tri[1].valid() && tri[1].inside(S.x, S.y, w0, w1, w2)) which = 1;
                        if (which < 0) continue;
                        static const int kTriangleCorners[2][3] = {{0, 1, 3}, {0, 3, 2}};
                        const int* ids = kTriangleCorners[which];
                        float z = w0 * P[ids[0]].z + w1 * P[ids[1]].z + w2 * P[ids[2]].z;
                        if (z < camera_.hither() || z > camera_.yon()) continue;
                        if (!g.disk.empty()) {
                            Vec2 d = w0 * g.disk[v[ids[0]]] + w1 * g.disk[v[ids[1]]] + w2 * g.disk[v[ids[2]]];
                            if (glm::dot(d, d) > 1) continue;
                        }
                        if (g.trim) {
                            Vec2 uv = w0 * g.uv[v[ids[0]]] + w1 * g.uv[v[ids[1]]] + w2 * g.uv[v[ids[2]]];
                            if (g.trim->trimmed(uv.x, uv.y)) continue;
                        }
                        if (z >= S.z) {
                            // Behind the nearest opaque hit: only the second depth may care.
                            if (trackSecond_ && z < S.z2 && flatO.x >= 1 && g.opaque) samples_[s].z2 = z;
                            continue;
                        }
                        ++stats.sampleHits;
                        Vec3 C = flatC, O = flatO;
                        if (g.smooth) {
                            C = w0 * g.C[v[ids[0]]] + w1 * g.C[v[ids[1]]] + w2 * g.C[v[ids[2]]];
                            O = w0 * g.O[v[ids[0]]] + w1 * g.O[v[ids[1]]] + w2 * g.O[v[ids[2]]];
                        }
                        if (aovSize_) {
                            for (int a = 0; a < aovSize_; ++a) {
                                // AOVs are interpolated smoothly: they are data, not colour.
                                aovValue[size_t(a)] =
                                    w0 * g.aov[v[ids[0]] * size_t(aovSize_) + size_t(a)] +
                                    w1 * g.aov[v[ids[1]] * size_t(aovSize_) + size_t(a)] +
                                    w2 * g.aov[v[ids[2]] * size_t(aovSize_) + size_t(a)];
                            }
                        }
                        hit(s, z, C, O, g.matte, aovValue.data());
                    }
                }
            }
        }
    }
}

void SampleBuffer::composite(size_t s, Vec3& C, float& alpha, float* aov) const {
    const Sample& S = samples_[s];
    C = Vec3(0.0f);
    alpha = 0;
    for (int a = 0; a < aovSize_; ++a) aov[a] = 0;
    Vec3 T(1.0f);
    float Ta = 1;
    auto layers = layers_[s];
    if (!layers.empty()) {
        std::sort(layers.begin(), layers.end(), [](const Layer& a, const Layer& b) { return a.z < b.z; });
        for (const Layer& l : layers) {
            if (l.z >= S.z) break;
            float o = (l.O.x + l.O.y + l.O.z) / 3.0f;
            if (!l.matte) {
                C += T * l.C;  // Ci is premultiplied by Oi
                alpha += Ta * o;
                for (int a = 0; a < aovSize_; ++a) aov[a] += Ta * o * layerAov_[l.aov + uint32_t(a)];
            }
            T *= Vec3(1.0f) - l.O;
            Ta *= 1 - o;
        }
    }
    if (S.hit && !S.matte) {
        C += T * S.C;
        alpha += Ta;
        for (int a = 0; a < aovSize_; ++a) aov[a] += Ta * aov_[s * size_t(aovSize_) + size_t(a)];
    }
}

void SampleBuffer::resolve(const PixelFilter& filter, DepthFilter depth,
                           std::vector<float>& out) const {
    const int width = sx1_ - sx0_, height = sy1_ - sy0_;
    const int stride = 5 + aovSize_;
    // Composite every sample once.
    std::vector<float> value(samples_.size() * size_t(4 + aovSize_));
    for (size_t s = 0; s < samples_.size(); ++s) {
        float* v = &value[s * size_t(4 + aovSize_)];
        Vec3 C;
        float a;
        composite(s, C, a, v + 4);
        v[0] = C.x;
        v[1] = C.y;
        v[2] = C.z;
        v[3] = a;
    }
    out.assign(size_t(x1_ - x0_) * size_t(y1_ - y0_) * size_t(stride), 0.0f);
    int rx = std::min(margin_, int(std::ceil(0.5f * filter.xwidth() - 0.5f)) + 1);
    int ry = std::min(margin_, int(std::ceil(0.5f * filter.ywidth() - 0.5f)) + 1);
    std::vector<double> acc(size_t(4 + aovSize_));
    for (int y = y0_; y < y1_; ++y) {
        for (int x = x0_; x < x1_; ++x) {
            std::fill(acc.begin(), acc.end(), 0.0);
            double wsum = 0;
            float cx = float(x) + 0.5f, cy = float(y) + 0.5f;
            for (int qy = std::max(sy0_, y - ry); qy <= std::min(sy1_ - 1, y + ry); ++qy) {
                for (int qx = std::max(sx0_, x - rx); qx <= std::min(sx1_ - 1, x + rx); ++qx) {
                    size_t base = (size_t(qy - sy0_) * size_t(width) + size_t(qx - sx0_)) * size_t(spp_);
                    for (int k = 0; k < spp_; ++k) {
                        const Sample& S = samples_[base + size_t(k)];
                        float w = filter(S.x - cx, S.y - cy);
                        if (w == 0) continue;
                        const float* v = &value[(base + size_t(k)) * size_t(4 + aovSize_)];
                        for (size_t c = 0; c < acc.size(); ++c) acc[c] += double(w) * v[c];
                        wsum += w;
                    }
                }
            }
            float* o = &out[(size_t(y - y0_) * size_t(x1_ - x0_) + size_t(x - x0_)) * size_t(stride)];
            if (wsum != 0) {
                for (int c = 0; c < 4; ++c) o[c] = float(acc[size_t(c)] / wsum);
                for (int a = 0; a < aovSize_; ++a) o[5 + a] = float(acc[size_t(4 + a)] / wsum);
            }
            // Depth: the depth filter over this pixel's own samples that hit something opaque.
            size_t base = (size_t(y - sy0_) * size_t(width) + size_t(x - sx0_)) * size_t(spp_);
            float zmin = kInfinity, zmax = -kInfinity, mid = kInfinity;
            double zsum = 0;
            int hits = 0;
            for (int k = 0; k < spp_; ++k) {
                const Sample& S = samples_[base + size_t(k)];
                if (!S.hit) continue;
                zmin = std::min(zmin, S.z);
                zmax = std::max(zmax, S.z);
                zsum += S.z;
                // Midpoint (for shadow maps): halfway between the two nearest surfaces.
                mid = std::min(mid, S.z2 < kInfinity ? 0.5f * (S.z + S.z2) : S.z);
                ++hits;
            }
            float z = FLT_MAX;
            if (hits) {
                switch (depth) {
                    case DepthFilter::Min: z = zmin; break;
                    case DepthFilter::Max: z = zmax; break;
                    case DepthFilter::Average: z = float(zsum / hits); break;
                    case DepthFilter::Midpoint: z = mid; break;
                }
            }
            o[4] = z;
        }
    }
    (void)height;
}

}  // namespace reyes
