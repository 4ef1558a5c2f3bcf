// Irradiance splatting figures (book §5.1, Table 5.2): 4000 records whose validity spheres
// each cover about 1% of a 1024 x 1024 image splatted on the GPU (OpenGL through EGL: llvmpipe
// on a machine without one) and on the CPU; then an end-to-end preview of a scene from an
// empty cache (G-buffer, cache-miss detection with ray-traced records, final splat).
//
// Usage: preview_bench [--res N] [--records K] [--scene FILE.rib]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <random>
#include <string>

#include "preview/preview.h"
#include "reyes/preview_render.h"
#include "reyes/scene.h"
#include "ribparse/ribparse.h"

using namespace preview;
using Clock = std::chrono::steady_clock;

namespace {

double seconds(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A floor and a back wall seen by a 45 degree camera.
GBuffer scene(int res) {
    View v;
    v.width = v.height = res;
    v.focal = 1.0f / std::tan(0.5f * 45.0f * 3.14159265f / 180.0f);
    GBuffer g;
    g.resize(v);
    for (int y = 0; y < res; ++y)
        for (int x = 0; x < res; ++x) {
            Vec3 o, d;
            v.rasterRay(x + 0.5f, y + 0.5f, o, d);
            float t = 1e30f;
            Vec3 n(0.0f);
            if (d.y < 0) {
                t = (-1.0f - o.y) / d.y;
                n = Vec3(0, 1, 0);
            }
            const float tw = (8.0f - o.z) / d.z;
            if (tw < t) {
                t = tw;
                n = Vec3(0, 0, -1);
            }
            const size_t i = size_t(y) * res + x;
            g.P[i] = o + t * d;
            g.N[i] = n;
            g.albedo[i] = Vec3(0.6f);
            g.valid[i] = 1;
        }
    return g;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    int res = 1024, count = 4000;
    std::string rib = std::string(REYES_SOURCE_DIR) + "/scenes/irradiance.rib";
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--res") && i + 1 < argc) res = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--records") && i + 1 < argc) count = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--scene") && i + 1 < argc) rib = argv[++i];
        else {
            std::fprintf(stderr, "usage: preview_bench [--res N] [--records K] [--scene FILE.rib]\n");
            return 2;
        }
    }
    const GBuffer g = scene(res);
    icache::Settings settings;
    settings.accuracy = 0.2f;
    settings.neighbourClamping = false;
    icache::Cache cache(settings);
    // Radius of 1% of the image: pi r^2 = 0.01 res^2.
    const float pixels = std::sqrt(0.01f * float(res) * float(res) / 3.14159265f);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    while (int(cache.size()) < count) {
        const size_t i = size_t(u(rng) * float(g.size())) % g.size();
        icache::Record r;
        r.P = g.P[i];
        r.N = g.N[i];
        r.E = Vec3(0.5f + u(rng));
        const float z = Vec3(g.view.worldToCamera * glm::vec4(r.P, 1.0f)).z;
        const float R = pixels * g.view.pixelSize(z) / settings.accuracy;
        r.R.store(R);
        r.Roriginal.store(R);
        cache.insert(r);
    }
    const SplatSettings s = splatSettingsFor(settings, 1.0f);
    std::printf("splatting %d records, validity radius %.0f pixels (1%% of the image each), %dx%d:\n", count,
                pixels, res, res);
    std::vector<Vec4> sums;
    std::string why;
    std::unique_ptr<Splatter> gl = makeGlSplatter(&why);
    std::vector<std::unique_ptr<Splatter>> splatters;
    if (gl) splatters.push_back(std::move(gl));
    else std::printf("  OpenGL: unavailable (%s)\n", why.c_str());
    splatters.push_back(makeCpuSplatter());
    for (auto& sp : splatters) {
        sp->setGBuffer(g);
        std::vector<double> splat, read;
        for (int rep = 0; rep < 5; ++rep) {
            sp->clear();
            auto t = Clock::now();
            sp->splat(cache, 0, cache.size(), s);
            sp->read(sums);  // the GPU's work is done once its result is read back
            splat.push_back(seconds(t));
            t = Clock::now();
            sp->read(sums);
            read.push_back(seconds(t));
        }
        size_t covered = 0;
        for (const Vec4& v : sums) covered += v.w > 0;
        std::printf("  %-70s %8.1f ms splat + read back (read back alone %.1f ms), %.0f%% of pixels covered\n",
                    sp->name().c_str(), 1e3 * median(splat), 1e3 * median(read), 100.0 * covered / sums.size());
    }

    // End to end from an empty cache.
    std::ostringstream log;
    reyes::Diagnostics diag(&log);
    reyes::RenderSettings rs;
    reyes::PreviewOptions po;
    std::vector<reyes::PreviewResult> results;
    reyes::SceneBuilder builder(diag, [&](reyes::FrameScene& frame) {
        frame.options.xres = res;
        frame.options.yres = res;
        results.push_back(reyes::renderPreview(frame, diag, rs, po));
    });
    reyes::RibParser parser(builder, diag);
    builder.setParser(&parser);
    auto t = Clock::now();
    parser.parseFile(rib);
    parser.finish();
    const double total = seconds(t);
    if (results.empty()) {
        std::printf("%s: no frame\n%s", rib.c_str(), log.str().c_str());
        return 1;
    }
    const reyes::PreviewResult& r = results[0];
    std::printf("preview of %s at %dx%d from an empty cache (%s):\n", rib.c_str(), res, res, r.splatter.c_str());
    std::printf("  %zu records made (%d rounds), %zu pixels uncovered\n", r.fill.created, r.fill.rounds,
                r.image.uncovered);
    std::printf("  G-buffer %.2f s, records %.2f s, cache-miss scan %.2f s, splatting %.2f s, total %.2f s "
                "(%.2f s with parsing and the trace scene)\n",
                r.gbufferSeconds, r.fill.createSeconds, r.fill.scanSeconds, r.fill.splatSeconds + r.finalSplatSeconds,
                r.totalSeconds, total);
    return 0;
}
