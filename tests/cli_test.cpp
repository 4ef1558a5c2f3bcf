// The command-line contract of reyes: options, exit statuses, diagnostics format, stats JSON.
#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <regex>

#include "icache/cache.h"
#include "tests/support/image_metrics.h"
#include "tests/support/run_program.h"
#include "tests/support/temp_dir.h"

using reyes::test::ProgramResult;
using reyes::test::runProgram;
namespace fs = std::filesystem;

namespace {

const std::string reyesBin = std::string(REYES_BINARY_DIR) + "/bin/reyes";
const std::string scenes = std::string(REYES_SOURCE_DIR) + "/scenes";

ProgramResult runReyes(std::vector<std::string> args, const std::string& input = "") {
    args.insert(args.begin(), reyesBin);
    return runProgram(args, input);
}

std::string tempPath(const std::string& name) {
    return (fs::temp_directory_path() / ("reyes_cli_" + std::to_string(getpid()) + "_" + name))
        .string();
}

using reyes::test::readFile;

// The number after "key": in a JSON text (enough for our flat checks).
double jsonNumber(const std::string& json, const std::string& key) {
    std::smatch m;
    std::regex re("\"" + key + "\": ([-0-9.e+]+)");
    if (!std::regex_search(json, m, re)) return -1;
    return std::stod(m[1]);
}

}  // namespace

TEST_CASE("option --version and --help exit 0", "[cli]") {
    ProgramResult v = runReyes({"--version"});
    CHECK(v.status == 0);
    CHECK(v.out.rfind("reyes 0.1.0", 0) == 0);
    ProgramResult h = runReyes({"--help"});
    CHECK(h.status == 0);
    CHECK(h.out.find("usage: reyes [options] FILE.rib") != std::string::npos);
    CHECK(h.out.find("--parse-only") != std::string::npos);
}

TEST_CASE("a bad command line exits 2 with a one-line reason", "[cli]") {
    struct Case {
        std::vector<std::string> args;
        std::string message;
    };
    std::vector<Case> cases = {
        {{"--bogus", "x.rib"}, "reyes: error: unknown option '--bogus'"},
        {{"--parse-only"}, "reyes: error: no input files (use - for standard input)"},
        {{"--res", "640", "x.rib"},
         "reyes: error: --res needs two positive integers up to "
         "65536, not '640 x.rib'"},
        {{"--res", "0", "480", "x.rib"},
         "reyes: error: --res needs two positive integers up to "
         "65536, not '0 480'"},
        {{"--threads", "0", "x.rib"}, "reyes: error: --threads needs a positive integer, not '0'"},
        {{"--frames", "5-2", "x.rib"},
         "reyes: error: --frames needs A-B, A, A- or a comma list of those, not '5-2'"},
        {{"-o"}, "reyes: error: -o needs a value"},
        {{"--binary", "x.rib"}, "reyes: error: --binary and --gzip go with --catrib"},
    };
    for (const Case& c : cases) {
        INFO(c.message);
        ProgramResult r = runReyes(c.args);
        CHECK(r.status == 2);
        CHECK(r.err.rfind(c.message + "\n", 0) == 0);
    }
}

TEST_CASE("option --parse-only: clean scenes exit 0 silently", "[cli]") {
    for (const char* scene : {"default.rib", "primitives.rib", "motion.rib"}) {
        INFO(scene);
        ProgramResult r = runReyes({"--parse-only", scenes + "/" + scene});
        CHECK(r.status == 0);
        CHECK(r.err.empty());
    }
}

