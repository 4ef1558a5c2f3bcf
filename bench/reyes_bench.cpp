// Rendering benchmark: runs build/bin/reyes on generated scenes and prints figures (never
// pass/fail). The frame — 1920x1080, PixelSamples 4 4, ShadingRate 1, ~3000 objects
// (half bicubic patch meshes of 120 patches, half subdivision meshes of 96 faces; half of them
// moving) — at 1 and 2 threads; the same frame static and all moving; peak memory from
// 960x540 to 3840x2160; stand-ins for the three production files Aqsis is timed on; and those
// three files themselves at 1920x1080 where ../shared has them (--only conformance).
//   build/bin/reyes_bench [--quick] [--dir DIR] [--only
//   field|scaling|motion|memory|aqsis|conformance] build/bin/reyes_bench --write-scenes [--quick]
//   [--dir DIR]   (the RIBs only)
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_scenes.h"

extern char** environ;
namespace fs = std::filesystem;
using namespace reyes::bench;

namespace {

struct Run {
    double wall = 0, cpu = 0;
    double peakMiB = 0;
    double micropolygons = 0, sampleTests = 0, renderSeconds = 0;
    int status = -1;
};

// A number from the stats JSON, found by its key (the file is flat enough for this).
double statsValue(const std::string& json, const std::string& key) {
    size_t at = json.find("\"" + key + "\":");
    if (at == std::string::npos) return 0;
    return std::atof(json.c_str() + at + key.size() + 3);
}

Run runReyes(const std::string& reyes, const std::string& rib, int threads,
             const std::vector<std::string>& extra, const fs::path& dir) {
    std::string stats = (dir / "stats.json").string();
    std::vector<std::string> args = {reyes, "--threads", std::to_string(threads), "--stats", stats};
    // An EXR unless the caller names the output.
    if (std::find(extra.begin(), extra.end(), "-o") == extra.end())
        args.insert(args.end(), {"-o", (dir / "out.exr").string()});
    args.insert(args.end(), extra.begin(), extra.end());
    args.push_back(rib);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    Run r;
    auto t0 = std::chrono::steady_clock::now();
    pid_t pid;
    if (posix_spawn(&pid, reyes.c_str(), nullptr, nullptr, argv.data(), environ) != 0) return r;
    int status = 0;
    rusage ru{};
    wait4(pid, &status, 0, &ru);
    r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.cpu = double(ru.ru_utime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec) +
            double(ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_stime.tv_usec);
    r.peakMiB = double(ru.ru_maxrss) / 1024.0;
    r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream in(stats);
    std::stringstream ss;
    ss << in.rdbuf();
    r.micropolygons = statsValue(ss.str(), "micropolygons");
    r.sampleTests = statsValue(ss.str(), "sample_tests");
    r.renderSeconds = statsValue(ss.str(), "render_s");
    return r;
}

std::string write(const fs::path& dir, const std::string& name, const std::string& rib) {
    fs::path p = dir / name;
    std::ofstream(p) << rib;
    return p.string();
}

void print(const char* what, const Run& r) {
    std::printf("  %-34s wall %7.2f s  cpu %7.2f s  peak %7.1f MiB  %6.2f M mpolys%s\n", what,
                r.wall, r.cpu, r.peakMiB, r.micropolygons * 1e-6,
                r.status == 0 ? "" : "  (exit status not 0!)");
}

double loadAverage() {
    double l[1] = {0};
    getloadavg(l, 1);
    return l[0];
}

}  // namespace

