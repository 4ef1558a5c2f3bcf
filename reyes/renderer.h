// Renders a frame: the primitives bounded, split and diced bucket by bucket on all cores, grids
// shaded before visibility at shutter open, sampled by the hider, filtered, and written to the
// frame's displays.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "icache/cache.h"
#include "reyes/camera.h"
#include "reyes/frame.h"
#include "util/diagnostics.h"
#include "util/stats.h"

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
    /// Every surface shaded by this shader instead of its own (a file path or a name on the
    /// search path); displacement shaders and lights stay. The preview's G-buffer pass.
    std::string surfaceOverride;
    /// The render session's irradiance driver, which outlives the frame (null: the frame
    /// makes its own). Each frame begins it anew from its Option "icache".
    class IrradianceDriver* irradiance = nullptr;
    /// Only the frame's records: the visibility pass and the irradiance prepass, then its
    /// cache file (Option "icache" "file"); no final pass, no image (a farm's cache task).
    bool recordsOnly = false;
};

/// Renders `frame` and writes its displays. Problems with the scene are reported to `diag`.
void renderFrame(FrameScene& frame, Diagnostics& diag, const RenderSettings& settings);

class TraceScene;
class HitShader;

/// A frame set up for rays without being rendered (shaders bound, Option "icache" read, the
/// trace scene built): what a preview needs of it (apps/ and reyes/preview_render.*).
class PreparedFrame {
  public:
    virtual ~PreparedFrame() = default;
    virtual const Camera& camera() const = 0;
    virtual const TraceScene& traceScene() const = 0;
    /// Shades hits: hitRadiance() gives direct light x Cs (and Cs), as indirect light sees it.
    virtual const HitShader& hitShader() const = 0;
    /// The frame's first-level irradiance cache, with the records its file gave (Option
    /// "icache" "file"); null with "cache" 0.
    virtual icache::Cache* irradianceCache() const = 0;
    virtual float smoothing() const = 0;  ///< the final pass's (§3.1.3)
    virtual int bounces() const = 0;
    virtual Vec3 background() const = 0;  ///< what escaping rays bring
    /// The IrradianceContext hits of bounce `level` get (the next level's caches below).
    virtual const struct IrradianceContext& irradianceContext() const = 0;
    /// Writes the cache to Option "icache" "file" when its mode says "w".
    virtual void saveCache() = 0;
};
std::unique_ptr<PreparedFrame> prepareFrame(FrameScene& frame, Diagnostics& diag,
                                            const RenderSettings& settings);

/// Replaces '#' frame patterns in a display name: "#4f" (padded frame number), "#f", "##".
std::string substituteFrame(const std::string& name, int frame);

}  // namespace reyes
