// Cache-miss detection by splatting (book §5.2, Algorithm 17 steps 2-4).
#include <algorithm>
#include <chrono>
#include <cstdio>

#include "preview/preview.h"

namespace preview {

namespace {
constexpr int kClampTile = 16;  // the renderer's default bucket size
double since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

FillReport fillCache(Splatter& splatter, const GBuffer& g, icache::Cache& cache,
                     const RecordMaker& make, const FillSettings& settings) {
    FillSettings one = settings;
    one.batch = 1;
    return fillCache(splatter, g, cache,
                     BatchRecordMaker([&make](const GBuffer& gb, const std::vector<glm::ivec2>& pixels) {
                         std::vector<icache::Record> out;
                         for (const glm::ivec2& p : pixels) out.push_back(make(gb, p.x, p.y));
                         return out;
                     }),
                     one);
}

FillReport fillCache(Splatter& splatter, const GBuffer& g, icache::Cache& cache,
                     const BatchRecordMaker& make, const FillSettings& settings) {
    FillReport report;
    // The records already there (a finished render's, or the frame's cache file's) stay as
    // they are: the final render's own records never shrink those of an earlier pass or file,
    // and shrunk ones opened holes that drew more records, which shrank more (a preview from
    // a render's records made 21% as many again).
    const uint32_t fixedBelow = uint32_t(cache.size());
    std::vector<Vec4> sums;
    const int w = g.view.width, h = g.view.height;
    const size_t batch = size_t(std::max(1, settings.batch));
    // FillSettings::spacingFromReach: 8 pixels apart at twice the frame's accuracy, 592 of
    // scenes/irradiance.rib's 3,202 ray-traced records were wasted; at their own reach, 34.
    float spacing2 = settings.batchSpacing * settings.batchSpacing;
    std::vector<float> reach;
    bool limited = false;
    auto missing = [&](size_t i) { return g.valid[i] && !(sums[i].w > 0); };
    // The pixels in a hierarchical order (every 32nd pixel of every 32nd row, then the
    // pixels of the 16-pixel lattice not yet visited, and so on down to 1), as the final
    // pass's grids visit their points (bit-reversed, book §3.1): the first records spread
    // out and the rest fill between them. Scanline order (Algorithm 17 as written) put each
    // new record at the edge of what the last ones covered, half of its disc over them: on
    // scenes/irradiance.rib it made 14,591 records where the final made 7,018.
    const size_t n = size_t(w) * size_t(h);
    std::vector<uint32_t> order;
    order.reserve(n);
    for (int step = 32; step >= 1; step /= 2)
        for (int y = 0; y < h; y += step)
            for (int x = 0; x < w; x += step) {
                const bool coarser = step < 32 && x % (2 * step) == 0 && y % (2 * step) == 0;
                if (!coarser) order.push_back(uint32_t(size_t(y) * size_t(w) + size_t(x)));
            }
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
        size_t next = 0;  // the scan position in `order`
        std::vector<glm::ivec2> pixels;
        while (!limited) {
            // The batch: the next misses, each away from those already in it. The scan goes
            // on from the first miss left out (it may still need a record of its own).
            pixels.clear();
            size_t resume = n;
            size_t room = batch;
            if (settings.maxNewRecords) {
                if (report.created >= settings.maxNewRecords) {
                    for (size_t k = next; k < n && !limited; ++k) limited = missing(order[k]);
                    break;
                }
                room = std::min(room, settings.maxNewRecords - report.created);
            }
            size_t last = 0;
            for (size_t k = next; k < n && pixels.size() < room; ++k) {
                const size_t i = order[k];
                if (!missing(i)) continue;
                const glm::ivec2 p(int(i % size_t(w)), int(i / size_t(w)));
                bool near = false;
                for (const glm::ivec2& q : pixels) {
                    const glm::vec2 d = glm::vec2(p - q);
                    if (glm::dot(d, d) < spacing2) near = true;
                }
                if (near) {
                    resume = std::min(resume, k);
                    continue;
                }
                pixels.push_back(p);
                last = k;
            }
            if (pixels.empty()) break;
            if (resume == n) resume = last + 1;
            auto tm = std::chrono::steady_clock::now();
            const std::vector<icache::Record> records = make(g, pixels);
            making += since(tm);
            reach.clear();
            for (size_t k = 0; k < pixels.size() && k < records.size(); ++k) {
                const size_t i = size_t(pixels[k].y) * size_t(w) + size_t(pixels[k].x);
                if (!missing(i)) {  // an earlier record of the batch reached it
                    ++report.discarded;
                    continue;
                }
                // Neighbour clamping shrinks only the records of the new one's 16 x 16-pixel
                // tile, as the final's records shrink only those of their own bucket: clamped
                // both ways over the whole image, the preview's records came out a third
                // smaller than the final's (median R) and twice as many.
                const glm::ivec2 tile = pixels[k] / kClampTile;
                auto sameTile = [&](const icache::Record& r) {
                    const Vec3 c =
                        g.view.toRaster(Vec3(g.view.worldToCamera * glm::vec4(r.P, 1.0f)));
                    return glm::ivec2(int(std::floor(c.x)), int(std::floor(c.y))) / kClampTile ==
                           tile;
                };
                const uint32_t id = cache.insert(records[k], nullptr, sameTile, fixedBelow);
                const float onScreen = splatRecord(g, cache.record(id), settings.detect, sums);
                if (onScreen > 0) reach.push_back(onScreen);
                if (!(sums[i].w > 0)) sums[i].w = 1e-30f;  // a record that cannot reach its own pixel
                ++made;
                ++report.created;
            }
            if (settings.spacingFromReach && !reach.empty()) {
                std::nth_element(reach.begin(), reach.begin() + reach.size() / 2, reach.end());
                const float r = std::max(settings.batchSpacing, reach[reach.size() / 2]);
                spacing2 = r * r;
            }
            next = resume;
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
