// Irradiance cache figures: octree lookups per second, and a Cornell box rendered with the
// cache against brute force ("maxerror" 0, the same samples per point), each compared with a
// converged brute-force reference (4x the samples), side by side in one run.
//
//   irradiance_bench [--res N] [--samples S] [--option RIB] [--octree] [--cache-only]
//                    [--no-reference] [--light-height Y] [--keep DIR]
//   --keep DIR: the brute-force and reference renders are kept in DIR and reused (their
//   seconds as first measured): for tuning the cache against the same figures.
//   (the figure: --res 512 --samples 1024)
// The cache runs at the renderer's defaults; --option adds RIB before the scene (e.g.
// 'Option "icache" "float minpixels" [5]').
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "icache/cache.h"
#include "reyes/image.h"
#include "reyes/renderer.h"
#include "reyes/scene.h"
#include "ribparse/ribparse.h"
#include "util/stats.h"

namespace {

double wall() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
double cpu() {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Result {
    std::vector<float> rgb;
    int w = 0, h = 0;
    double wallS = 0, cpuS = 0, records = 0;
};

Result render(const std::string& rib) {
    Result out;
    std::ostringstream log;
    reyes::Diagnostics diag(&log);
    reyes::Stats stats;
    reyes::RenderSettings settings;
    settings.stats = &stats;
    settings.writeDisplays = false;
    settings.onImage = [&](const reyes::FrameBuffer& fb, const reyes::FrameScene&) {
        out.w = fb.width();
        out.h = fb.height();
        for (int y = 0; y < fb.height(); ++y)
            for (int x = 0; x < fb.width(); ++x)
                for (int c = 0; c < 3; ++c) out.rgb.push_back(fb.pixel(x, y)[c]);
    };
    double w0 = wall(), c0 = cpu();
    reyes::SceneBuilder builder(diag, [&](reyes::FrameScene& f) { reyes::renderFrame(f, diag, settings); });
    reyes::RibParser parser(builder, diag);
    builder.setParser(&parser);
    parser.parseString(rib, "bench.rib");
    parser.finish();
    out.wallS = wall() - w0;
    out.cpuS = cpu() - c0;
    out.records = stats.get("irradiance.records");
    if (diag.errorCount()) std::fprintf(stderr, "%s", log.str().c_str());
    return out;
}

std::string box(const std::string& folder, int res, int samples, float maxerror, float lightHeight) {
    char buf[2048];
    std::snprintf(buf, sizeof buf,
                  "Option \"searchpath\" \"shader\" [\"%s:@\"]\n"
                  "Format %d %d 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [39]\n"
                  "Translate 0 0 3.9\nWorldBegin\n"
                  "LightSource \"pointlight\" 1 \"from\" [0 %g 0] \"intensity\" [0.8] "
                  "\"shadowname\" [\"raytrace\"]\n"
                  "Surface \"indirectonly\" \"samples\" [%d] \"maxerror\" [%g]\n"
                  "Color [0.75 0.75 0.75]\n"
                  "Polygon \"P\" [-1 -1 1  1 -1 1  1 -1 -1  -1 -1 -1]\n"
                  "Polygon \"P\" [-1 1 -1  1 1 -1  1 1 1  -1 1 1]\n"
                  "Polygon \"P\" [-1 -1 1  -1 1 1  1 1 1  1 -1 1]\n"
                  "Color [0.63 0.06 0.05]\nPolygon \"P\" [-1 -1 -1  -1 1 -1  -1 1 1  -1 -1 1]\n"
                  "Color [0.14 0.45 0.09]\nPolygon \"P\" [1 -1 1  1 1 1  1 1 -1  1 -1 -1]\n"
                  "AttributeBegin\n  Color [0.85 0.85 0.85]\n  Translate -0.35 -0.6 0.2\n"
                  "  Sphere 0.4 -0.4 0.4 360\nAttributeEnd\n"
                  "AttributeBegin\n  Color [0.9 0.6 0.2]\n  Translate 0.4 -0.75 -0.25\n"
                  "  Rotate 70 1 0 0\n  Torus 0.28 0.1 0 360 360\nAttributeEnd\nWorldEnd\n",
                  folder.c_str(), res, res, lightHeight, samples, maxerror);
    return buf;
}

// Relative RMS error after averaging 4 x 4 pixel blocks (what the noise of a converged render
// and of a cached one are compared at).
double blockError(const Result& a, const Result& ref) {
    double sum2 = 0, sum = 0;
    int n = 0;
    for (int by = 0; by + 4 <= ref.h; by += 4)
        for (int bx = 0; bx + 4 <= ref.w; bx += 4)
            for (int c = 0; c < 3; ++c) {
                double x = 0, y = 0;
                for (int j = 0; j < 4; ++j)
                    for (int i = 0; i < 4; ++i) {
                        size_t k = (size_t(by + j) * size_t(ref.w) + size_t(bx + i)) * 3 + size_t(c);
                        x += a.rgb[k];
                        y += ref.rgb[k];
                    }
                sum2 += (x - y) * (x - y) / 256;
                sum += y / 16;
                ++n;
            }
    return std::sqrt(sum2 / n) / (sum / n);
}

// A render kept on disk (--keep DIR): the brute force and the reference take minutes and do
// not change while the cache is tuned. Raw: w, h, wall and cpu seconds, then the floats.
bool loadResult(const std::string& path, Result& r) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    in.read(reinterpret_cast<char*>(&r.w), sizeof r.w);
    in.read(reinterpret_cast<char*>(&r.h), sizeof r.h);
    in.read(reinterpret_cast<char*>(&r.wallS), sizeof r.wallS);
    in.read(reinterpret_cast<char*>(&r.cpuS), sizeof r.cpuS);
    if (!in || r.w <= 0 || r.h <= 0) return false;
    r.rgb.resize(size_t(r.w) * size_t(r.h) * 3);
    in.read(reinterpret_cast<char*>(r.rgb.data()), std::streamsize(r.rgb.size() * sizeof(float)));
    return bool(in);
}
void saveResult(const std::string& path, const Result& r) {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(&r.w), sizeof r.w);
    out.write(reinterpret_cast<const char*>(&r.h), sizeof r.h);
    out.write(reinterpret_cast<const char*>(&r.wallS), sizeof r.wallS);
    out.write(reinterpret_cast<const char*>(&r.cpuS), sizeof r.cpuS);
    out.write(reinterpret_cast<const char*>(r.rgb.data()),
              std::streamsize(r.rgb.size() * sizeof(float)));
}

}  // namespace

