// Parse throughput of a large, numeric-heavy ASCII RIB (PointsPolygons meshes), on one core,
// with full checking, into a target that keeps nothing. Also binary and gzip RIB, and peak
// memory at two file sizes (it must not grow with the file).
//   build/bin/ribparse_bench [--mb 500]
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "ribparse/ribparse.h"
#include "util/stats.h"

using namespace reyes;
namespace fs = std::filesystem;

namespace {

// One mesh request of about 1 MB: a 50x50 grid of quads with P, N and st, numbers printed the
// way exporters print them (6 significant digits).
std::string meshRequest(std::mt19937& rng) {
    const int n = 50;
    std::uniform_real_distribution<float> jitter(-1e-3f, 1e-3f);
    std::string s = "PointsPolygons [";
    char buf[64];
    for (int i = 0; i < (n - 1) * (n - 1); ++i) s += "4 ";
    s += "]\n  [";
    for (int j = 0; j + 1 < n; ++j)
        for (int i = 0; i + 1 < n; ++i) {
            int v = j * n + i;
            std::snprintf(buf, sizeof buf, "%d %d %d %d ", v, v + 1, v + n + 1, v + n);
            s += buf;
        }
    s += "]\n  \"P\" [";
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            std::snprintf(buf, sizeof buf, "%.6g %.6g %.6g ", i * 0.137f + jitter(rng),
                          0.5f * std::sin(0.3f * i) + jitter(rng), j * -0.0912f + jitter(rng));
            s += buf;
        }
    s += "]\n  \"N\" [";
    for (int k = 0; k < n * n; ++k) {
        std::snprintf(buf, sizeof buf, "%.6g %.6g %.6g ", 0.0871f + jitter(rng), 0.9953f,
                      -0.0412f + jitter(rng));
        s += buf;
    }
    s += "]\n  \"st\" [";
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            std::snprintf(buf, sizeof buf, "%.6g %.6g ", i / float(n - 1), j / float(n - 1));
            s += buf;
        }
    s += "]\n";
    return s;
}

struct Result {
    double wall, cpu, mb, rss;
    uint64_t requests;
};

Result parseFile(const std::string& path) {
    Ri nothing;
    Diagnostics diag(nullptr);
    RibParser parser(nothing, diag);
    double cpu0 = processCpuSeconds();
    Stopwatch clock;
    parser.parseFile(path);
    parser.finish();
    Result r;
    r.wall = clock.seconds();
    r.cpu = processCpuSeconds() - cpu0;
    r.mb = double(parser.stats().bytes) / 1e6;
    r.rss = double(peakRssBytes()) / (1 << 20);
    r.requests = parser.stats().requests;
    if (diag.errorCount()) std::fprintf(stderr, "unexpected errors: %d\n", diag.errorCount());
    return r;
}

std::string writeAscii(const std::string& path, size_t megabytes) {
    std::mt19937 rng(42);
    std::vector<std::string> meshes;
    for (int i = 0; i < 8; ++i) meshes.push_back(meshRequest(rng));
    std::ofstream f(path, std::ios::binary);
    f << "WorldBegin\n";
    size_t bytes = 0, i = 0;
    while (bytes < megabytes * 1000000) {
        const std::string& m = meshes[i++ % meshes.size()];
        f << m;
        bytes += m.size();
    }
    f << "WorldEnd\n";
    return path;
}

void convert(const std::string& from, const std::string& to, RibWriter::Format format, bool gzip) {
    std::ofstream out(to, std::ios::binary);
    RibWriter writer(out, format, gzip);
    Diagnostics diag(nullptr);
    ParserOptions raw;
    raw.validate = false;
    raw.expandArchives = false;
    raw.evaluateConditionals = false;
    RibParser parser(writer, diag, raw);
    parser.parseFile(from);
    writer.close();
}

void report(const char* what, const Result& r) {
    std::printf(
        "%-34s %8.1f MB %9llu req %7.2f s wall %7.2f s cpu %8.1f MB/s(cpu) %7.1f MiB peak\n", what,
        r.mb, (unsigned long long)r.requests, r.wall, r.cpu, r.mb / r.cpu, r.rss);
}

}  // namespace

int main(int argc, char** argv) {
    size_t mb = 500;
    for (int i = 1; i + 1 < argc; ++i)
        if (std::strcmp(argv[i], "--mb") == 0) mb = size_t(std::atol(argv[i + 1]));
    fs::path dir = fs::temp_directory_path() / ("ribparse_bench_" + std::to_string(getpid()));
    fs::create_directories(dir);
    std::string small = writeAscii((dir / "small.rib").string(), std::max<size_t>(mb / 5, 1));
    std::string large = writeAscii((dir / "large.rib").string(), mb);
    std::printf("ribparse throughput, one thread, full checking, null target\n");
    Result rs = parseFile(small);
    report("ASCII PointsPolygons (1/5 size)", rs);
    Result rl = parseFile(large);
    report("ASCII PointsPolygons", rl);
    std::printf("peak memory growth from %.0f MB to %.0f MB of RIB: %.1f MiB\n", rs.mb, rl.mb,
                rl.rss - rs.rss);
    std::string binary = (dir / "small.brib").string();
    std::string gz = (dir / "small.rib.gz").string();
    convert(small, binary, RibWriter::Format::Binary, false);
    convert(small, gz, RibWriter::Format::Ascii, true);
    Result rb = parseFile(binary);
    report("binary RIB (same requests)", rb);
    Result rg = parseFile(gz);
    report("gzip ASCII RIB (same requests)", rg);
    std::printf("gzip: %.1f MB compressed = %.1f MB of RIB per cpu-second\n", rg.mb,
                rs.mb / rg.cpu);
    fs::remove_all(dir);
    return 0;
}
