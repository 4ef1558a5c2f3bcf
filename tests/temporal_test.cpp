// Temporal irradiance caching through the command line (book chapter 6, docs/temporal.md):
// shots of a few small frames rendered with Option "icache" "temporalaccuracy", their record
// counts per frame (--stats), their images against each other and against caches per frame,
// and the shot cache file.
#include <catch2/catch.hpp>
#include <filesystem>
#include <functional>
#include <regex>

#include "reyes/shot_cache.h"
#include "tests/support/image_metrics.h"
#include "tests/support/run_program.h"
#include "tests/support/temp_dir.h"

using reyes::test::ProgramResult;
using reyes::test::readRgb;
using reyes::test::runProgram;
using reyes::test::TempDir;

namespace {

const std::string reyesBin = std::string(REYES_BINARY_DIR) + "/bin/reyes";

ProgramResult runIn(const TempDir& dir, std::vector<std::string> args) {
    // Displays are relative: each run writes its frames in `dir`.
    std::vector<std::string> cmd = {"/bin/sh", "-c", ""};
    std::string line = "cd '" + dir.path.string() + "' && '" + reyesBin + "'";
    for (const std::string& a : args) line += " '" + a + "'";
    cmd[2] = line;
    return runProgram(cmd);
}

// A shot of `frames` frames of a box (open at the front) at 40x40: `world(n)` is what frame n
// adds to the room; `options` goes before the frames.
std::string shot(int frames, const std::string& options,
                 const std::function<std::string(int)>& world) {
    std::string rib = "Option \"icache\" \"float accuracy\" [0.3]\n" + options +
                      "Format 40 40 1\nPixelSamples 2 2\nShadingRate 1\n"
                      "Projection \"perspective\" \"fov\" [45]\nTranslate 0 0 3.2\n";
    char name[64];
    for (int n = 1; n <= frames; ++n) {
        std::snprintf(name, sizeof name, "frame.%d.exr", n);
        rib +=
            "FrameBegin " + std::to_string(n) + "\nDisplay \"" + name + "\" \"openexr\" \"rgba\"\n";
        rib += "WorldBegin\n" + world(n) +
               "Surface \"indirectmatte\" \"samples\" [48]\nColor [0.7 0.7 0.7]\n"
               "Polygon \"P\" [-1 -1 1  1 -1 1  1 -1 -1  -1 -1 -1]\n"
               "Polygon \"P\" [-1 1 -1  1 1 -1  1 1 1  -1 1 1]\n"
               "Polygon \"P\" [-1 -1 1  -1 1 1  1 1 1  1 -1 1]\n"
               "Color [0.6 0.1 0.1]\nPolygon \"P\" [-1 -1 -1  -1 1 -1  -1 1 1  -1 -1 1]\n"
               "Color [0.1 0.5 0.1]\nPolygon \"P\" [1 -1 1  1 1 1  1 1 -1  1 -1 -1]\n"
               "WorldEnd\nFrameEnd\n";
    }
    return rib;
}

std::string light(float intensity = 0.8f) {
    return "LightSource \"pointlight\" 1 \"from\" [0 0.8 0] \"intensity\" [" +
           std::to_string(intensity) + "] \"shadowname\" [\"raytrace\"]\n";
}

// A cube of side 0.5 on the floor at x.
std::string cube(float x) {
    return "AttributeBegin\nSurface \"indirectmatte\" \"samples\" [48]\nColor [0.8 0.7 0.3]\n"
           "Translate " +
           std::to_string(x) +
           " -0.75 0\n"
           "PointsPolygons [4 4 4 4 4 4] [0 1 2 3  4 7 6 5  0 4 5 1  1 5 6 2  2 6 7 3  3 7 4 0]\n"
           "\"P\" [-0.25 -0.25 -0.25  0.25 -0.25 -0.25  0.25 -0.25 0.25  -0.25 -0.25 0.25\n"
           "-0.25 0.25 -0.25  0.25 0.25 -0.25  0.25 0.25 0.25  -0.25 0.25 0.25]\nAttributeEnd\n";
}

const std::string kTemporal = "Option \"icache\" \"float temporalaccuracy\" [0.05]\n";

// What the record pass did in frame n (--stats' temporal.frame.N).
struct FrameCounts {
    long deleted = -1, expired = -1, made = -1, replaced = -1, reused = -1;
};
FrameCounts countsOf(const std::string& json, int n) {
    std::smatch m;
    const std::regex re(
        "\"" + std::to_string(n) +
        "\": \\{\\s*\"deleted\": (\\d+),\\s*\"expired\": (\\d+),\\s*\"made\": (\\d+),"
        "\\s*\"replaced\": (\\d+),\\s*\"reused\": (\\d+)");
    FrameCounts c;
    if (std::regex_search(json, m, re)) {
        c.deleted = std::stol(m[1]);
        c.expired = std::stol(m[2]);
        c.made = std::stol(m[3]);
        c.replaced = std::stol(m[4]);
        c.reused = std::stol(m[5]);
    }
    return c;
}

bool samePixels(const std::string& a, const std::string& b) {
    const reyes::test::Rgb x = readRgb(a), y = readRgb(b);
    return x.width > 0 && x.width == y.width && x.height == y.height && x.px == y.px;
}

}  // namespace

