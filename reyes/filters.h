// Pixel reconstruction filters (RISpec 3.2 §4.1.5 and Appendix E): box, triangle,
// catmull-rom, gaussian, sinc (RISpec's forms), their separable variants, and the common
// mitchell, blackman-harris and disk.
#pragma once

#include <string>

namespace reyes {

class PixelFilter {
public:
    /// False if `name` is not a filter we know (the caller falls back to gaussian 2 2).
    bool set(const std::string& name, float xwidth, float ywidth);
    /// The filter weight at offset (x, y) from the pixel centre, in pixels.
    float operator()(float x, float y) const;
    float xwidth() const { return xw_; }
    float ywidth() const { return yw_; }
    const std::string& name() const { return name_; }

private:
    enum class Kind { Box, Triangle, CatmullRom, Gaussian, Sinc, Mitchell, BlackmanHarris, Disk };
    Kind kind_ = Kind::Gaussian;
    bool separable_ = false;
    float xw_ = 2, yw_ = 2;
    std::string name_ = "gaussian";
};

}  // namespace reyes