TEST_CASE("input errors exit 1 with FILE:LINE:COL diagnostics; rendering goes on", "[cli]") {
    std::string path = tempPath("errors.rib");
    std::ofstream(path) << "Format 64 64 1\nWorldBegin\nSphere 1 -1 1\nSpheer 1\n"
                           "Polygon \"P\" [0 0 0 1 0 0 1 1 0 0]\nWorldEnd\n";
    ProgramResult r = runReyes({"--parse-only", path});
    CHECK(r.status == 1);
    CHECK(r.err == path +
                       ":3:1: error: Sphere: argument 4: expected a number, found a request "
                       "name\n"
                       "" +
                       path + ":4:1: error: unknown request 'Spheer'\n" + path +
                       ":5:1: error: Polygon: \"P\" has 10 values, not a multiple of 3\n");
    fs::remove(path);
}

TEST_CASE("ErrorHandler \"abort\" and severe errors exit 3", "[cli]") {
    ProgramResult r = runReyes({"--parse-only", "-"}, "ErrorHandler \"abort\"\nWorldBegin\nFoo\n");
    CHECK(r.status == 3);
    CHECK(r.err == "<stdin>:3:1: error: unknown request 'Foo'\nreyes: render aborted\n");
}

TEST_CASE("a missing input file is an error (exit 1), not a crash", "[cli]") {
    ProgramResult r = runReyes({"--parse-only", "/nonexistent/scene.rib"});
    CHECK(r.status == 1);
    CHECK(r.err ==
          "reyes: error: cannot open \"/nonexistent/scene.rib\": No such file or "
          "directory\n");
}

TEST_CASE("standard input and several files make one session", "[cli]") {
    std::string options = tempPath("options.rib");
    std::ofstream(options) << "Format 32 32 1\n";
    ProgramResult r = runReyes({"--catrib", options, "-"}, "WorldBegin\nWorldEnd\n");
    CHECK(r.status == 0);
    CHECK(r.out == "Format 32 32 1\nWorldBegin\nWorldEnd\n");
    fs::remove(options);
}

TEST_CASE("option --catrib prints normalised RIB; -o and --res apply to it", "[cli]") {
    std::string rib =
        "Format 640 480 1\nFrameBegin 1\nDisplay \"a.exr\" \"openexr\" \"rgba\"\n"
        "Display \"+b.exr\" \"openexr\" \"z\"\nWorldBegin WorldEnd FrameEnd\n"
        "FrameBegin 2\nDisplay \"c.exr\" \"openexr\" \"rgba\"\nWorldBegin WorldEnd "
        "FrameEnd\n";
    ProgramResult r = runReyes({"--catrib", "-o", "shot.#4f.exr", "--res", "320", "240", "-"}, rib);
    CHECK(r.status == 0);
    CHECK(r.out ==
          "Format 320 240 1\n"
          "FrameBegin 1\n"
          "  Display \"shot.#4f.exr\" \"openexr\" \"rgba\"\n"
          "  Display \"+b.exr\" \"openexr\" \"z\"\n"
          "  WorldBegin\n  WorldEnd\n"
          "FrameEnd\n"
          "FrameBegin 2\n"
          "  Display \"shot.#4f.exr\" \"openexr\" \"rgba\"\n"
          "  WorldBegin\n  WorldEnd\n"
          "FrameEnd\n");
    // --res without any Format in the input still sets the resolution.
    ProgramResult s = runReyes({"--catrib", "--res", "100", "50", "-"}, "WorldBegin WorldEnd\n");
    CHECK(s.out == "Format 100 50 1\nWorldBegin\nWorldEnd\n");
}

TEST_CASE("option --frames selects frames", "[cli]") {
    std::string rib;
    for (int f = 1; f <= 5; ++f)
        rib += "FrameBegin " + std::to_string(f) + "\nWorldBegin\nWorldEnd\nFrameEnd\n";
    ProgramResult r = runReyes({"--catrib", "--frames", "2-3,5", "-"}, rib);
    CHECK(r.status == 0);
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 12);
    CHECK(r.out.find("FrameBegin 2\n") != std::string::npos);
    CHECK(r.out.find("FrameBegin 3\n") != std::string::npos);
    CHECK(r.out.find("FrameBegin 5\n") != std::string::npos);
    CHECK(r.out.find("FrameBegin 4\n") == std::string::npos);
}