TEST_CASE("a static shot makes records in its first frame only, and every frame is the first",
          "[temporal]") {
    // Pixel samples at their centres: a frame's samples do not depend on its number, and a
    // still world gives every frame the same image.
    const std::string still = "Hider \"hidden\" \"jitter\" [0]\n";
    TempDir dir("temporal_static"), perFrame("temporal_static_pf");
    dir.write("shot.rib", shot(4, kTemporal + still, [](int) { return light(); }));
    perFrame.write("shot.rib", shot(4, still, [](int) { return light(); }));
    ProgramResult r = runIn(dir, {"--stats", "stats.json", "shot.rib"});
    REQUIRE(r.status == 0);
    REQUIRE(runIn(perFrame, {"shot.rib"}).status == 0);
    const std::string json = reyes::test::readFile(dir / "stats.json");
    const FrameCounts first = countsOf(json, 1);
    CHECK(first.made > 50);
    for (int n = 2; n <= 4; ++n) {
        const FrameCounts c = countsOf(json, n);
        CHECK(c.made == 0);
        CHECK(c.expired == 0);
        CHECK(c.reused == first.made);
        // Re-traced in the same world, every record's future estimate is its own irradiance:
        // tau is 1, no temporal gradient, and the frames are the first to the bit.
        CHECK(samePixels(dir / ("frame." + std::to_string(n) + ".exr"), dir / "frame.1.exr"));
    }
    // And the first is a cache of its own's but where neighbour clamping left gaps between
    // records (filled from them more loosely here, by records of their own there).
    const double e = reyes::test::relativeBlockRmse(readRgb(dir / "frame.1.exr"),
                                                    readRgb(perFrame / "frame.1.exr"), 4);
    CHECK(e < 0.01);
}

TEST_CASE("frames of a shot rendered alone are the frames rendered in the shot", "[temporal]") {
    TempDir dir("temporal_alone");
    const std::string rib =
        shot(4, kTemporal + "Option \"icache\" \"string shotfile\" [\"shot.icshot\"]\n",
             [](int n) { return light() + cube(-0.5f + 0.12f * float(n)); });
    dir.write("shot.rib", rib);
    REQUIRE(runIn(dir, {"shot.rib"}).status == 0);
    REQUIRE(std::filesystem::exists(dir / "shot.icshot"));
    // icache info reads shot cache files: the birth frames, lifespans, and a row per frame.
    const ProgramResult info =
        runProgram({std::string(REYES_BINARY_DIR) + "/bin/icache", "info", dir / "shot.icshot"});
    CHECK(info.status == 0);
    CHECK(info.out.find("shot: 4 frames, a^t 0.05, delta t_max 20, interpolated") !=
          std::string::npos);
    CHECK(info.out.find("born in frames 1 - ") != std::string::npos);
    CHECK(info.out.find("lifespans at a^t 0.05") != std::string::npos);
    CHECK(std::regex_search(info.out, std::regex("\\n    3 +[0-9]+ +[0-9]+ ")));
    // From the shot cache file another process wrote; then with no file at all (the run
    // makes the record pass itself); then the split form: --icache-pass, then a frame.
    TempDir fromFile("temporal_alone_file"), alone("temporal_alone_none"),
        split("temporal_alone_split");
    fromFile.write("shot.rib", rib);
    std::filesystem::copy_file(dir / "shot.icshot", fromFile / "shot.icshot");
    alone.write("shot.rib", rib);
    split.write("shot.rib", rib);
    REQUIRE(runIn(fromFile, {"--frames", "3", "shot.rib"}).status == 0);
    REQUIRE(runIn(alone, {"--frames", "3", "shot.rib"}).status == 0);
    REQUIRE(runIn(split, {"--icache-pass", "shot.rib"}).status == 0);
    CHECK_FALSE(std::filesystem::exists(split / "frame.1.exr"));  // the record pass makes no image
    REQUIRE(runIn(split, {"--frames", "2", "shot.rib"}).status == 0);
    CHECK(samePixels(fromFile / "frame.3.exr", dir / "frame.3.exr"));
    CHECK(samePixels(alone / "frame.3.exr", dir / "frame.3.exr"));
    CHECK(samePixels(split / "frame.2.exr", dir / "frame.2.exr"));
    CHECK_FALSE(std::filesystem::exists(alone / "frame.2.exr"));
}

