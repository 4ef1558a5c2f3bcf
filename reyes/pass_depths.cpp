#include <algorithm>
#include <cfloat>
#include <cmath>

#include "reyes/frame_renderer.h"

namespace reyes {

// True when every sample that raster box `box` can reach saw, in the previous pass, an opaque
// surface nearer than `zmin`: nothing there can show in this one. Samples lie inside their
// pixels, so the pixels the box touches hold all it can reach; a pixel beyond the sampled
// image has no samples at all.
// The pixels [x0, x1] x [y0, y1] that raster box `box` touches within the w x h region at
// (rx, ry) (an empty range where it misses the region); false for a NaN box.
struct PixelSpan {
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
};
static bool touchedPixels(const Box2& box, int rx, int ry, int w, int h, PixelSpan& s) {
    const double fx0 = std::floor(double(box.min.x)), fy0 = std::floor(double(box.min.y));
    const double fx1 = std::floor(double(box.max.x)), fy1 = std::floor(double(box.max.y));
    if (!(fx1 >= fx0) || !(fy1 >= fy0)) return false;  // NaN
    s.x0 = int(std::max(double(rx), fx0));
    s.y0 = int(std::max(double(ry), fy0));
    s.x1 = int(std::min(double(rx + w - 1), fx1));
    s.y1 = int(std::min(double(ry + h - 1), fy1));
    return true;
}

bool FrameRenderer::hiddenByEarlierPass(const Box2& box, float zmin) const {
    if (!haveCullDepth_ || box.empty() || !(zmin > 0)) return false;
    PixelSpan px;
    if (!touchedPixels(box, cullX0_, cullY0_, cullW_, cullH_, px)) return false;
    // A little slack: depths interpolated inside a micropolygon may round past its corners'.
    const float limit = zmin * (1.0f - 1e-5f) - 1e-6f;
    for (int y = px.y0; y <= px.y1; ++y) {
        const float* row = &cullDepth_[size_t(y - cullY0_) * size_t(cullW_)];
        for (int x = px.x0; x <= px.x1; ++x)
            if (!(row[x - cullX0_] < limit)) return false;
    }
    return true;
}

// The visibility pass took every surface as opaque. Under the prepass's grids that are not,
// its depths say nothing: there the frame culls nothing (when it culls by them) and every
// point may be seen (the frame makes records there; the prepass culled or skipped them). The
// pixels a grid's bound touches hold every sample it covers.
void FrameRenderer::seeThroughTranslucent() {
    auto clear = [](const Box2& box, auto& perPixel, int rx, int ry, int w, int h, auto value) {
        PixelSpan px;
        if (!touchedPixels(box, rx, ry, w, h, px)) return;
        for (int y = px.y0; y <= px.y1; ++y)
            for (int x = px.x0; x <= px.x1; ++x)
                perPixel[size_t(y - ry) * size_t(w) + size_t(x - rx)] = value;
    };
    const int cw = camera_.cropX1 - camera_.cropX0, ch = camera_.cropY1 - camera_.cropY0;
    for (const Box2& box : translucentBounds_) {
        if (!pass_.hides) clear(box, cullDepth_, cullX0_, cullY0_, cullW_, cullH_, kInfinity);
        clear(box, visibleDepth_, camera_.cropX0, camera_.cropY0, cw, ch, FLT_MAX);
        clear(box, visibleBack_, camera_.cropX0, camera_.cropY0, cw, ch, uint8_t(1));
    }
    translucentBounds_.clear();
}

// The bucket's pixels (and, at the image's edges, the margin beyond them) for the next pass.
void FrameRenderer::keepCullDepth(const Bucket& b, const SampleBuffer& samples) {
    if (nextCullDepth_.empty()) return;
    const int x0 = b.i == 0 ? cullX0_ : b.x0, y0 = b.j == 0 ? cullY0_ : b.y0;
    const int x1 = b.i == nbx_ - 1 ? cullX0_ + cullW_ : b.x1;
    const int y1 = b.j == nby_ - 1 ? cullY0_ + cullH_ : b.y1;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
            nextCullDepth_[size_t(y - cullY0_) * size_t(cullW_) + size_t(x - cullX0_)] =
                samples.pixelOpaqueDepth(x, y);
}

// The visibility pass's farthest depth of each pixel of bucket `b` (its resolved `pixels`).
void FrameRenderer::keepVisibleDepth(const Bucket& b, const std::vector<float>& pixels, int stride,
                                     const std::vector<uint8_t>* back) {
    const int cw = camera_.cropX1 - camera_.cropX0;
    for (int y = b.y0; y < b.y1; ++y)
        for (int x = b.x0; x < b.x1; ++x) {
            const size_t at = size_t(y - b.y0) * size_t(b.x1 - b.x0) + size_t(x - b.x0);
            const size_t to = size_t(y - camera_.cropY0) * size_t(cw) + size_t(x - camera_.cropX0);
            visibleDepth_[to] = pixels[at * size_t(stride) + (stride > 1 ? 4 : 0)];
            visibleBack_[to] = back ? (*back)[at] : 1;
        }
}

}  // namespace reyes
