// render_case: runs one data-driven image test, a folder of tests/render/ (tests/render/README.md):
// renders its scene from the folder and compares the image with its reference by exrdiff's
// relative RMSE, against each bound its test.cfg gives. CTest runs it once per folder.
//   render_case DIR                     the test: exit 0 when every check holds
//   render_case DIR --write-reference   renders reference_scene into the reference file first
#include <unistd.h>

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
#include "tests/support/image_metrics.h"

namespace fs = std::filesystem;
using namespace reyes;

namespace {

struct Check {
    int block = 1;
    bool below = true;  // else above
    double bound = 0;
    int line = 0;
};

struct Case {
    std::string scene, reference, referenceScene;
    std::vector<Check> checks;
};

bool fail(const std::string& where, const std::string& why) {
    std::fprintf(stderr, "%s: error: %s\n", where.c_str(), why.c_str());
    return false;
}

// test.cfg: "key = value" lines and "relrmse block N below|above X" checks; '#' comments.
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
        if (first == "relrmse") {
            Check k;
            std::string blockWord, direction;
            if (!(words >> blockWord >> k.block >> direction >> k.bound) || blockWord != "block" ||
                (direction != "below" && direction != "above") || k.block < 1)
                return fail(where, "expected 'relrmse block N below|above X'");
            k.below = direction == "below";
            k.line = number;
            c.checks.push_back(k);
            continue;
        }
        std::string equals, value;
        if (!(words >> equals >> value) || equals != "=")
            return fail(where, "expected 'key = value' or a relrmse check");
        if (first == "scene")
            c.scene = value;
        else if (first == "reference")
            c.reference = value;
        else if (first == "reference_scene")
            c.referenceScene = value;
        else
            return fail(where, "unknown key '" + first + "' (scene, reference, reference_scene)");
    }
    if (c.scene.empty() || c.reference.empty())
        return fail(file.string(), "needs scene and reference");
    if (c.checks.empty()) return fail(file.string(), "has no relrmse check");
    return true;
}

// The first frame of `rib` (a file in the current folder), rendered in memory.
bool render(const std::string& rib, test::Rgb& image) {
    Diagnostics diag(&std::cerr);
    bool got = false;
    RenderSettings settings;
    settings.writeDisplays = false;
    settings.onImage = [&](const FrameBuffer& fb, const FrameScene&) {
        if (!got) image = test::fromFrame(fb);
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
        if (argc == 3) {
            if (c.referenceScene.empty())
                return fail(dir.string(), "no reference_scene to render"), 1;
            test::Rgb reference;
            if (!render(c.referenceScene, reference)) return 1;
            fs::create_directories(fs::path(c.reference).parent_path());
            test::writeRgb(c.reference, reference);
            std::printf("%s: wrote %s\n", dir.filename().c_str(), c.reference.c_str());
        }
        const test::Rgb reference = test::readRgb(c.reference);
        test::Rgb image;
        if (!render(c.scene, image)) return 1;
        if (image.width != reference.width || image.height != reference.height)
            return fail(c.scene, "image is " + std::to_string(image.width) + "x" +
                                     std::to_string(image.height) + ", the reference " +
                                     std::to_string(reference.width) + "x" +
                                     std::to_string(reference.height)),
                   1;
        bool ok = true;
        for (const Check& k : c.checks) {
            const double e = test::relativeBlockRmse(image, reference, k.block);
            const bool holds = k.below ? e < k.bound : e > k.bound;
            std::printf("%s: relative RMSE over %dx%d blocks %.4f (%s %g): %s\n",
                        dir.filename().c_str(), k.block, k.block, e, k.below ? "below" : "above",
                        k.bound, holds ? "ok" : "FAILED");
            if (!holds) {
                ok = false;
                fail((dir / "test.cfg").string() + ":" + std::to_string(k.line), "check failed");
            }
        }
        return ok ? 0 : 1;
    } catch (const std::exception& e) {
        return fail(dir.string(), e.what()), 1;
    }
}
