// Command-line overrides of what the RIB says: -o (the file of each frame's main image) and
// --res (Format's resolution). For a render they apply to each finished frame (FrameOverrides,
// which knows the whole frame); for --catrib, a filter in front of the RIB writer.
#pragma once

#include <set>
#include <string>

#include "ribparse/ri.h"
#include "util/diagnostics.h"

namespace reyes {

struct FrameScene;

struct RenderOverrides {
    std::string outputPath;  ///< replaces the file name of each frame's first Display
    int xres = 0;            ///< with yres: replaces Format's resolution when positive
    int yres = 0;
};

/// `path` with the frame number inserted before its extension: "out.exr" -> "out.0007.exr".
std::string numberedPath(const std::string& path, int frame);
/// The display type that writes `path`, by its extension (.exr, .png, .tif, .tiff); else
/// `fallback` (when that writes a file) or "openexr".
std::string displayTypeFor(const std::string& path, const std::string& fallback);

/// RenderOverrides for the frames of one render, applied to each frame before it is
/// rendered. -o names the frame's main image (its first Display, added if there is none)
/// and sets its type by the extension; a frame whose main display is a depth pass (shadow,
/// zfile) keeps its names and its Format (--res too). Without a '#' frame substitution in
/// -o, a second frame puts the frame number before the extension of its own file and of the
/// first's (renamed then): no frame overwrites another. Screen displays are taken out, with
/// one warning each.
class FrameOverrides {
public:
    FrameOverrides(const RenderOverrides& overrides, Diagnostics& diag);

    /// Applies the overrides to `frame`; returns the file -o gave its main image ("" for
    /// none; '#' substitutions still to be made).
    std::string apply(FrameScene& frame);

private:
    RenderOverrides overrides_;
    Diagnostics& diag_;
    bool substitutes_ = false;  // -o has a '#' frame number
    int named_ = 0;             // frames given the -o name
    std::string firstPath_;     // the first of them, and its number
    int firstNumber_ = 0;
    std::set<int> numbers_;
    std::set<std::string> warned_;
};

/// Applies RenderOverrides and counts the frames the input renders (WorldEnd requests).
class OverrideFilter : public RiForwarder {
public:
    OverrideFilter(Ri& next, const RenderOverrides& overrides);

    void FrameBegin(int frame) override;
    void WorldBegin() override;
    void WorldEnd() override;
    void FrameEnd() override;
    void Format(int xres, int yres, float pixelAspect) override;
    void Display(const std::string& name, const std::string& type, const std::string& mode,
                 ParamList& params) override;

    int framesRendered() const { return frames_; }

private:
    RenderOverrides overrides_;
    bool displaySeen_ = false;
    bool formatSeen_ = false;       // in the current frame, or before any frame
    bool globalFormatSeen_ = false;  // before any frame
    bool inFrame_ = false;
    float pixelAspect_ = 1;
    int frames_ = 0;
};

}  // namespace reyes