int main(int argc, char** argv) {
    int res = 256, samples = 512;
    // The point light halfway between the box's centre and its ceiling. (Just under the
    // ceiling, 0.9, it lights the ceiling above it 25 times brighter than anywhere else, a
    // near-singular secondary source that no hemisphere of 1024 rays converges on: error
    // 19.7% for the cache, 7.2% for brute force at 128x128, 256 rays, against 2.4% and 0.8%.)
    float lightHeight = 0.5f;
    // --option 'Option "icache" ...': RIB before the scene, after these.
    std::string options;
    bool octreeOnly = false, cacheOnly = false, reference = true;
    std::string keep;  // a folder where the brute force and the reference are kept
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--res") && i + 1 < argc) res = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--samples") && i + 1 < argc) samples = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--option") && i + 1 < argc) options += std::string(argv[++i]) + "\n";
        else if (!std::strcmp(argv[i], "--octree")) octreeOnly = true;
        else if (!std::strcmp(argv[i], "--cache-only")) cacheOnly = true;
        else if (!std::strcmp(argv[i], "--no-reference")) reference = false;
        else if (!std::strcmp(argv[i], "--light-height") && i + 1 < argc) lightHeight = float(std::atof(argv[++i]));
        else if (!std::strcmp(argv[i], "--keep") && i + 1 < argc)
            keep = argv[++i];
    }
    // Octree lookups with 10 000 records on a floor.
    {
        icache::Settings s;
        icache::Cache cache(s);
        std::mt19937 rng(1);
        std::uniform_real_distribution<float> pos(-10, 10), rad(0.05f, 0.5f);
        for (int i = 0; i < 10000; ++i) {
            icache::Record r;
            r.P = icache::Vec3(pos(rng), pos(rng), 0);
            r.N = icache::Vec3(0, 0, 1);
            r.E = icache::Color(1.0f);
            for (int c = 0; c < 3; ++c) r.rotationGradient[c] = r.translationGradient[c] = r.dominant[c] = icache::Vec3(0.0f);
            r.R = rad(rng) * 4;
            r.Roriginal = r.R.load();
            r.Rmax = 1e6f;
            cache.insert(r);
        }
        const int queries = 2000000;
        std::vector<icache::Vec3> points(queries);
        for (auto& p : points) p = icache::Vec3(pos(rng), pos(rng), 0);
        // Each figure is the median of five timings (and the best of them): one run of a
        // third of a second is at the mercy of whatever else the machine does meanwhile.
        icache::Interpolated q;
        size_t found = 0;
        auto timed = [&](double& median, double& best) {
            std::vector<double> rates;
            for (int rep = 0; rep < 5; ++rep) {
                found = 0;
                const double c0 = cpu();
                for (const auto& p : points) found += cache.query(p, icache::Vec3(0, 0, 1), q);
                rates.push_back(queries / (cpu() - c0) * 1e-6);
            }
            std::sort(rates.begin(), rates.end());
            median = rates[2];
            best = rates[4];
        };
        double median = 0, best = 0;
        timed(median, best);
        std::printf("octree: %d lookups (with interpolation) over 10000 records: %.2f M lookups/s "
                    "per core (median of 5; best %.2f), %.0f%% answered (random points)\n",
                    queries, median, best, 100.0 * double(found) / queries);
        // As shading asks: point after point along grid rows (0.01 apart).
        for (int k = 0; k < queries; ++k)
            points[size_t(k)] = icache::Vec3(-10 + 0.01f * float(k % 2000), -10 + 0.01f * float(k / 2000), 0);
        timed(median, best);
        std::printf("octree: %.2f M lookups/s per core along rows (coherent, as grids query; median "
                    "of 5, best %.2f), %.0f%% answered\n",
                    median, best, 100.0 * double(found) / queries);
    }
    if (octreeOnly) return 0;
    namespace fs = std::filesystem;
    fs::path dir = fs::temp_directory_path() / ("irradiance_bench_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::ofstream(dir / "indirectonly.sl")
        << "surface indirectonly(float samples = 256; float maxerror = -1) {\n"
           "    normal Nf = faceforward(normalize(N), I);\n    Oi = 1;\n"
           "    Ci = Cs * indirectdiffuse(P, Nf, samples, \"maxerror\", maxerror);\n}\n";
    const std::string folder = dir.string();
    Result cached = render(options + box(folder, res, samples, -1, lightHeight));
    if (cacheOnly) {
        std::printf("Cornell box %dx%d, %d rays: cache %.2f s wall (%.2f cpu), %.0f records\n", res,
                    res, samples, cached.wallS, cached.cpuS, cached.records);
        fs::remove_all(dir);
        return 0;
    }
    // Kept renders are named by what they depend on.
    auto kept = [&](int raysPerPoint) {
        char name[128];
        std::snprintf(name, sizeof name, "/box_%d_%d_%g.bin", res, raysPerPoint, lightHeight);
        return keep + name;
    };
    auto bruteForce = [&](int raysPerPoint) {
        Result r;
        if (!keep.empty() && loadResult(kept(raysPerPoint), r)) return r;
        r = render(box(folder, res, raysPerPoint, 0, lightHeight));
        if (!keep.empty()) saveResult(kept(raysPerPoint), r);
        return r;
    };
    Result brute = bruteForce(samples);
    std::printf("Cornell box %dx%d, %d rays per hemisphere (indirect light only), cache options:\n%s",
                res, res, samples, options.c_str());
    if (!reference) {
        std::printf("  cache:       %.2f s wall (%.2f cpu), %.0f records\n", cached.wallS, cached.cpuS,
                    cached.records);
        std::printf("  brute force: %.2f s wall (%.2f cpu)\n", brute.wallS, brute.cpuS);
        std::printf("  cache / brute force: %.1fx faster (%.1fx in cpu time)\n", brute.wallS / cached.wallS,
                    brute.cpuS / cached.cpuS);
        fs::remove_all(dir);
        return 0;
    }
    Result ref = bruteForce(4 * samples);
    std::printf("  cache:       %.2f s wall (%.2f cpu), %.0f records, error vs reference %.2f%%\n",
                cached.wallS, cached.cpuS, cached.records, 100 * blockError(cached, ref));
    std::printf("  brute force: %.2f s wall (%.2f cpu), error vs reference %.2f%%\n", brute.wallS,
                brute.cpuS, 100 * blockError(brute, ref));
    std::printf("  reference:   %.2f s wall (%d rays per point)\n", ref.wallS, 4 * samples);
    std::printf("  cache / brute force: %.1fx faster (%.1fx in cpu time)\n", brute.wallS / cached.wallS,
                brute.cpuS / cached.cpuS);
    auto mean = [](const Result& r) {
        double s = 0;
        for (float v : r.rgb) s += v;
        return s / double(r.rgb.size());
    };
    std::printf("  mean indirect: cache %.4f, brute force %.4f, reference %.4f\n", mean(cached),
                mean(brute), mean(ref));
    fs::remove_all(dir);
    return 0;
}
