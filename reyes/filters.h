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
    /// True when the weight is a product fx(x) fy(y) (so a sample's weights for a row of
    /// pixels and a column of pixels make all its weights).
    bool factorizes() const;
    /// The factors: weight(x, y) == factorX(x) * factorY(y) when factorizes().
    float factorX(float x) const { return factor(x, xw_); }
    float factorY(float y) const { return factor(y, yw_); }
    float xwidth() const { return xw_; }
    float ywidth() const { return yw_; }
    const std::string& name() const { return name_; }

  private:
    float factor(float x, float width) const;
    enum class Kind { Box, Triangle, CatmullRom, Gaussian, Sinc, Mitchell, BlackmanHarris, Disk };
    Kind kind_ = Kind::Gaussian;
    bool separable_ = false;
    float xw_ = 2, yw_ = 2;
    std::string name_ = "gaussian";
};

}  // namespace reyes