TEST_CASE("option --stats writes the JSON counters", "[cli]") {
    std::string stats = tempPath("stats.json");
    ProgramResult r = runReyes({"--parse-only", "--stats", stats, scenes + "/motion.rib"});
    CHECK(r.status == 0);
    std::string json = readFile(stats);
    CHECK(jsonNumber(json, "frames") == 3);
    CHECK(jsonNumber(json, "total_s") >= 0);
    CHECK(jsonNumber(json, "parse_s") >= 0);
    CHECK(jsonNumber(json, "peak_rss_bytes") > 1e5);
    CHECK(jsonNumber(json, "requests") == 70);  // the request names in motion.rib, counted by hand
    CHECK(jsonNumber(json, "bytes") == double(fs::file_size(scenes + "/motion.rib")));
    CHECK(json.find("\"time\": {") != std::string::npos);
    CHECK(json.find("\"ribparse\": {") != std::string::npos);
    fs::remove(stats);
}

TEST_CASE("binary and gzip output from --catrib reads back", "[cli]") {
    std::string gz = tempPath("scene.rib.gz");
    ProgramResult w = runReyes({"--catrib", "--binary", "--gzip", scenes + "/primitives.rib"});
    REQUIRE(w.status == 0);
    CHECK(uint8_t(w.out[0]) == 0x1f);
    std::ofstream(gz, std::ios::binary) << w.out;
    ProgramResult ascii = runReyes({"--catrib", scenes + "/primitives.rib"});
    ProgramResult back = runReyes({"--catrib", gz});
    CHECK(back.status == 0);
    CHECK(back.out == ascii.out);
    fs::remove(gz);
}

TEST_CASE("a closed output pipe ends reyes quietly, not by SIGPIPE", "[cli]") {
    std::string rib;
    for (int i = 0; i < 200000; ++i) rib += "Sphere 1 -1 1 360\n";
    ProgramResult r = runProgram({reyesBin, "--catrib", "-"}, rib, 1000);
    CHECK(r.signal == 0);
    CHECK(r.status >= 0);
}

TEST_CASE("option --progress reports on stderr", "[cli]") {
    ProgramResult r = runReyes({"--parse-only", "--progress", scenes + "/primitives.rib"});
    CHECK(r.status == 0);
    CHECK(r.err.find("100%") != std::string::npos);
}

TEST_CASE("obj2rib converts OBJ faces and reports bad ones with file and line", "[cli][obj2rib]") {
    const std::string bin = std::string(REYES_BINARY_DIR) + "/bin/obj2rib";
    const std::string obj = tempPath("quad.obj"), mtl = tempPath("quad.mtl");
    std::ofstream(mtl) << "newmtl red\nKd 0.8 0.1 0.1\n";
    std::ofstream(obj) << "mtllib " << fs::path(mtl).filename().string() << "\n"
                       << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n"
                       << "usemtl red\nf 1//1 2//1 3//1 4//1\n";
    ProgramResult r = runProgram({bin, "--surface", "matte", obj});
    INFO(r.err);
    CHECK(r.status == 0);
    CHECK(r.out.find("Color [0.8 0.1 0.1]") != std::string::npos);
    CHECK(r.out.find("PointsPolygons [4 ]") != std::string::npos);
    CHECK(r.out.find("\"N\" [0 0 1 0 0 1 0 0 1 0 0 1 ]") != std::string::npos);
    // What it writes renders without complaint.
    const std::string rib = tempPath("quad.rib");
    std::ofstream(rib)
        << "Format 8 8 1\nProjection \"perspective\"\nTranslate -0.5 -0.5 3\nWorldBegin\n"
        << r.out << "WorldEnd\n";
    const std::string image = tempPath("quad.exr");
    ProgramResult rendered = runReyes({"-o", image, rib});
    INFO(rendered.err);
    CHECK(rendered.status == 0);
    fs::remove(image);
    std::ofstream(obj) << "v 0 0 0\nv 1 0 0\nf 1 2 7\n";
    r = runProgram({bin, obj});
    CHECK(r.status == 1);
    CHECK(r.err.find(":3: error: index 7 out of range") != std::string::npos);
    fs::remove(obj);
    fs::remove(mtl);
    fs::remove(rib);
}

