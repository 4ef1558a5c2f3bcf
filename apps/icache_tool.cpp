// icache: looks into irradiance cache files (Option "icache" "string file") and shot cache
// files (temporal caching: Option "icache" "string shotfile", --icache-pass).
//
//   icache info FILE [--temporalaccuracy a] [--maxlifespan n]
//                                          records, bounds, distances, irradiance; the frames
//                                          records were born in, their temporal ratios, and
//                                          with a^t their lifespans (book chapter 6); of a
//                                          shot cache, its frames and what each did too
//   icache dump FILE [--ply]               records as CSV (or PLY points, to look at them)
//   icache query FILE x y z nx ny nz [--accuracy a] [--weighting ward|tabellion]
//                                          the interpolated irradiance there
//   icache merge OUT IN... [--tolerance t] one file of the records of several made for the
//                                          same world (a farm's tasks): the same file in any
//                                          order of IN, duplicates (within t x R_i, default
//                                          0.01) dropped
// Exit status: 0 done, 1 the file could not be read, 2 a usage error.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "icache/cache.h"
#include "icache/cache_merge.h"
#include "reyes/shot_cache.h"

namespace {

int usage() {
    std::fprintf(
        stderr,
        "usage: icache info FILE [--temporalaccuracy a] [--maxlifespan n]\n"
        "       icache dump FILE [--ply]\n"
        "       icache query FILE x y z nx ny nz [--accuracy a] [--weighting ward|tabellion]\n"
        "       icache merge OUT IN... [--tolerance t]\n");
    return 2;
}

bool number(const char* s, float& out) {
    char* end = nullptr;
    out = std::strtof(s, &end);
    return end && *end == 0 && end != s;
}

// The frames the records were born in, their temporal ratios (eq. 6.2) and, for a temporal
// accuracy, their lifespans (eq. 6.4-6.5).
void printTemporal(const icache::Cache& cache, const icache::TemporalSettings& temporal) {
    const size_t n = cache.size();
    std::map<float, size_t> born;
    std::vector<float> tau;
    std::vector<int> lives;
    for (uint32_t i = 0; i < n; ++i) {
        const icache::Record& r = cache.record(i);
        ++born[r.time];
        tau.push_back(r.tau);
        if (temporal.enabled()) lives.push_back(icache::lifespan(r, temporal));
    }
    std::printf("born in frames %g - %g:", born.begin()->first, born.rbegin()->first);
    size_t shown = 0;
    for (const auto& [frame, count] : born) {
        if (++shown > 12) {
            std::printf(" ... (%zu frames)", born.size());
            break;
        }
        std::printf(" %g: %zu", frame, count);
    }
    std::printf("\n");
    std::sort(tau.begin(), tau.end());
    std::printf("temporal ratio tau: min %g, median %g, max %g\n", tau.front(), tau[n / 2],
                tau.back());
    if (!lives.empty()) {
        std::sort(lives.begin(), lives.end());
        std::printf("lifespans at a^t %g, delta t_max %d: min %d, median %d, max %d frames\n",
                    temporal.accuracy, temporal.maxLifespan, lives.front(), lives[n / 2],
                    lives.back());
    }
}

// A shot cache's frames: world keys and what the record pass did in each (made, reused,
// expired, replaced, deleted records).
void printShot(const reyes::ShotCache& shot) {
    const char* gradients[] = {"none", "extrapolated", "interpolated"};
    std::printf("shot: %zu frames, a^t %g, delta t_max %d, %s temporal gradients\n",
                shot.frames().size(), shot.settings.accuracy, shot.settings.maxLifespan,
                gradients[int(shot.settings.gradients)]);
    std::printf("frame  made  reused  expired  replaced  deleted  world key\n");
    for (const auto& [number, f] : shot.frames())
        std::printf("%5d %5lld %7lld %8lld %9lld %8lld  %016llx\n", number,
                    (long long)f.counts.made, (long long)f.counts.reused,
                    (long long)f.counts.expired, (long long)f.counts.replaced,
                    (long long)f.counts.deleted, (unsigned long long)f.worldKey);
}

bool isShotFile(const std::string& path) {
    char magic[6] = {};
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return false;
    const bool shot = std::fread(magic, 1, sizeof magic, f) == sizeof magic &&
                      std::memcmp(magic, "RYSHOT", 6) == 0;
    std::fclose(f);
    return shot;
}

}  // namespace

int merge(int argc, char** argv) {
    std::vector<std::string> inputs;
    std::string output;
    float tolerance = 0.01f;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--tolerance" && i + 1 < argc) {
            if (!number(argv[++i], tolerance) || tolerance < 0) return usage();
        } else if (output.empty()) {
            output = a;
        } else {
            inputs.push_back(a);
        }
    }
    if (output.empty() || inputs.empty()) return usage();
    icache::MergeResult result;
    std::string error;
    if (!icache::mergeCacheFiles(inputs, output, tolerance, result, error)) {
        std::fprintf(stderr, "icache: merge: %s\n", error.c_str());
        return 1;
    }
    std::printf("%s: %zu records from %zu files (%zu read, %zu duplicates dropped)\n",
                output.c_str(), result.written, inputs.size(), result.read, result.duplicates);
    return 0;
}

