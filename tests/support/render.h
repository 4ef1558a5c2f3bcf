// Renders RIB text in memory for image tests: every frame's frame buffer comes back. With
// the scenes the image tests share (an orthographic camera, the irradiance tests' box).
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "reyes/image.h"
#include "reyes/renderer.h"
#include "reyes/scene.h"
#include "ribparse/ribparse.h"
#include "tests/support/frame_compare.h"
#include "tests/support/temp_dir.h"

namespace reyes::test {

struct Rendered {
    std::vector<FrameBuffer> frames;
    std::string diagnostics;
    int errors = 0;
    std::shared_ptr<Stats> stats = std::make_shared<Stats>();

    const FrameBuffer& image() const { return frames.at(0); }
    float channel(int frame, int x, int y, int c) const {
        return frames.at(size_t(frame)).pixel(x, y)[c];
    }
    double sum(int c, int frame = 0) const {
        const FrameBuffer& f = frames.at(size_t(frame));
        double s = 0;
        for (int y = 0; y < f.height(); ++y)
            for (int x = 0; x < f.width(); ++x) s += f.pixel(x, y)[c];
        return s;
    }
};

/// Parses RIB text, calling `onFrame` at each WorldEnd; the diagnostics' text goes to `log`.
/// Returns the number of errors reported.
inline int parseFrames(const std::string& rib,
                       const std::function<void(FrameScene&, Diagnostics&)>& onFrame,
                       std::string& log) {
    std::ostringstream text;
    Diagnostics diag(&text);
    SceneBuilder builder(diag, [&](FrameScene& frame) { onFrame(frame, diag); });
    RibParser parser(builder, diag);
    builder.setParser(&parser);
    parser.parseString(rib, "test.rib");
    parser.finish();
    log = text.str();
    return diag.errorCount();
}

inline Rendered render(const std::string& rib, int threads = 0, bool writeDisplays = false) {
    Rendered out;
    RenderSettings settings;
    settings.threads = threads;
    settings.stats = out.stats.get();
    settings.writeDisplays = writeDisplays;
    settings.onImage = [&](const FrameBuffer& fb, const FrameScene&) { out.frames.push_back(fb); };
    out.errors = parseFrames(
        rib, [&](FrameScene& frame, Diagnostics& diag) { renderFrame(frame, diag, settings); },
        out.diagnostics);
    return out;
}

/// The sum over pixels of |a - b| in channel c.
inline double absoluteDifference(const FrameBuffer& a, const FrameBuffer& b, int c = 0) {
    double d = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) d += std::fabs(a.pixel(x, y)[c] - b.pixel(x, y)[c]);
    return d;
}

/// Channel indices of the frame buffer.
enum Channel { kR = 0, kG = 1, kB = 2, kA = 3, kZ = 4 };

/// An orthographic camera over [-1, 1]^2 at `res` x `res` pixels, box-filtered, with `spp`^2
/// samples: one raster unit is res/2 pixels.
inline std::string orthoCamera(int res, int spp, const std::string& extra = "") {
    std::ostringstream s;
    s << "Format " << res << " " << res << " 1\n"
      << "PixelSamples " << spp << " " << spp << "\n"
      << "PixelFilter \"box\" 1 1\n"
      << "ScreenWindow -1 1 -1 1\n"
      << "Projection \"orthographic\"\n"
      << extra << "Translate 0 0 5\n";
    return s.str();
}

/// The irradiance tests' open box (white floor, ceiling and back, red left and green right
/// walls, open towards the camera at z = -1) and a white sphere on the floor: world requests.
inline std::string boxWalls() {
    return "Color [0.8 0.8 0.8]\n"
           "Polygon \"P\" [-1 -1 1  1 -1 1  1 -1 -1  -1 -1 -1]\n"  // floor
           "Polygon \"P\" [-1 1 -1  1 1 -1  1 1 1  -1 1 1]\n"      // ceiling
           "Polygon \"P\" [-1 -1 1  -1 1 1  1 1 1  1 -1 1]\n"      // back
           "Color [0.8 0.2 0.1]\n"
           "Polygon \"P\" [-1 -1 -1  -1 1 -1  -1 1 1  -1 -1 1]\n"  // left
           "Color [0.1 0.6 0.2]\n"
           "Polygon \"P\" [1 -1 1  1 1 1  1 1 -1  1 -1 -1]\n"  // right
           "AttributeBegin\n  Color [0.9 0.9 0.9]\n  Translate -0.3 -0.6 0.2\n"
           "  Sphere 0.4 -0.4 0.4 360\nAttributeEnd\n";
}

/// Indirect light only, on the inside of an open box lit by a point light with ray-traced
/// shadows, through indirectonly.sl in `shaderFolder`: maxerror 0 samples every point's own
/// hemisphere.
inline std::string boxScene(const std::string& shaderFolder, int samples, float maxerror, int res) {
    char buf[2048];
    std::snprintf(buf, sizeof buf,
                  "Option \"searchpath\" \"shader\" [\"%s:@\"]\n"
                  "Format %d %d 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n"
                  "Translate 0 0 3\nWorldBegin\n"
                  "LightSource \"pointlight\" 1 \"from\" [0.3 0.8 -0.2] \"intensity\" [0.6] "
                  "\"shadowname\" [\"raytrace\"]\n"
                  "Surface \"indirectonly\" \"samples\" [%d] \"maxerror\" [%g]\n"
                  "%sWorldEnd\n",
                  shaderFolder.c_str(), res, res, samples, maxerror, boxWalls().c_str());
    return buf;
}

/// The folder of the tests' shaders (tests/support/shaders): indirectonly.sl, a surface whose
/// Ci is its indirect light alone, Cs x E / pi ("tinted" 0: E / pi), "maxerror" 0 sampling
/// every point.
inline std::string supportShaders() {
    return std::string(REYES_SOURCE_DIR) + "/tests/support/shaders";
}
/// A shader search path of `dir` (for the test's own shaders) and the tests' shared ones.
inline std::string shaderPath(const TempDir& dir) {
    return dir.path.string() + ":" + supportShaders();
}

}  // namespace reyes::test