int main(int argc, char** argv) {
    bool quick = false, writeOnly = false;
    std::string only;
    fs::path dir = fs::temp_directory_path() / "reyes_bench";
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--quick"))
            quick = true;
        else if (!std::strcmp(argv[i], "--dir") && i + 1 < argc)
            dir = argv[++i];
        else if (!std::strcmp(argv[i], "--only") && i + 1 < argc)
            only = argv[++i];
        else if (!std::strcmp(argv[i], "--write-scenes"))
            writeOnly = true;
        else {
            std::fprintf(stderr,
                         "usage: reyes_bench [--quick] [--dir DIR] [--only "
                         "field|motion|memory|aqsis|conformance] "
                         "[--write-scenes]\n");
            return 2;
        }
    }
    fs::create_directories(dir);
    FieldScene field;
    if (quick) field.objects = 600;
    if (writeOnly) {
        // The scenes alone, for renders outside the benchmark (bench/compare_builds.sh).
        FieldScene still = field, moving = field;
        still.movingFraction = 0;
        moving.movingFraction = 1;
        for (auto& [name, rib] :
             std::vector<std::pair<const char*, std::string>>{{"field.rib", fieldScene(field)},
                                                              {"still.rib", fieldScene(still)},
                                                              {"moving.rib", fieldScene(moving)},
                                                              {"bike.rib", bikeScene()},
                                                              {"zoo.rib", zooScene()},
                                                              {"shot.rib", shotScene()}})
            std::printf("%s\n", write(dir, name, rib).c_str());
        return 0;
    }
    std::string reyes = (fs::canonical("/proc/self/exe").parent_path() / "reyes").string();
    auto want = [&](const char* part) { return only.empty() || only == part; };
    std::printf("reyes_bench: %s, scenes in %s, load average %.2f at start\n", reyes.c_str(),
                dir.c_str(), loadAverage());

    if (want("field")) {
        std::string rib = write(dir, "field.rib", fieldScene(field));
        std::printf(
            "field: %dx%d, PixelSamples %d %d, ShadingRate %g, %d objects (%d bicubic patches, %d "
            "subdivision faces), %.0f%% moving\n",
            field.xres, field.yres, field.pixelSamples, field.pixelSamples, field.shadingRate,
            field.objects, (field.objects + 1) / 2 * 120, field.objects / 2 * 96,
            field.movingFraction * 100);
        Run one = runReyes(reyes, rib, 1, {}, dir);
        print("1 thread", one);
        Run two = runReyes(reyes, rib, 2, {}, dir);
        print("2 threads", two);
        double samples = double(field.xres) * field.yres * field.pixelSamples * field.pixelSamples;
        std::printf("  shaded micropolygons per second per core: %.2f M (1 thread, cpu time)\n",
                    one.micropolygons / one.cpu * 1e-6);
        std::printf("  pixel samples per second: %.2f M at 2 threads (%.1f M sample tests/s)\n",
                    samples / two.wall * 1e-6, two.sampleTests / two.wall * 1e-6);
        std::printf("  scaling 1 -> 2 threads: %.2fx wall (load average now %.2f)\n",
                    one.wall / two.wall, loadAverage());
    }
    if (want("motion")) {
        FieldScene still = field, moving = field;
        still.movingFraction = 0;
        moving.movingFraction = 1;
        Run a = runReyes(reyes, write(dir, "still.rib", fieldScene(still)), 2, {}, dir);
        Run b = runReyes(reyes, write(dir, "moving.rib", fieldScene(moving)), 2, {}, dir);
        std::printf("motion blur: the field static and with every object moving, 2 threads\n");
        print("static", a);
        print("all moving", b);
        std::printf("  all moving / static: %.2fx wall, %.2fx cpu\n", b.wall / a.wall,
                    b.cpu / a.cpu);
    }
    if (want("memory")) {
        std::string rib = write(dir, "field.rib", fieldScene(field));
        std::printf("memory: the field at three resolutions, 2 threads\n");
        Run small = runReyes(reyes, rib, 2, {"--res", "960", "540"}, dir);
        print("960x540", small);
        Run mid = runReyes(reyes, rib, 2, {}, dir);
        print("1920x1080", mid);
        Run large = runReyes(reyes, rib, 2, {"--res", "3840", "2160"}, dir);
        print("3840x2160", large);
        std::printf("  16x the pixels: %.2fx the peak memory\n", large.peakMiB / small.peakMiB);
    }
    if (want("aqsis")) {
        std::printf(
            "aqsis stand-ins (Aqsis 1.8.4: ~32 s for its three files together on one core)\n");
        std::vector<std::pair<const char*, std::string>> scenes = {
            {"bike (10K bicubic patches)", write(dir, "bike.rib", bikeScene())},
            {"zoo (deformation blur)", write(dir, "zoo.rib", zooScene())},
            {"shot (DOF + motion, 6x6)", write(dir, "shot.rib", shotScene())}};
        double wall1 = 0, cpu1 = 0, wall2 = 0;
        for (auto& [name, rib] : scenes) {
            Run one = runReyes(reyes, rib, 1, {}, dir);
            Run two = runReyes(reyes, rib, 2, {}, dir);
            print((std::string(name) + ", 1 thread").c_str(), one);
            print((std::string(name) + ", 2 threads").c_str(), two);
            wall1 += one.wall;
            cpu1 += one.cpu;
            wall2 += two.wall;
        }
        std::printf("  together: %.2f s on 1 thread (%.2f s cpu), %.2f s on 2 threads\n", wall1,
                    cpu1, wall2);
    }
    if (want("conformance")) {
        // The three Aqsis example scenes of the speed comparison (the conformance issue), read
        // where ../shared keeps them (env AQSIS_CONFORMANCE); Aqsis's figures from its README.
        const char* env = std::getenv("AQSIS_CONFORMANCE");
        fs::path aqsis = env && *env ? fs::path(env)
                                     : fs::canonical("/proc/self/exe").parent_path() /
                                           "../../../shared/conformance/aqsis";
        if (!fs::exists(aqsis / "examples")) {
            std::printf("conformance: %s not found (set AQSIS_CONFORMANCE)\n", aqsis.c_str());
        } else {
            std::printf(
                "conformance: Aqsis 1.8.4's scenes at 1920x1080, 2 threads (Aqsis: 51.3 s "
                "together, one core; peaks 52.7, 135.8, 78.4 MB)\n");
            struct Case {
                const char *folder, *rib;
                double aqsisSeconds, aqsisMB;
            };
            double ours = 0, theirs = 0;
            for (const Case& c : {Case{"features/archives", "bike.rib", 4.46, 52.7},
                                  Case{"features/motionblur", "deformation.rib", 7.61, 135.8},
                                  Case{"scenes/microbe", "microbe.rib", 39.23, 78.4}}) {
                const fs::path folder = aqsis / "examples" / c.folder;
                const std::string shaders = (aqsis / "shaders").string();
                std::string prelude = "Option \"searchpath\" \"shader\" [\"" + folder.string();
                for (const char* kind : {"surface", "displacement", "light", "imager", "volume"})
                    prelude += ":" + shaders + "/" + kind;
                prelude +=
                    ":@\"]\nOption \"searchpath\" \"archive\" [\"" + folder.string() + ":&\"]\n";
                const std::string pre = write(dir, "prelude.rib", prelude);
                // An 8-bit TIFF, as Aqsis's "file" display writes.
                Run r =
                    runReyes(reyes, (folder / c.rib).string(), 2,
                             {"--res", "1920", "1080", "-o", (dir / "out.tif").string(), pre}, dir);
                char what[96];
                std::snprintf(what, sizeof what, "%s (Aqsis %.2f s, %.1f MB)", c.rib,
                              c.aqsisSeconds, c.aqsisMB);
                print(what, r);
                ours += r.wall;
                theirs += c.aqsisSeconds;
            }
            std::printf(
                "  together: %.2f s against Aqsis's %.2f s: %.2fx faster (%.2fx per core)\n", ours,
                theirs, theirs / ours, theirs / (2 * ours));
        }
    }
    return 0;
}