TEST_CASE("option --preview writes a splatted preview beside the final render's name",
          "[cli][preview]") {
    const std::string dir = tempPath("preview");
    fs::create_directories(dir);
    const std::string rib = dir + "/box.rib";
    {
        std::ofstream f(rib);
        f << "Option \"icache\" \"float accuracy\" [0.3] \"string file\" [\"" << dir
          << "/box.icache\"] \"string mode\" [\"w\"]\n"
             "Format 64 64 1\nProjection \"perspective\" \"fov\" [45]\nDisplay \""
          << dir
          << "/box.exr\" \"openexr\" \"rgba\"\nTranslate 0 0 3\nWorldBegin\n"
             "LightSource \"pointlight\" 1 \"from\" [0 0.5 0] \"intensity\" [0.5]\n"
             "Surface \"indirectmatte\" \"samples\" [128]\n"
             "Polygon \"P\" [-1 -1 1  1 -1 1  1 -1 -1  -1 -1 -1]\n"
             "Polygon \"P\" [-1 1 -1  1 1 -1  1 1 1  -1 1 1]\n"
             "Polygon \"P\" [-1 -1 1  -1 1 1  1 1 1  1 -1 1]\n"
             "Color [0.8 0.2 0.1]\nPolygon \"P\" [-1 -1 -1  -1 1 -1  -1 1 1  -1 -1 1]\n"
             "Color [0.1 0.6 0.2]\nPolygon \"P\" [1 -1 1  1 1 1  1 1 -1  1 -1 -1]\nWorldEnd\n";
    }
    const std::string stats = dir + "/stats.json";
    ProgramResult r = runReyes({"--preview", "--preview-samples", "128", "--stats", stats, rib});
    INFO(r.err);
    CHECK(r.status == 0);
    CHECK(r.err.find("reyes: preview of frame 0: " + dir + "/box.preview.exr") !=
          std::string::npos);
    CHECK(fs::exists(dir + "/box.preview.exr"));
    CHECK(!fs::exists(dir + "/box.exr"));  // the final render is left alone
    std::string json = readFile(stats);
    const double fromEmpty = jsonNumber(json, "records_made");
    CHECK(fromEmpty > 10);
    CHECK(jsonNumber(json, "uncovered_pixels") == 0);

    // Threads change nothing: one core and all give the same file.
    ProgramResult one = runReyes({"--preview", "--preview-samples", "128", "--threads", "1", "-o",
                                  dir + "/one.png", "--stats", dir + "/one.json", rib});
    ProgramResult all = runReyes({"--preview", "--preview-samples", "128", "-o", dir + "/all.png",
                                  "--stats", dir + "/all.json", rib});
    CHECK(one.status == 0);
    CHECK(all.status == 0);
    CHECK(jsonNumber(readFile(dir + "/one.json"), "records_made") == fromEmpty);
    CHECK(jsonNumber(readFile(dir + "/all.json"), "records_made") == fromEmpty);
    CHECK(readFile(dir + "/one.png").size() > 1000);
    CHECK(readFile(dir + "/one.png") == readFile(dir + "/all.png"));  // PNG: no render time in it

    // From the records of the final render: few or none are needed.
    ProgramResult final = runReyes({rib});
    CHECK(final.status == 0);
    REQUIRE(fs::exists(dir + "/box.icache"));
    r = runReyes(
        {"--preview-cache", dir + "/box.icache", "-o", dir + "/again.png", "--stats", stats, rib});
    CHECK(r.status == 0);
    CHECK(fs::exists(dir + "/again.png"));
    json = readFile(stats);
    CHECK(jsonNumber(json, "loaded_records") > 10);
    CHECK(jsonNumber(json, "records_made") < 0.2 * fromEmpty);
    CHECK(jsonNumber(json, "uncovered_pixels") == 0);

    // A damaged cache file is reported and ignored: the preview makes its own records.
    {
        std::ofstream f(dir + "/bad.icache", std::ios::binary);
        f << "not a cache";
    }
    r = runReyes({"--preview-cache", dir + "/bad.icache", "-o", dir + "/bad.exr", rib});
    CHECK(r.status == 0);
    CHECK(r.err.find("--preview-cache:") != std::string::npos);
    CHECK(fs::exists(dir + "/bad.exr"));

    for (auto args : std::vector<std::vector<std::string>>{{"--preview-accuracy", "-1", rib},
                                                           {"--preview-sampler", "hemicube", rib},
                                                           {"--preview", "--catrib", rib}}) {
        ProgramResult bad = runReyes(args);
        CHECK(bad.status == 2);
    }
    fs::remove_all(dir);
}

