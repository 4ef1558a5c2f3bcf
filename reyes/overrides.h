// Command-line overrides of what the RIB says: -o (the first Display's file name in each
// frame) and --res (Format's resolution). A filter in front of the scene target.
#pragma once

#include <string>

#include "ribparse/ri.h"

namespace reyes {

struct RenderOverrides {
    std::string outputPath;  ///< replaces the file name of each frame's first Display
    int xres = 0;            ///< with yres: replaces Format's resolution when positive
    int yres = 0;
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