int main(int argc, char** argv) {
    if (argc >= 2 && std::strcmp(argv[1], "merge") == 0) return merge(argc, argv);
    if (argc < 3) return usage();
    const std::string command = argv[1], path = argv[2];
    icache::Settings settings;
    std::vector<float> coords;
    bool ply = false;
    icache::TemporalSettings temporal;
    for (int i = 3; i < argc; ++i) {
        const std::string a = argv[i];
        float v;
        if (a == "--ply") ply = true;
        else if (a == "--temporalaccuracy" && i + 1 < argc) {
            if (!number(argv[++i], temporal.accuracy) || !(temporal.accuracy > 0)) return usage();
        } else if (a == "--maxlifespan" && i + 1 < argc) {
            if (!number(argv[++i], v) || !(v >= 1)) return usage();
            temporal.maxLifespan = int(v);
        } else if (a == "--accuracy" && i + 1 < argc) {
            if (!number(argv[++i], settings.accuracy) || !(settings.accuracy > 0)) return usage();
        } else if (a == "--weighting" && i + 1 < argc) {
            std::string w = argv[++i];
            if (w == "tabellion") settings.weighting = icache::Weighting::Tabellion;
            else if (w != "ward") return usage();
        } else {
            if (!number(argv[i], v)) return usage();
            coords.push_back(v);
        }
    }
    if (command != "info" && command != "dump" && command != "query") return usage();
    if (command == "query" && coords.size() != 6) return usage();
    std::string error;
    reyes::ShotCache shot;
    const bool isShot = isShotFile(path);
    if (isShot) {
        if (!shot.load(path, &error)) {
            std::fprintf(stderr, "icache: %s\n", error.c_str());
            return 1;
        }
        // Its own settings decide the lifespans unless the command line says otherwise.
        if (!temporal.enabled()) temporal = shot.settings;
    }
    icache::Cache cache(settings);
    if (isShot) {
        for (const icache::Record& r : shot.records()) cache.add(r);
    } else if (!cache.load(path, &error)) {
        std::fprintf(stderr, "icache: %s\n", error.c_str());
        return 1;
    }
    const size_t n = cache.size();
    if (command == "info") {
        icache::Vec3 lo(1e30f), hi(-1e30f);
        icache::Color mean(0.0f);
        std::vector<float> R;
        for (uint32_t i = 0; i < n; ++i) {
            const icache::Record& r = cache.record(i);
            lo = glm::min(lo, r.P);
            hi = glm::max(hi, r.P);
            mean += r.E / float(n);
            R.push_back(r.R.load());
        }
        std::sort(R.begin(), R.end());
        std::printf("%s: %zu records\n", path.c_str(), n);
        if (n) {
            std::printf("bounds: (%g %g %g) - (%g %g %g)\n", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
            std::printf("R: min %g, median %g, max %g\n", R.front(), R[R.size() / 2], R.back());
            std::printf("mean irradiance: %g %g %g\n", mean.x, mean.y, mean.z);
            std::printf("octree: %zu nodes, %zu references\n", cache.octree().nodeCount(),
                        cache.octree().referenceCount());
            printTemporal(cache, temporal);
        }
        if (isShot) printShot(shot);
        return 0;
    }
    if (command == "dump") {
        if (ply) {
            std::printf("ply\nformat ascii 1.0\nelement vertex %zu\nproperty float x\nproperty float y\n"
                        "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
                        "property float red\nproperty float green\nproperty float blue\nproperty float radius\n"
                        "end_header\n",
                        n);
        } else {
            std::printf("x,y,z,nx,ny,nz,E_r,E_g,E_b,R,R_original,R_min,R_max,frame,tau\n");
        }
        for (uint32_t i = 0; i < n; ++i) {
            const icache::Record& r = cache.record(i);
            if (ply)
                std::printf("%g %g %g %g %g %g %g %g %g %g\n", r.P.x, r.P.y, r.P.z, r.N.x, r.N.y, r.N.z,
                            r.E.x, r.E.y, r.E.z, r.R.load());
            else
                std::printf("%g,%g,%g,%g,%g,%g,%g,%g,%g,%g,%g,%g,%g,%g,%g\n", r.P.x, r.P.y, r.P.z,
                            r.N.x, r.N.y, r.N.z, r.E.x, r.E.y, r.E.z, r.R.load(),
                            r.Roriginal.load(), r.Rmin, r.Rmax, r.time, r.tau);
        }
        return 0;
    }
    icache::Vec3 p(coords[0], coords[1], coords[2]), nn(coords[3], coords[4], coords[5]);
    if (!(glm::length(nn) > 0)) return usage();
    icache::Interpolated q;
    if (!cache.query(p, glm::normalize(nn), q)) {
        std::printf("no record reaches (%g %g %g)\n", p.x, p.y, p.z);
        return 0;
    }
    std::printf("E = %g %g %g from %d records (weight %g)\n", q.E.x, q.E.y, q.E.z, q.records, q.weightSum);
    return 0;
}
