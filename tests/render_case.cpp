// render_case: runs one data-driven image test, a folder of tests/render/ (tests/render/README.md):
// renders its scene from the folder and compares the image with its reference by exrdiff's
// relative RMSE, against each bound its test.cfg gives. The reference is a stored image (made
// by reference_scene, an analytic or converged render), or a second render made now (the same
// scene with other threads, a mirrored view) when the claim is that two renders agree.
// CTest runs it once per folder.
//   render_case DIR                     the test: exit 0 when every check holds
//   render_case DIR --write-reference   renders reference_scene into the reference file first
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "reyes/renderer.h"
#include "reyes/scene.h"
#include "ribparse/ribparse.h"
#include "tests/support/frame_compare.h"
#include "tests/support/image_metrics.h"

namespace fs = std::filesystem;
using namespace reyes;

namespace {

struct Check {
    enum Kind { RelRmse, Identical, Mean } kind = RelRmse;
    int block = 1;
    int channel = 0;    // Mean: r, g, b, a
    bool below = true;  // else above
    double bound = 0;
    int line = 0;
};

struct Case {
    std::string scene, reference, referenceScene, compareWith;
    int threads = 0, compareThreads = 0;
    char compareFlip = 0;                     // 'x' or 'y': the second render mirrored
    std::vector<std::array<int, 4>> exclude;  // pixel rectangles [x0, x1) x [y0, y1)
    std::vector<Check> checks;
};

bool fail(const std::string& where, const std::string& why) {
    std::fprintf(stderr, "%s: error: %s\n", where.c_str(), why.c_str());
    return false;
}

bool readBound(std::istringstream& words, Check& k) {
    std::string direction;
    if (!(words >> direction >> k.bound) || (direction != "below" && direction != "above"))
        return false;
    k.below = direction == "below";
    return true;
}

// test.cfg: "key = value" lines, "exclude X0 Y0 X1 Y1" and the checks; '#' comments.
bool readCase(const fs::path& file, Case& c) {
    std::ifstream in(file);
    if (!in) return fail(file.string(), "cannot be read");
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
        ++number;
        const std::string where = file.string() + ":" + std::to_string(number);
        if (size_t hash = line.find('#'); hash != std::string::npos) line.erase(hash);
        std::istringstream words(line);
        std::string first;
        if (!(words >> first)) continue;
        Check k;
        k.line = number;
        if (first == "relrmse") {
            std::string blockWord;
            if (!(words >> blockWord >> k.block) || blockWord != "block" || k.block < 1 ||
                !readBound(words, k))
                return fail(where, "expected 'relrmse block N below|above X'");
            c.checks.push_back(k);
            continue;
        }
        if (first == "mean") {
            k.kind = Check::Mean;
            std::string channel;
            static const std::string channels = "rgba";
            if (!(words >> channel) || channel.size() != 1 ||
                channels.find(channel[0]) == std::string::npos || !readBound(words, k))
                return fail(where, "expected 'mean r|g|b|a below|above X'");
            k.channel = int(channels.find(channel[0]));
            c.checks.push_back(k);
            continue;
        }
        if (first == "identical") {
            k.kind = Check::Identical;
            c.checks.push_back(k);
            continue;
        }
        if (first == "exclude") {
            std::array<int, 4> r{};
            if (!(words >> r[0] >> r[1] >> r[2] >> r[3]) || r[2] < r[0] || r[3] < r[1])
                return fail(where,
                            "expected 'exclude X0 Y0 X1 Y1' (pixels, X1 and Y1 past the end)");
            c.exclude.push_back(r);
            continue;
        }
        std::string equals, value;
        if (!(words >> equals >> value) || equals != "=")
            return fail(where, "expected 'key = value', 'exclude' or a check");
        auto number_of = [&](int& out) {
            try {
                out = std::stoi(value);
                return out >= 0;
            } catch (const std::exception&) {
                return false;
            }
        };
        if (first == "scene")
            c.scene = value;
        else if (first == "reference")
            c.reference = value;
        else if (first == "reference_scene")
            c.referenceScene = value;
        else if (first == "compare_with")
            c.compareWith = value;
        else if (first == "threads" || first == "compare_threads") {
            if (!number_of(first == "threads" ? c.threads : c.compareThreads))
                return fail(where, "expected a thread count (0: all)");
        } else if (first == "compare_flip") {
            if (value != "x" && value != "y") return fail(where, "expected compare_flip = x or y");
            c.compareFlip = value[0];
        } else
            return fail(where, "unknown key '" + first +
                                   "' (scene, threads, reference, reference_scene, compare_with, "
                                   "compare_threads, compare_flip)");
    }
    if (c.scene.empty()) return fail(file.string(), "needs a scene");
    if (c.reference.empty() == c.compareWith.empty())
        return fail(file.string(), "needs a reference or compare_with (one of them)");
    if (c.checks.empty()) return fail(file.string(), "has no check");
    for (const Check& k : c.checks)
        if (k.kind == Check::Identical && c.compareWith.empty())
            return fail(file.string() + ":" + std::to_string(k.line),
                        "'identical' compares two renders: it needs compare_with");
    return true;
}

