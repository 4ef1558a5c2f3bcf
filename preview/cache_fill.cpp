// Cache-miss detection by splatting (book §5.2, Algorithm 17 steps 2-4).
#include <chrono>
#include <cstdio>

#include "preview/preview.h"

namespace preview {

namespace {
double since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

FillReport fillCache(Splatter& splatter, const GBuffer& g, icache::Cache& cache,
                     const RecordMaker& make, const FillSettings& settings) {
    FillReport report;
    std::vector<Vec4> sums;
    const int w = g.view.width, h = g.view.height;
    bool limited = false;
    for (int round = 0; round < std::max(1, settings.maxRounds) && !limited; ++round) {
        // Step 2-3: every record so far splatted (GPU where there is one), weights read back.
        auto t = std::chrono::steady_clock::now();
        splatter.clear();
        splatter.splat(cache, 0, cache.size(), settings.detect);
        splatter.read(sums);
        report.splatSeconds += since(t);
        ++report.rounds;
        // Step 4: scanline order; a new record is splatted on the CPU at once, so that the
        // pixels it reaches need none (the scan order does not matter to the image, §5.2).
        t = std::chrono::steady_clock::now();
        size_t made = 0;
        double making = 0;
        for (int y = 0; y < h && !limited; ++y)
            for (int x = 0; x < w; ++x) {
                const size_t i = size_t(y) * size_t(w) + size_t(x);
                if (!g.valid[i] || sums[i].w > 0) continue;
                if (settings.maxNewRecords && report.created >= settings.maxNewRecords) {
                    limited = true;
                    break;
                }
                auto tm = std::chrono::steady_clock::now();
                const uint32_t id = cache.insert(make(g, x, y));
                making += since(tm);
                splatRecord(g, cache.record(id), settings.detect, sums);
                if (!(sums[i].w > 0)) sums[i].w = 1e-30f;  // a record that cannot reach its own pixel
                ++made;
                ++report.created;
            }
        report.createSeconds += making;
        report.scanSeconds += since(t) - making;
        // Clamping (Algorithm 6) shrinks earlier records as later ones arrive: rescan.
        if (made == 0) break;
    }
    // What the final splat will leave uncovered.
    auto t = std::chrono::steady_clock::now();
    splatter.clear();
    splatter.splat(cache, 0, cache.size(), settings.detect);
    splatter.read(sums);
    report.splatSeconds += since(t);
    for (size_t i = 0; i < g.size(); ++i)
        if (g.valid[i] && !(sums[i].w > 0)) ++report.uncovered;
    return report;
}

}  // namespace preview
