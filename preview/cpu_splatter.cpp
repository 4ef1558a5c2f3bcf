// The reference splatter: Algorithm 14 with the cache's own weight (eq. 2.8 / 2.11), in-front
// test (eq. 2.10) and extrapolation (eq. 2.7), so that the GL splatter can be checked
// against exactly what octree queries compute.
#include <algorithm>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "preview/preview.h"

namespace preview {

namespace {

struct Rect {
    int x0, y0, x1, y1;
};

// One record over the pixels of rows [ya, yb) of its rectangle.
void splatRows(const GBuffer& g, const icache::Record& r, const SplatSettings& s, const Rect& rect,
               int ya, int yb, Vec4* sums) {
    const int w = g.view.width;
    for (int y = std::max(ya, rect.y0); y < std::min(yb, rect.y1); ++y)
        for (int x = rect.x0; x < rect.x1; ++x) {
            const size_t i = size_t(y) * size_t(w) + size_t(x);
            if (!g.valid[i]) continue;
            const float wt = icache::weight(s.weighting, s.accuracy, r, g.P[i], g.N[i]);
            if (!(wt > 0) || icache::inFront(r, g.P[i], g.N[i], s.inFrontTolerance)) continue;
            const Vec3 E = s.useGradients ? icache::extrapolate(r, g.P[i], g.N[i]) : r.E;
            sums[i] += Vec4(wt * E, wt);
        }
}

bool recordRect(const GBuffer& g, const icache::Record& r, const SplatSettings& s, Rect& rect) {
    const float R = r.R.load(std::memory_order_relaxed);
    if (!(R > 0)) return false;
    return g.view.sphereRect(r.P, icache::validityRadius(s.weighting, s.accuracy, R), rect.x0,
                             rect.y0, rect.x1, rect.y1);
}

class CpuSplatter final : public Splatter {
  public:
    std::string name() const override { return "CPU"; }
    void setGBuffer(const GBuffer& g) override {
        g_ = &g;
        sums_.assign(g.size(), Vec4(0.0f));
    }
    void clear() override { std::fill(sums_.begin(), sums_.end(), Vec4(0.0f)); }
    void splat(const icache::Cache& cache, size_t first, size_t count,
               const SplatSettings& s) override {
        std::vector<const icache::Record*> records;
        std::vector<Rect> rects;
        for (size_t k = first; k < first + count && k < cache.size(); ++k) {
            Rect rect;
            if (!recordRect(*g_, cache.record(uint32_t(k)), s, rect)) continue;
            records.push_back(&cache.record(uint32_t(k)));
            rects.push_back(rect);
        }
        // Bands of rows on all cores, each pixel summing its records in the order given (the
        // order the GPU blends them in).
        const int bands = (g_->view.height + kBand - 1) / kBand;
        tbb::parallel_for(tbb::blocked_range<int>(0, bands), [&](const tbb::blocked_range<int>& range) {
            for (int b = range.begin(); b < range.end(); ++b) {
                const int ya = b * kBand, yb = std::min(ya + kBand, g_->view.height);
                for (size_t k = 0; k < records.size(); ++k)
                    if (rects[k].y0 < yb && rects[k].y1 > ya)
                        splatRows(*g_, *records[k], s, rects[k], ya, yb, sums_.data());
            }
        });
    }
    void read(std::vector<Vec4>& sums) override { sums = sums_; }

  private:
    static constexpr int kBand = 4;
    const GBuffer* g_ = nullptr;
    std::vector<Vec4> sums_;
};

}  // namespace

float splatRecord(const GBuffer& g, const icache::Record& r, const SplatSettings& s,
                  std::vector<Vec4>& sums) {
    Rect rect;
    if (sums.size() < g.size() || !recordRect(g, r, s, rect)) return 0;
    splatRows(g, r, s, rect, rect.y0, rect.y1, sums.data());
    return 0.5f * float(std::min(rect.x1 - rect.x0, rect.y1 - rect.y0));
}

std::unique_ptr<Splatter> makeCpuSplatter() { return std::make_unique<CpuSplatter>(); }

}  // namespace preview