TEST_CASE("a frame rendered alone records the shot only as far as it needs", "[temporal]") {
    // delta t_max 2: frame 2's records are born at frames 1-2 and replaced by frame 4 at the
    // latest. --frames 2 without a shot file records frames 1-4 of the 8 and gives the frame
    // of the whole shot, to the bit.
    TempDir whole("temporal_partial_whole"), part("temporal_partial");
    const std::string rib = shot(8, kTemporal + "Option \"icache\" \"int maxlifespan\" [2]\n",
                                 [](int n) { return light() + cube(-0.5f + 0.12f * float(n)); });
    whole.write("shot.rib", rib);
    part.write("shot.rib", rib);
    REQUIRE(runIn(whole, {"shot.rib"}).status == 0);
    REQUIRE(runIn(part, {"--frames", "2", "--stats", "stats.json", "shot.rib"}).status == 0);
    const std::string json = reyes::test::readFile(part / "stats.json");
    CHECK(countsOf(json, 4).made >= 0);
    CHECK(countsOf(json, 5).made == -1);  // not recorded
    CHECK(samePixels(part / "frame.2.exr", whole / "frame.2.exr"));
    CHECK_FALSE(std::filesystem::exists(part / "frame.3.exr"));
    // A shot file written so holds frames 1-4: a later frame says so and records again.
    REQUIRE(runIn(part, {"--frames", "2", "--shot-cache", "s.icshot", "shot.rib"}).status == 0);
    const ProgramResult later =
        runIn(part, {"--frames", "7", "--shot-cache", "s.icshot", "shot.rib"});
    REQUIRE(later.status == 0);
    CHECK(later.err.find("does not hold frame 7 (it holds frames 1-4)") != std::string::npos);
    CHECK(samePixels(part / "frame.7.exr", whole / "frame.7.exr"));
}

TEST_CASE("a moving object's records expire where its light changes, and follow it", "[temporal]") {
    TempDir dir("temporal_moving");
    dir.write("shot.rib",
              shot(3, kTemporal + "Option \"icache\" \"string shotfile\" [\"shot.icshot\"]\n",
                   [](int n) { return light() + cube(-0.55f + 0.1f * float(n)); }));
    ProgramResult r = runIn(dir, {"--icache-pass", "--stats", "stats.json", "shot.rib"});
    REQUIRE(r.status == 0);
    reyes::ShotCache s;
    std::string why;
    REQUIRE(s.load(dir / "shot.icshot", &why));
    REQUIRE(s.frames().size() == 3);
    // Records of frame 1 that frame 2 no longer uses lie near the cube (x from -0.7 to -0.2
    // at frame 1), where its light changes: there the share that expires is many times the
    // far half's (x > 0.4 below the ceiling), which keeps nearly all of its records (corners
    // there see the cube too). Those on the cube itself moved with it.
    size_t near = 0, expiredNear = 0, far = 0, expiredFar = 0, onCube = 0;
    for (const icache::Record& rec : s.records()) {
        if (rec.time != 1) continue;
        const bool expired = !icache::temporallyValid(rec, 2, s.settings);
        if (rec.P.x > 0.4f && rec.P.y < 0.9f) {
            ++far;
            expiredFar += expired;
        } else if (rec.P.x < -0.1f) {
            ++near;
            expiredNear += expired;
        }
        reyes::Mat4 m;
        if (s.motion(rec, 2, m) && m != reyes::Mat4(1.0f)) {
            ++onCube;
            CHECK(reyes::ShotCache::carried(rec, m).P.x == Approx(rec.P.x + 0.1f).margin(1e-4));
        }
    }
    INFO("near " << expiredNear << "/" << near << " expired, far " << expiredFar << "/" << far);
    REQUIRE(far > 20);
    REQUIRE(near > 20);
    CHECK(double(expiredFar) < 0.05 * double(far));
    CHECK(double(expiredNear) / double(near) > 5 * std::max(1.0, double(expiredFar)) / double(far));
    CHECK(onCube > 0);
    const std::string json = reyes::test::readFile(dir / "stats.json");
    CHECK(countsOf(json, 2).expired >= long(expiredNear + expiredFar));
}

