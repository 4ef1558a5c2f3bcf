// The option state of a frame (RISpec 3.2 §4.1): camera, image, displays, hider, limits.
#pragma once

#include <cfloat>
#include <map>
#include <string>
#include <vector>

#include "reyes/math.h"
#include "ribparse/params.h"
#include "util/diagnostics.h"

namespace reyes {

/// A Display request: where and what to write.
struct DisplaySpec {
    std::string name;  ///< file name, after '#' frame substitution; "+" prefix stripped
    std::string type;  ///< "openexr", "exr", "tiff", "file", "png", "zfile", "shadow", "framebuffer"
    std::string mode;  ///< "rgba", "rgb", "z", "rgbaz", or an AOV name ("color diffuse")
    ParamList params;
    SourceLoc loc;
};

/// Display types that show the image on a screen (RISpec's "framebuffer", PRMan's "it",
/// Houdini's "mplay", ...): this renderer has none; they are skipped.
bool isScreenDisplay(const std::string& type);
/// Display types of depth passes (shadow maps): -o and --res leave their frames alone.
bool isDepthPass(const std::string& type);

/// A DisplayChannel declaration ("varying color diffuse").
struct ChannelSpec {
    std::string name;
    TypeDecl decl;
    ParamList params;
};

enum class ProjectionType { Orthographic, Perspective };

struct Quantization {
    int one, min, max;
    float dither;
    int zero = 0;  ///< what 0 becomes (a Display's "quantize" [zero one min max]: 128 for normals)
};

struct RenderOptions {
    // Image
    int xres = 640, yres = 480;
    float pixelAspect = 1;
    float frameAspect = 0;  ///< 0: xres * pixelAspect / yres
    bool screenWindowSet = false;
    float screenWindow[4] = {-1, 1, -1, 1};
    float crop[4] = {0, 1, 0, 1};
    // Camera
    ProjectionType projection = ProjectionType::Orthographic;
    float fov = 90;
    float hither = FLT_EPSILON, yon = FLT_MAX;
    float fstop = FLT_MAX, focalLength = FLT_MAX, focalDistance = FLT_MAX;
    float shutterOpen = 0, shutterClose = 0;
    // Sampling and reconstruction
    float pixelSamples[2] = {2, 2};
    std::string filter = "gaussian";
    float filterWidth[2] = {2, 2};
    float gain = 1, gamma = 1;
    Quantization colorQuantize{255, 0, 255, 0.5f};
    Quantization depthQuantize{0, 0, 0, 0};
    /// Quantize "name" (Aqsis's): for displays of that channel (an AOV such as "Cs").
    std::map<std::string, Quantization> channelQuantize;
    // Outputs
    std::vector<DisplaySpec> displays;
    std::vector<ChannelSpec> channels;
    // Hider
    std::string hider = "hidden";
    /// Hider "photon" "int emit": the photons the lights emit in a photon pass (book §4.3.3.1).
    int photonEmit = 100000;
    std::string depthFilter = "min";
    bool jitter = true;
    // Limits
    int bucketSize[2] = {16, 16};
    int gridSize = 256;
    int eyeSplits = 10;
    // Search paths (':'-separated, & expanded; @ is the shipped shader library). Relative
    // folders are tried from the working directory, then from the RIB file's folder; the
    // session's first values come from $REYES_SHADER_PATH and $REYES_TEXTURE_PATH.
    std::string shaderPath = ".:@", texturePath = ".", proceduralPath = ".";
    float relativeDetail = 1;
    /// Every Option value, by "name:token".
    std::map<std::string, Param> values;
    /// The Imager shader ("" or "null": none), its parameters and where it was named.
    std::string imager;
    ParamList imagerParams;
    SourceLoc imagerLoc;

    /// Frame aspect ratio and screen window as RISpec's defaults make them.
    float aspect() const;
    void effectiveScreenWindow(float out[4]) const;
};

}  // namespace reyes