TEST_CASE("icache info shows the frames records were born in and their lifespans",
          "[cli][icache][temporal]") {
    // Three records: two born in frame 0 (one static, tau 1; one whose light grows 2% a
    // frame), one in frame 3 that changes by 10% (eq. 6.4 at a^t 0.05: 20, 3 and 1 frames).
    icache::Cache cache;
    const float taus[3] = {1.0f, 1.02f, 1.1f}, frames[3] = {0, 0, 3};
    for (int i = 0; i < 3; ++i) {
        icache::Record r;
        r.P = icache::Vec3(float(i), 0, 0);
        r.E = icache::Color(0.5f);
        r.R = 1.0f;
        r.Roriginal = 1.0f;
        r.Rmax = 1.0f;
        r.time = frames[i];
        r.tau = taus[i];
        cache.insert(r);
    }
    const std::string file = tempPath("temporal.cache");
    REQUIRE(cache.save(file));
    const std::string tool = std::string(REYES_BINARY_DIR) + "/bin/icache";
    ProgramResult plain = runProgram({tool, "info", file});
    ProgramResult timed = runProgram({tool, "info", file, "--temporalaccuracy", "0.05"});
    fs::remove(file);
    INFO(plain.out << plain.err << timed.out << timed.err);
    REQUIRE(plain.status == 0);
    CHECK(plain.out.find("born in frames 0 - 3: 0: 2 3: 1") != std::string::npos);
    CHECK(plain.out.find("temporal ratio tau: min 1, median 1.02, max 1.1") != std::string::npos);
    CHECK(plain.out.find("lifespans") == std::string::npos);
    REQUIRE(timed.status == 0);
    CHECK(timed.out.find("lifespans at a^t 0.05, delta t_max 20: min 1, median 3, max 20 frames") !=
          std::string::npos);
}

