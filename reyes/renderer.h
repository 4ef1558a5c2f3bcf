// Renders a frame: the primitives bounded, split and diced bucket by bucket on all cores, grids
// shaded before visibility at shutter open, sampled by the hider, filtered, and written to the
// frame's displays.
#pragma once

#include <functional>
#include <string>

#include "reyes/frame.h"
#include "reyes/stats.h"
#include "ribparse/diagnostics.h"

namespace reyes {

struct RenderSettings {
    int threads = 0;  ///< 0: all cores
    Stats* stats = nullptr;
    /// Called as buckets finish: (done, total).
    std::function<void(int done, int total)> progress;
    /// Called with the finished frame buffer (R G B A Z, then AOV channels) before the displays
    /// are written; tests read images here.
    std::function<void(const class FrameBuffer& fb, const FrameScene& frame)> onImage;
    /// Write the displays (tests that only look at onImage turn this off).
    bool writeDisplays = true;
};

/// Renders `frame` and writes its displays. Problems with the scene are reported to `diag`.
void renderFrame(FrameScene& frame, Diagnostics& diag, const RenderSettings& settings);

/// Replaces '#' frame patterns in a display name: "#4f" (padded frame number), "#f", "##".
std::string substituteFrame(const std::string& name, int frame);

}  // namespace reyes
