#include "reyes/image_bands.h"

#include <algorithm>
#include <cstring>

#include "util/parallel.h"

namespace reyes {

ImageBands::ImageBands(int width, int height, std::vector<std::string> channels,
                       std::vector<float> empty, std::vector<int> bandRows, std::vector<int> blocks,
                       std::function<void(const FrameBuffer&)> sink)
    : width_(width),
      channels_(std::move(channels)),
      empty_(std::move(empty)),
      sink_(std::move(sink)) {
    empty_.resize(channels_.size(), 0.0f);
    for (size_t k = 0; k < bandRows.size(); ++k) {
        Band b;
        b.y0 = bandRows[k];
        b.y1 = k + 1 < bandRows.size() ? bandRows[k + 1] : height;
        b.needed = k < blocks.size() ? blocks[k] : 0;
        if (b.y1 > b.y0) bands_.push_back(std::move(b));
    }
}

FrameBuffer& ImageBands::pixelsOf(Band& b) {
    if (!b.pixels) {
        b.pixels = std::make_unique<FrameBuffer>(width_, b.y1 - b.y0, channels_, b.y0);
        for (int y = b.y0; y < b.y1; ++y)
            for (int x = 0; x < width_; ++x)
                std::copy(empty_.begin(), empty_.end(), b.pixels->pixel(x, y));
        rowsHeld_ += b.y1 - b.y0;
        peakRows_ = std::max(peakRows_, rowsHeld_);
    }
    return *b.pixels;
}

void ImageBands::put(int x0, int y0, int x1, int y1, const float* pixels) {
    if (x1 <= x0 || y1 <= y0) return;
    auto at = std::upper_bound(bands_.begin(), bands_.end(), y0,
                               [](int y, const Band& b) { return y < b.y0; });
    if (at == bands_.begin()) return;
    Band& band = *(at - 1);
    FrameBuffer* fb;
    {
        std::lock_guard lock(mutex_);
        fb = &pixelsOf(band);
    }
    // Blocks of one band are disjoint: copied without the lock.
    const size_t nc = channels_.size(), rowValues = size_t(x1 - x0) * nc;
    for (int y = y0; y < std::min(y1, band.y1); ++y)
        std::memcpy(fb->pixel(x0, y), pixels + size_t(y - y0) * rowValues,
                    rowValues * sizeof(float));
    {
        std::lock_guard lock(mutex_);
        ++band.got;
    }
    flush(false);
}

void ImageBands::finish() {
    {
        std::lock_guard lock(mutex_);
        finishing_ = true;
    }
    flush(true);
}

int ImageBands::peakRows() const {
    std::lock_guard lock(mutex_);
    return peakRows_;
}

void ImageBands::flush(bool wait) {
    auto ready = [&] {
        return next_ < bands_.size() && (finishing_ || bands_[next_].got >= bands_[next_].needed);
    };
    for (;;) {
        std::unique_lock sinkLock(sinkMutex_, std::defer_lock);
        if (wait)
            sinkLock.lock();
        else if (!sinkLock.try_lock())
            return;  // the holder hands on what becomes ready
        for (;;) {
            Band* b;
            {
                std::lock_guard lock(mutex_);
                if (!ready()) break;
                b = &bands_[next_++];
                pixelsOf(*b);
            }
            // Writers may encode in parallel; this thread holds the sink meanwhile.
            parallel::isolated([&] { sink_(*b->pixels); });
            b->pixels.reset();
            std::lock_guard lock(mutex_);
            rowsHeld_ -= b->y1 - b->y0;
        }
        sinkLock.unlock();
        // A band completed while the sink was held, by a thread that could not take it.
        std::lock_guard lock(mutex_);
        if (!ready()) return;
    }
}

}  // namespace reyes