TEST_CASE("exrdiff --flicker: frame-to-frame changes the reference does not have",
          "[cli][exrdiff][temporal]") {
    // References 0.5, 0.5, 0.5; images 0.5, 0.55, 0.5: both frame pairs change by 0.05 where
    // the reference is still, so F = 0.05 / 0.5 = 0.1. An image steadily 0.02 off the
    // reference does not flicker (F = 0), and a change the reference makes too is no flicker.
    auto write = [](const std::string& path, float v) {
        reyes::test::Rgb image{16, 16, std::vector<float>(16 * 16 * 3, v)};
        reyes::test::writeRgb(path, image);
    };
    std::vector<std::string> I, R, S, M;
    const float images[3] = {0.5f, 0.55f, 0.5f}, moving[3] = {0.25f, 0.5f, 0.75f};
    for (int t = 0; t < 3; ++t) {
        I.push_back(tempPath("I" + std::to_string(t) + ".exr"));
        R.push_back(tempPath("R" + std::to_string(t) + ".exr"));
        S.push_back(tempPath("S" + std::to_string(t) + ".exr"));
        M.push_back(tempPath("M" + std::to_string(t) + ".exr"));
        write(I.back(), images[t]);
        write(R.back(), 0.5f);
        write(S.back(), 0.52f);
        write(M.back(), moving[t]);
    }
    const std::string tool = std::string(REYES_BINARY_DIR) + "/bin/exrdiff";
    auto run = [&](const std::vector<std::string>& a, const std::vector<std::string>& b) {
        std::vector<std::string> args{tool, "--flicker"};
        args.insert(args.end(), a.begin(), a.end());
        args.push_back("--");
        args.insert(args.end(), b.begin(), b.end());
        return runProgram(args);
    };
    ProgramResult flickers = run(I, R), steady = run(S, R), follows = run(M, M),
                  wrong = run({I[0]}, {R[0]});
    for (const auto& v : {I, R, S, M})
        for (const std::string& f : v) fs::remove(f);
    INFO(flickers.out << flickers.err << steady.out << follows.out);
    REQUIRE(flickers.status == 0);
    // (Half floats: 0.55 is stored as 0.5498.)
    CHECK(flickers.out.find("flicker F 0.09") != std::string::npos);
    CHECK(flickers.out.find("over 2 frame pairs and 4 blocks of 8x8") != std::string::npos);
    CHECK(steady.out.find("flicker F 0.00000") != std::string::npos);
    CHECK(follows.out.find("flicker F 0.00000") != std::string::npos);
    CHECK(wrong.status == 2);
}

TEST_CASE("a photon pass through the command line writes a map photonmap reads", "[cli][photon]") {
    // Hider "photon": no image, the map the floor names; `photonmap info` counts it, `dump`
    // lists its photons, a damaged file exits 1 naming it.
    const std::string map = tempPath("cli.gpm"), rib = tempPath("cli_photons.rib");
    std::ofstream(rib) << "Format 16 16 1\nHider \"photon\" \"int emit\" [5000]\nWorldBegin\n"
                          "LightSource \"pointlight\" 1 \"from\" [0 1 0]\n"
                          "Attribute \"photon\" \"string globalmap\" [\""
                       << map
                       << "\"]\n"
                          "Polygon \"P\" [-4 0 -4  -4 0 4  4 0 4  4 0 -4]\nWorldEnd\n";
    // The farm sees a pass whose output is the map (frames after it read it).
    ProgramResult listed = runProgram({reyesBin, "--list-frames", rib});
    INFO(listed.out << listed.err);
    CHECK(listed.out == "0\t0\t-\t-\tw\t1\t" + map + "\n");  // (frame 0: no FrameBegin)
    ProgramResult pass = runProgram({reyesBin, rib});
    INFO(pass.out << pass.err);
    REQUIRE(pass.status == 0);
    const std::string tool = std::string(REYES_BINARY_DIR) + "/bin/photonmap";
    ProgramResult info = runProgram({tool, "info", map});
    INFO(info.out << info.err);
    REQUIRE(info.status == 0);
    CHECK(info.out.find("(of 5000 emitted)") != std::string::npos);
    CHECK(info.out.find("bounces      0: ") != std::string::npos);
    ProgramResult dump = runProgram({tool, "dump", "--limit", "3", map});
    REQUIRE(dump.status == 0);
    CHECK(std::count(dump.out.begin(), dump.out.end(), '\n') == 4);  // a header and 3 photons
    {
        std::fstream f(map, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(100);
        f.put('\x7f');
    }
    ProgramResult damaged = runProgram({tool, "info", map});
    CHECK(damaged.status == 1);
    CHECK(damaged.err.find(map) != std::string::npos);
    CHECK(damaged.err.find("checksum") != std::string::npos);
    fs::remove(map);
    fs::remove(rib);
}
