// The hider's second half: CSG inside-ness, compositing a sample's layers, and filtering
// the samples into pixels.
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <numeric>
#include <type_traits>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "reyes/frame.h"
#include "reyes/geometry/nurbs.h"
#include "reyes/hider.h"

namespace reyes {

void SampleBuffer::setCsg(const std::vector<CsgNode>* tree) {
    csg_ = tree && !tree->empty() ? tree : nullptr;
    csgRoot_.clear();
    if (!csg_) return;
    csgRoot_.resize(csg_->size());
    for (size_t i = 0; i < csg_->size(); ++i) {
        int r = int(i);
        while ((*csg_)[size_t(r)].parent >= 0) r = (*csg_)[size_t(r)].parent;
        csgRoot_[i] = r;
    }
}

bool SampleBuffer::insideCsg(int node) const {
    const CsgNode& n = (*csg_)[size_t(node)];
    switch (n.op) {
        case CsgNode::Op::Primitive:
            return csgInside_[size_t(node)] != 0;
        case CsgNode::Op::Union:
            for (int c : n.children)
                if (insideCsg(c)) return true;
            return false;
        case CsgNode::Op::Intersection:
            for (int c : n.children)
                if (!insideCsg(c)) return false;
            return !n.children.empty();
        case CsgNode::Op::Difference:
            if (n.children.empty() || !insideCsg(n.children[0])) return false;
            for (size_t c = 1; c < n.children.size(); ++c)
                if (insideCsg(n.children[c])) return false;
            return true;
    }
    return false;
}

void SampleBuffer::composite(size_t s, Vec3& C, float& alpha, float* aov) const {
    const Sample& S = samples_[s];
    const SampleInfo& I = info_[s];
    C = Vec3(0.0f);
    alpha = 0;
    for (int a = 0; a < aovSize_; ++a) aov[a] = 0;
    Vec3 T(1.0f);
    float Ta = 1;
    std::vector<Layer>& layers = compositeLayers_;
    layers.clear();
    for (uint32_t l = firstLayer_[s]; l != kNoLayer; l = layers_[l].next)
        layers.push_back(layers_[l]);
    if (!layers.empty()) {
        std::sort(layers.begin(), layers.end(),
                  [](const Layer& a, const Layer& b) { return a.z < b.z; });
        if (csg_) {
            // Front to back, the ray enters a primitive solid where its surface faces the eye
            // and leaves where it faces away (the eye outside every solid); a surface shows
            // where the composite solid's inside changes.
            bool any = false;
            for (Layer& l : layers) {
                if (l.csg < 0 || size_t(l.csg) >= csg_->size()) continue;
                if (!any) csgInside_.assign(csg_->size(), 0);
                any = true;
                const int root = csgRoot_[size_t(l.csg)];
                const bool before = insideCsg(root);
                csgInside_[size_t(l.csg)] = !l.back;
                l.hidden = before == insideCsg(root);
            }
        }
        for (const Layer& l : layers) {
            if (l.z >= S.z) break;
            if (l.hidden) continue;
            if (l.csg >= 0 && csgDepth_.size() == samples_.size() && l.O.x >= 1 && l.O.y >= 1 &&
                l.O.z >= 1)
                csgDepth_[s] = std::min(csgDepth_[s], l.z);
            float o = (l.O.x + l.O.y + l.O.z) / 3.0f;
            if (!l.matte) {
                C += T * l.C;  // Ci is premultiplied by Oi
                alpha += Ta * o;
                for (int a = 0; a < aovSize_; ++a)
                    aov[a] += Ta * o * layerAov_[l.aov + uint32_t(a)];
            }
            T *= Vec3(1.0f) - l.O;
            Ta *= 1 - o;
        }
    }
    if (I.hit && !I.matte) {
        C += T * I.C;
        alpha += Ta;
        for (int a = 0; a < aovSize_; ++a) aov[a] += Ta * aov_[s * size_t(aovSize_) + size_t(a)];
    }
}

void SampleBuffer::resolve(const PixelFilter& filter, DepthFilter depth,
                           std::vector<float>& out) const {
    const int width = sx1_ - sx0_, height = sy1_ - sy0_;
    const int stride = 5 + aovSize_;
    // Empty pixels are 0 with no depth. Which sample-region pixels something reached: a pixel
    // none of whose neighbours was reached filters to that and is left at it, and a bucket
    // nothing reached (most of an empty sky) skips the filter altogether.
    out.assign(size_t(x1_ - x0_) * size_t(y1_ - y0_) * size_t(stride), 0.0f);
    for (size_t p = 4; p < out.size(); p += size_t(stride)) out[p] = FLT_MAX;
    if (!placed_) return;
    std::vector<uint8_t>& reachedPixel = reachedPixels_;
    reachedPixel.assign(size_t(width) * size_t(height), 0);
    bool reached = csg_ != nullptr;
    for (size_t s = 0; s < samples_.size(); ++s)
        if (info_[s].hit || firstLayer_[s] != kNoLayer) {
            reachedPixel[s / size_t(spp_)] = 1;
            reached = true;
        }
    if (!reached) return;
    // Composite every sample once.
    std::vector<float>& value = resolveValues_;
    value.resize(samples_.size() * size_t(4 + aovSize_));
    if (csg_) csgDepth_.assign(samples_.size(), kInfinity);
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
    // The pixels whose samples can reach pixel x: those overlapping [x + 0.5 - h, x + 0.5 + h]
    // (a weight is 0 only beyond h), floor(h + 0.5) to each side.
    int rx = std::min(margin_, int(std::floor(0.5f * filter.xwidth() + 0.5f)));
    int ry = std::min(margin_, int(std::floor(0.5f * filter.ywidth() + 0.5f)));
    std::vector<double> acc(size_t(4 + aovSize_));
    // A filter that factorizes needs only a row and a column of weights per sample: those
    // for the pixels around it, in x and in y.
    const bool factored = filter.factorizes();
    const int nwx = 2 * rx + 1, nwy = 2 * ry + 1;
    if (factored) {
        weightX_.resize(samples_.size() * size_t(nwx));
        weightY_.resize(samples_.size() * size_t(nwy));
        for (int qy = sy0_; qy < sy1_; ++qy)
            for (int qx = sx0_; qx < sx1_; ++qx) {
                size_t base =
                    (size_t(qy - sy0_) * size_t(width) + size_t(qx - sx0_)) * size_t(spp_);
                for (int k = 0; k < spp_; ++k) {
                    const Sample& S = samples_[base + size_t(k)];
                    for (int d = -rx; d <= rx; ++d)
                        weightX_[(base + size_t(k)) * size_t(nwx) + size_t(d + rx)] =
                            filter.factorX(S.x - (float(qx + d) + 0.5f));
                    for (int d = -ry; d <= ry; ++d)
                        weightY_[(base + size_t(k)) * size_t(nwy) + size_t(d + ry)] =
                            filter.factorY(S.y - (float(qy + d) + 0.5f));
                }
            }
    }
    const size_t nv = size_t(4 + aovSize_);
    const int aovs = aovSize_;
    double* accAov = acc.data();
    sampleWeights_.resize(size_t(spp_));
    auto neighboursReached = [&](int x, int y) {
        for (int qy = std::max(sy0_, y - ry); qy <= std::min(sy1_ - 1, y + ry); ++qy)
            for (int qx = std::max(sx0_, x - rx); qx <= std::min(sx1_ - 1, x + rx); ++qx)
                if (reachedPixel[size_t(qy - sy0_) * size_t(width) + size_t(qx - sx0_)])
                    return true;
        return false;
    };
    // One pixel's filtered RGBA (and AOVs into acc): the loops are instantiated per kind of
    // filter, so that the factored one has no call in it and keeps its sums in registers.
    auto filterPixel = [&](auto factoredTag, int x, int y, float* o) {
        constexpr bool kFactored = decltype(factoredTag)::value;
        // Float sums, RGBA as one SSE register with no branch (a zero weight adds nothing),
        // two chains of sums to hide the adds' latency; each pixel's own sums in a fixed
        // order, so images do not depend on threads.
        // The weights' sums in lanes 0 (even samples) and 1 (odd), added as the colour sums
        // are: a covered pixel's alpha is exactly 1.
        __m128 sum0 = _mm_setzero_ps(), sum1 = _mm_setzero_ps(), wsum4 = _mm_setzero_ps();
        if (aovs) std::fill(acc.begin(), acc.end(), 0.0);
        float cx = float(x) + 0.5f, cy = float(y) + 0.5f;
        for (int qy = std::max(sy0_, y - ry); qy <= std::min(sy1_ - 1, y + ry); ++qy) {
            for (int qx = std::max(sx0_, x - rx); qx <= std::min(sx1_ - 1, x + rx); ++qx) {
                size_t base =
                    (size_t(qy - sy0_) * size_t(width) + size_t(qx - sx0_)) * size_t(spp_);
                const size_t dx = size_t(x - qx + rx), dy = size_t(y - qy + ry);
                const float* v = &value[base * nv];
                // Weights first (the unfactored filter is a call), then the sums.
                float* w = sampleWeights_.data();
                if constexpr (kFactored) {
                    const float* wx = &weightX_[base * size_t(nwx) + dx];
                    const float* wy = &weightY_[base * size_t(nwy) + dy];
                    for (int k = 0; k < spp_; ++k)
                        w[k] = wx[size_t(k) * size_t(nwx)] * wy[size_t(k) * size_t(nwy)];
                } else {
                    for (int k = 0; k < spp_; ++k) {
                        const Sample& S = samples_[base + size_t(k)];
                        w[k] = filter(S.x - cx, S.y - cy);
                    }
                }
                int k = 0;
                for (; k + 1 < spp_; k += 2, v += 2 * nv) {
                    sum0 = _mm_add_ps(sum0, _mm_mul_ps(_mm_set1_ps(w[k]), _mm_loadu_ps(v)));
                    sum1 =
                        _mm_add_ps(sum1, _mm_mul_ps(_mm_set1_ps(w[k + 1]), _mm_loadu_ps(v + nv)));
                    wsum4 = _mm_add_ps(wsum4, _mm_set_ps(0, 0, w[k + 1], w[k]));
                }
                if (k < spp_) {
                    sum0 = _mm_add_ps(sum0, _mm_mul_ps(_mm_set1_ps(w[k]), _mm_loadu_ps(v)));
                    wsum4 = _mm_add_ps(wsum4, _mm_set_ps(0, 0, 0, w[k]));
                }
                // (A local count and pointer: acc's stores could alias members.)
                if (aovs) {
                    const float* va = &value[base * nv];
                    for (int j = 0; j < spp_; ++j, va += nv)
                        for (int a = 0; a < aovs; ++a) accAov[a] += double(w[j]) * va[4 + a];
                }
            }
        }
        float ws[4];
        _mm_storeu_ps(ws, wsum4);
        const float wsum = ws[0] + ws[1];
        if (wsum != 0) {
            float rgba[4];
            _mm_storeu_ps(rgba, _mm_add_ps(sum0, sum1));
            for (int c = 0; c < 4; ++c) o[c] = rgba[c] / wsum;
            for (int a = 0; a < aovs; ++a) o[5 + a] = float(acc[size_t(a)] / wsum);
        }
    };
    for (int y = y0_; y < y1_; ++y) {
        for (int x = x0_; x < x1_; ++x) {
            // Every value around is 0: the sums below would give the empty pixel.
            if (!csg_ && !neighboursReached(x, y)) continue;
            float* o =
                &out[(size_t(y - y0_) * size_t(x1_ - x0_) + size_t(x - x0_)) * size_t(stride)];
            if (factored)
                filterPixel(std::true_type{}, x, y, o);
            else
                filterPixel(std::false_type{}, x, y, o);
            // Depth: the depth filter over this pixel's own samples that hit something opaque.
            size_t base = (size_t(y - sy0_) * size_t(width) + size_t(x - sx0_)) * size_t(spp_);
            float zmin = kInfinity, zmax = -kInfinity, mid = kInfinity;
            double zsum = 0;
            int hits = 0;
            for (int k = 0; k < spp_; ++k) {
                const Sample& S = samples_[base + size_t(k)];
                const SampleInfo& I = info_[base + size_t(k)];
                // A CSG solid's opaque surface that shows is a hit too.
                const float sz = csg_ ? std::min(S.z, csgDepth_[base + size_t(k)]) : S.z;
                if (!I.hit && !(sz < kInfinity)) continue;
                zmin = std::min(zmin, sz);
                zmax = std::max(zmax, sz);
                zsum += sz;
                // Midpoint (for shadow maps): halfway between the two nearest surfaces.
                mid = std::min(mid, I.z2 < kInfinity ? 0.5f * (sz + I.z2) : sz);
                ++hits;
            }
            float z = FLT_MAX;
            if (hits) {
                switch (depth) {
                    case DepthFilter::Min:
                        z = zmin;
                        break;
                    case DepthFilter::Max:
                        z = zmax;
                        break;
                    case DepthFilter::Average:
                        z = float(zsum / hits);
                        break;
                    case DepthFilter::Midpoint:
                        z = mid;
                        break;
                }
            }
            o[4] = z;
        }
    }
    (void)height;
}

bool SampleBuffer::farthestDepths(std::vector<float>& out, std::vector<uint8_t>* back) const {
    if (csg_) return false;
    const int width = sx1_ - sx0_;
    out.assign(size_t(x1_ - x0_) * size_t(y1_ - y0_), FLT_MAX);
    if (back) back->assign(out.size(), 0);
    if (!placed_) return true;
    // As resolve(): the pixel's own samples that hit something.
    for (int y = y0_; y < y1_; ++y)
        for (int x = x0_; x < x1_; ++x) {
            const size_t base =
                (size_t(y - sy0_) * size_t(width) + size_t(x - sx0_)) * size_t(spp_);
            float zmax = -kInfinity;
            int hits = 0;
            for (int k = 0; k < spp_; ++k) {
                const Sample& S = samples_[base + size_t(k)];
                const SampleInfo& I = info_[base + size_t(k)];
                if (!I.hit && !(S.z < kInfinity)) continue;
                zmax = std::max(zmax, S.z);
                ++hits;
                if (back && I.C.x > 0.5f)
                    (*back)[size_t(y - y0_) * size_t(x1_ - x0_) + size_t(x - x0_)] = 1;
            }
            if (hits) out[size_t(y - y0_) * size_t(x1_ - x0_) + size_t(x - x0_)] = zmax;
        }
    return true;
}

}  // namespace reyes