// The first frame of `rib` (a file in the current folder), rendered in memory.
bool render(const std::string& rib, int threads, FrameBuffer& image) {
    Diagnostics diag(&std::cerr);
    bool got = false;
    RenderSettings settings;
    settings.threads = threads;
    settings.writeDisplays = false;
    settings.onImage = [&](const FrameBuffer& fb, const FrameScene&) {
        if (!got) image = fb;
        got = true;
    };
    SceneBuilder builder(diag, [&](FrameScene& frame) { renderFrame(frame, diag, settings); });
    RibParser parser(builder, diag);
    builder.setParser(&parser);
    parser.parseFile(rib);
    parser.finish();
    if (diag.errorCount() > 0) return fail(rib, std::to_string(diag.errorCount()) + " errors");
    if (!got) return fail(rib, "rendered no frame");
    return true;
}

FrameBuffer flipped(const FrameBuffer& in, char axis) {
    FrameBuffer out = in;
    for (int y = 0; y < in.height(); ++y)
        for (int x = 0; x < in.width(); ++x) {
            const int sx = axis == 'x' ? in.width() - 1 - x : x;
            const int sy = axis == 'y' ? in.height() - 1 - y : y;
            for (int ch = 0; ch < in.channels(); ++ch) out.pixel(x, y)[ch] = in.pixel(sx, sy)[ch];
        }
    return out;
}

int run(const fs::path& dir, const Case& c, bool writeReference) {
    const std::string name = dir.filename().string();
    test::Rgb reference;
    FrameBuffer second;
    if (writeReference) {
        if (c.referenceScene.empty() || c.reference.empty())
            return fail(dir.string(), "no reference_scene to render into a reference"), 1;
        FrameBuffer made;
        if (!render(c.referenceScene, 0, made)) return 1;
        fs::create_directories(fs::path(c.reference).parent_path());
        test::writeRgb(c.reference, test::fromFrame(made));
        std::printf("%s: wrote %s\n", name.c_str(), c.reference.c_str());
    }
    if (!c.reference.empty()) {
        reference = test::readRgb(c.reference);
    } else {
        if (!render(c.compareWith, c.compareThreads, second)) return 1;
        if (c.compareFlip) second = flipped(second, c.compareFlip);
        reference = test::fromFrame(second);
    }
    FrameBuffer frame;
    if (!render(c.scene, c.threads, frame)) return 1;
    const test::Rgb image = test::fromFrame(frame);
    if (image.width != reference.width || image.height != reference.height)
        return fail(c.scene, "image is " + std::to_string(image.width) + "x" +
                                 std::to_string(image.height) + ", the reference " +
                                 std::to_string(reference.width) + "x" +
                                 std::to_string(reference.height)),
               1;
    std::vector<bool> keep;
    if (!c.exclude.empty()) {
        keep.assign(size_t(image.width) * size_t(image.height), true);
        for (const auto& r : c.exclude)
            for (int y = std::max(0, r[1]); y < std::min(image.height, r[3]); ++y)
                for (int x = std::max(0, r[0]); x < std::min(image.width, r[2]); ++x)
                    keep[size_t(y) * size_t(image.width) + size_t(x)] = false;
    }
    bool ok = true;
    for (const Check& k : c.checks) {
        bool holds = false;
        if (k.kind == Check::Identical) {
            const size_t differ = test::differingValues(frame, second);
            holds = differ == 0;
            std::printf("%s: %zu values differ from %s's (identical): %s\n", name.c_str(), differ,
                        c.compareWith.c_str(), holds ? "ok" : "FAILED");
        } else {
            double value = 0;
            std::string what;
            if (k.kind == Check::Mean) {
                double sum = 0;
                for (int y = 0; y < frame.height(); ++y)
                    for (int x = 0; x < frame.width(); ++x) sum += frame.pixel(x, y)[k.channel];
                value = sum / (double(frame.width()) * double(frame.height()));
                what = std::string("mean ") + "rgba"[k.channel];
            } else {
                value = test::relativeBlockRmse(image, reference, k.block, keep);
                what = "relative RMSE over " + std::to_string(k.block) + "x" +
                       std::to_string(k.block) + " blocks";
            }
            holds = k.below ? value < k.bound : value > k.bound;
            std::printf("%s: %s %.4f (%s %g): %s\n", name.c_str(), what.c_str(), value,
                        k.below ? "below" : "above", k.bound, holds ? "ok" : "FAILED");
        }
        if (!holds) {
            ok = false;
            fail((dir / "test.cfg").string() + ":" + std::to_string(k.line), "check failed");
        }
    }
    return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2 || (argc == 3 && std::strcmp(argv[2], "--write-reference") != 0) || argc > 3) {
        std::fprintf(stderr, "usage: render_case DIR [--write-reference]\n");
        return 2;
    }
    const fs::path dir = fs::absolute(argv[1]);
    Case c;
    if (!readCase(dir / "test.cfg", c)) return 1;
    // From the case's folder: its scene names its shaders and files relative to it.
    std::error_code ec;
    fs::current_path(dir, ec);
    if (ec) return fail(dir.string(), ec.message()), 1;
    try {
        return run(dir, c, argc == 3);
    } catch (const std::exception& e) {
        return fail(dir.string(), e.what()), 1;
    }
}
