// The frame's pixels as bands of rows, handed to the display writers top to bottom as each band
// is complete: buckets finish in a wavefront, so only a few bands are ever held, never the whole
// image (a 1080p RGBAZ float frame is 41 MB; Aqsis holds 8 bits a channel).
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "reyes/image.h"

namespace reyes {

class ImageBands {
  public:
    /// A `width` x `height` frame of `channels`, pixels nobody writes keep `empty` (a value
    /// per channel). `bandRows`: the first row of each band, increasing from 0; a band
    /// ends where the next starts (the last at `height`). `blocks[k]`: how many put() calls
    /// complete band k (0: a band nothing is rendered in, complete from the start). `sink`
    /// receives every band once, in order, from one thread at a time.
    ImageBands(int width, int height, std::vector<std::string> channels, std::vector<float> empty,
               std::vector<int> bandRows, std::vector<int> blocks,
               std::function<void(const FrameBuffer&)> sink);

    /// Pixels [x0, x1) x [y0, y1) of one band (rows within a single band), `pixels` row by
    /// row, every channel of a pixel together. Thread-safe; may call the sink.
    void put(int x0, int y0, int x1, int y1, const float* pixels);
    /// Hands on every band not handed on yet (incomplete ones as they are).
    void finish();
    /// The most rows held at once so far.
    int peakRows() const;

  private:
    struct Band {
        int y0 = 0, y1 = 0, needed = 0, got = 0;
        std::unique_ptr<FrameBuffer> pixels;
    };
    FrameBuffer& pixelsOf(Band& b);  // mutex_ held
    void flush(bool wait);

    int width_;
    std::vector<std::string> channels_;
    std::vector<float> empty_;
    std::vector<Band> bands_;
    std::function<void(const FrameBuffer&)> sink_;
    mutable std::mutex mutex_;  // bands' counts and buffers, next_
    std::mutex sinkMutex_;      // one thread hands bands on at a time
    size_t next_ = 0;           // the first band not handed on
    int rowsHeld_ = 0, peakRows_ = 0;
    bool finishing_ = false;
};

}  // namespace reyes
