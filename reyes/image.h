// The frame's pixels as named float channels, and what turns them into files: exposure,
// quantization with dither, and the display drivers (OpenEXR, TIFF, PNG through an OpenColorIO
// display transform, zfile), all written atomically.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "reyes/math.h"
#include "reyes/options.h"

namespace reyes {

/// Pixels of the frame as interleaved float channels: the whole frame, or a band of its rows
/// (rows [y0, y0 + height) of a frame `width` wide) as the streaming writers take them.
class FrameBuffer {
public:
    FrameBuffer() = default;
    FrameBuffer(int width, int height, std::vector<std::string> channels, int y0 = 0);

    int width() const { return width_; }
    int height() const { return height_; }
    int y0() const { return y0_; }  ///< the frame row of the first row held
    int channels() const { return int(names_.size()); }
    const std::vector<std::string>& names() const { return names_; }
    /// Index of a channel, or -1.
    int channel(const std::string& name) const;
    /// Pixel (x, y) of the frame; y in [y0, y0 + height).
    float* pixel(int x, int y) {
        return &data_[(size_t(y - y0_) * size_t(width_) + size_t(x)) * names_.size()];
    }
    const float* pixel(int x, int y) const {
        return &data_[(size_t(y - y0_) * size_t(width_) + size_t(x)) * names_.size()];
    }

private:
  int width_ = 0, height_ = 0, y0_ = 0;
  std::vector<std::string> names_;
  std::vector<float> data_;
};

/// Everything a display driver may record about the frame.
struct ImageMetadata {
    int frame = 0;
    Mat4 worldToCamera{1.0f};
    Mat4 worldToNDC{1.0f};
    double renderSeconds = 0;
    int cropX0 = 0, cropX1 = 0, cropY0 = 0, cropY1 = 0;  ///< the pixels rendered
    int threads = 0;  ///< threads an encoder may use (OpenEXR's compression); 0: every core
};

/// One output file: which frame-buffer channels it takes and what it calls them.
struct OutputPlan {
    DisplaySpec display;
    std::vector<int> source;        ///< frame-buffer channel per output channel
    std::vector<std::string> names; ///< output channel names ("R", "diffuse.R", "Z")
    std::vector<bool> isColor;      ///< exposure applies (colour channels)
};

/// One display written as the frame's rows arrive, top to bottom, so that a render never holds
/// the whole image (a 1080p RGBAZ float frame is 41 MB). The file is written under a
/// temporary name and renamed when finished; a writer destroyed unfinished removes it.
class ImageWriter {
  public:
    virtual ~ImageWriter() = default;
    /// The next rows of the frame: `band` holds rows [band.y0(), band.y0() + band.height()),
    /// the frame's whole width, following the rows written before.
    virtual bool write(const FrameBuffer& band, std::string& error) = 0;
    /// Completes the file (`meta.renderSeconds` is recorded now) and renames it into place.
    virtual bool finish(const ImageMetadata& meta, std::string& error) = 0;
};

/// Opens one display of a `width` x `height` frame (`meta`'s matrices and crop window are
/// written in its header). Null with the reason in `error` when it cannot be written.
std::unique_ptr<ImageWriter> openImageWriter(const OutputPlan& plan, int width, int height,
                                             const RenderOptions& options,
                                             const ImageMetadata& meta, std::string& error);

/// Writes one display from a whole frame. Returns false with the reason in `error` (nothing
/// is left behind: files are written to a temporary name and renamed when complete).
bool writeOutput(const OutputPlan& plan, const FrameBuffer& fb, const RenderOptions& options,
                 const ImageMetadata& meta, std::string& error);

/// RISpec exposure then quantization of one value: round(one * v^(1/gamma) * gain + dither).
float quantize(float v, const Quantization& q, float ditherNoise);

/// The PNG path's colour transform: scene-linear to an 8-bit display value (sRGB by default,
/// the default display/view of $OCIO's config when that is set).
class DisplayTransform {
public:
    DisplayTransform();
    ~DisplayTransform();
    void apply(float* rgb, size_t pixels) const;
    const std::string& description() const { return description_; }

private:
    struct Impl;
    Impl* impl_;
    std::string description_;
};

}  // namespace reyes