TEST_CASE("an expiring record is made again at its place, the same where nothing changed",
          "[temporal]") {
    // A still world whose records live 2 frames: frame 3 replaces all of frame 1's. Made
    // again where they were, from their own directions (book §6.5: p_l = p_i), they are
    // what they were, with the radii neighbour clamping gave them (clamped again, among
    // other records in another order, they came out 0.95% off). Frame 3 is frame 1 but for
    // a few records in gaps: frame 1's prepass tested coverage with radii not yet clamped
    // by the records made after.
    const std::string still = "Hider \"hidden\" \"jitter\" [0]\n";
    TempDir dir("temporal_inplace");
    dir.write("shot.rib", shot(3, kTemporal + "Option \"icache\" \"int maxlifespan\" [2]\n" + still,
                               [](int) { return light(); }));
    REQUIRE(runIn(dir, {"--stats", "stats.json", "shot.rib"}).status == 0);
    const std::string json = reyes::test::readFile(dir / "stats.json");
    const FrameCounts first = countsOf(json, 1), third = countsOf(json, 3);
    INFO("frame 1 made " << first.made << "; frame 3 expired " << third.expired << ", replaced "
                         << third.replaced << ", made " << third.made);
    CHECK(third.expired == first.made);
    CHECK(double(third.replaced) > 0.9 * double(third.expired));
    CHECK(double(third.made) < 1.15 * double(third.replaced));
    const double step = reyes::test::relativeBlockRmse(readRgb(dir / "frame.3.exr"),
                                                       readRgb(dir / "frame.1.exr"), 4);
    INFO("frame 3 against frame 1: " << step);
    CHECK(step < 0.005);
}

TEST_CASE("records made where a moving object hid the floor end where it uncovers it",
          "[temporal]") {
    // The cube slides 0.1 a frame. Along its silhouette the depth test lets some floor points
    // under it make records: they see almost no light, and stay so while the cube covers
    // them (tau = 1). Uncovered, they would show as dark blotches in its trail for up to
    // delta t_max frames; they end where the cube has moved off them. (Kept, the worst
    // frame here was 3.2% off a cache of its own; now 2.3%.)
    TempDir dir("temporal_uncovered"), perFrame("temporal_uncovered_pf");
    auto world = [](int n) { return light() + cube(-0.5f + 0.1f * float(n)); };
    dir.write("shot.rib", shot(6, kTemporal, world));
    perFrame.write("shot.rib", shot(6, "", world));
    REQUIRE(runIn(dir, {"--stats", "stats.json", "shot.rib"}).status == 0);
    REQUIRE(runIn(perFrame, {"shot.rib"}).status == 0);
    const std::string json = reyes::test::readFile(dir / "stats.json");
    std::smatch m;
    REQUIRE(std::regex_search(json, m, std::regex("\"uncovered\": (\\d+)")));
    CHECK(std::stol(m[1]) > 0);

    double worst = 0;
    for (int n = 2; n <= 6; ++n) {
        const std::string name = "frame." + std::to_string(n) + ".exr";
        worst = std::max(worst, reyes::test::relativeBlockRmse(readRgb(dir / name),
                                                               readRgb(perFrame / name), 4));
    }
    INFO("worst frame against a cache of its own: " << worst);
    CHECK(worst < 0.028);
}

TEST_CASE("a frame rendered from the shot makes records only at points the eye sees",
          "[temporal]") {
    // The shipped cube in a box at 64x64, frames 1-3: the frames have no visibility pass, and
    // REYES shades the cube's far faces and the floor under it, where the shot made no record
    // (its depth test found them hidden). An eye ray tells them: 34 records of the frames'
    // own without it, 9 with it (where the shot's records leave a gap the eye sees).
    TempDir dir("temporal_frames_hidden");
    const std::string scene = std::string(REYES_SOURCE_DIR) + "/scenes/temporal/cube_in_box.rib";
    REQUIRE(runIn(dir, {"--res", "64", "64", "--frames", "1-3", "--stats", "stats.json", scene})
                .status == 0);
    const std::string json = reyes::test::readFile(dir / "stats.json");
    std::smatch m;
    REQUIRE(
        std::regex_search(json, m, std::regex("\"irradiance\": \\{[^}]*\"records_made\": (\\d+)")));
    INFO("the frames made " << m[1] << " records of their own");
    CHECK(std::stol(m[1]) < 20);
    // The split form: those few records' hits are shaded, not read from a lattice baked for
    // them (240k lattice points for 9 records).
    REQUIRE(runIn(dir, {"--res", "64", "64", "--frames", "1-3", "--icache-pass", "--shot-cache",
                        "s.icshot", scene})
                .status == 0);
    REQUIRE(runIn(dir, {"--res", "64", "64", "--frames", "1-3", "--shot-cache", "s.icshot",
                        "--stats", "frames.json", scene})
                .status == 0);
    const std::string frames = reyes::test::readFile(dir / "frames.json");
    std::smatch made, baked;
    REQUIRE(std::regex_search(frames, made,
                              std::regex("\"irradiance\": \\{[^}]*\"records_made\": (\\d+)")));
    REQUIRE(std::regex_search(frames, baked,
                              std::regex("\"irradiance\": \\{[^}]*\"hitlight_baked\": (\\d+)")));
    CHECK(std::stol(made[1]) > 0);
    CHECK(std::stol(baked[1]) == 0);
}

