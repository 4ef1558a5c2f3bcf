#include "overrides.h"

namespace reyes {

OverrideFilter::OverrideFilter(Ri& next, const RenderOverrides& overrides)
    : RiForwarder(next), overrides_(overrides) {}

void OverrideFilter::FrameBegin(int frame) {
    displaySeen_ = false;
    inFrame_ = true;
    formatSeen_ = globalFormatSeen_;
    next().FrameBegin(frame);
}

void OverrideFilter::FrameEnd() {
    inFrame_ = false;
    next().FrameEnd();
}

void OverrideFilter::WorldBegin() {
    // --res applies even when the RIB has no Format at all.
    if (overrides_.xres > 0 && overrides_.yres > 0 && !formatSeen_)
        next().Format(overrides_.xres, overrides_.yres, pixelAspect_);
    next().WorldBegin();
}

void OverrideFilter::WorldEnd() {
    ++frames_;
    displaySeen_ = false;
    next().WorldEnd();
}

void OverrideFilter::Format(int xres, int yres, float pixelAspect) {
    formatSeen_ = true;
    if (!inFrame_) globalFormatSeen_ = true;
    pixelAspect_ = pixelAspect;
    if (overrides_.xres > 0 && overrides_.yres > 0) {
        xres = overrides_.xres;
        yres = overrides_.yres;
    }
    next().Format(xres, yres, pixelAspect);
}

void OverrideFilter::Display(const std::string& name, const std::string& type,
                             const std::string& mode, ParamList& params) {
    // Names starting with '+' add displays to the frame; the first one without is "the" output.
    bool first = !displaySeen_ && !name.empty() && name[0] != '+';
    if (first) displaySeen_ = true;
    if (first && !overrides_.outputPath.empty()) {
        next().Display(overrides_.outputPath, type, mode, params);
        return;
    }
    next().Display(name, type, mode, params);
}

}  // namespace reyes