TEST_CASE("temporal gradients follow a light that brightens frame by frame", "[temporal]") {
    // Indirect light is linear in the light: with intensity 0.8 (1 + 0.04 (n - 1)) every
    // record's E grows by 4% of E_1 a frame, which the extrapolated gradient (eq. 6.6, E(t+1) -
    // E(t) from the future estimate) carries exactly; a^t 0.2 keeps frame 1's records for
    // 6 frames. A cache per frame makes the same records (the same places and rays) anew.
    // (Frame 4's error is the gaps', as frame 1's is.)
    auto ramp = [](int n) { return light(0.8f * (1.0f + 0.04f * float(n - 1))); };
    const std::string temporalAt = "Option \"icache\" \"float temporalaccuracy\" [0.2]\n";
    TempDir perFrame("temporal_ramp_pf"), extrapolated("temporal_ramp_ex"),
        none("temporal_ramp_none");
    perFrame.write("shot.rib", shot(4, "", ramp));
    extrapolated.write(
        "shot.rib",
        shot(4, temporalAt + "Option \"icache\" \"string temporalgradients\" [\"extrapolated\"]\n",
             ramp));
    none.write(
        "shot.rib",
        shot(4, temporalAt + "Option \"icache\" \"string temporalgradients\" [\"none\"]\n", ramp));
    REQUIRE(runIn(perFrame, {"shot.rib"}).status == 0);
    REQUIRE(runIn(extrapolated, {"--stats", "stats.json", "shot.rib"}).status == 0);
    REQUIRE(runIn(none, {"shot.rib"}).status == 0);
    const std::string json = reyes::test::readFile(extrapolated / "stats.json");
    CHECK(countsOf(json, 4).made == 0);
    const reyes::test::Rgb reference = readRgb(perFrame / "frame.4.exr");
    const double withGradients =
        reyes::test::relativeBlockRmse(readRgb(extrapolated / "frame.4.exr"), reference, 4);
    const double without =
        reyes::test::relativeBlockRmse(readRgb(none / "frame.4.exr"), reference, 4);
    CHECK(withGradients < 0.002);
    CHECK(without > 0.01);
    // Frame 1 is the same either way (but for the gaps between records, filled loosely).
    CHECK(reyes::test::relativeBlockRmse(readRgb(extrapolated / "frame.1.exr"),
                                         readRgb(perFrame / "frame.1.exr"), 4) < 0.01);
}

TEST_CASE("bad shot cache files and a record pass with nowhere to write are reported",
          "[temporal]") {
    TempDir dir("temporal_bad");
    dir.write("shot.rib", shot(2, kTemporal, [](int) { return light(); }));
    // --icache-pass needs a file to write: an error (exit 1) that says what to give.
    ProgramResult pass = runIn(dir, {"--icache-pass", "shot.rib"});
    CHECK(pass.status == 1);
    CHECK(pass.err.find("--icache-pass: no shot cache file") != std::string::npos);
    // A damaged shot file: a warning naming it, the record pass run again, the frames made.
    dir.write("bad.icshot", "RYSHOT\\0\\0 not a shot");
    ProgramResult r = runIn(dir, {"--shot-cache", "bad.icshot", "shot.rib"});
    CHECK(r.status == 0);
    CHECK(r.err.find("bad.icshot") != std::string::npos);
    CHECK(std::filesystem::exists(dir / "frame.2.exr"));
    // ... and the good one written in its place is read by the next run without a warning.
    ProgramResult again = runIn(dir, {"--shot-cache", "bad.icshot", "--frames", "2", "shot.rib"});
    CHECK(again.status == 0);
    CHECK(again.err.find("icache") == std::string::npos);
}
