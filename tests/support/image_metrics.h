// Images as the image tests compare them: RGB read from and written to OpenEXR, taken from a
// frame buffer, and the relative RMSE of exrdiff (over block x block averages, relative to the
// reference's mean).
#pragma once

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <half.h>

#include <cmath>
#include <string>
#include <vector>

#include "reyes/image.h"

namespace reyes::test {

struct Rgb {
    int width = 0, height = 0;
    std::vector<float> px;  // RGB, row by row
};

inline Rgb fromFrame(const FrameBuffer& f) {
    Rgb out{f.width(), f.height(), {}};
    out.px.reserve(size_t(f.width()) * size_t(f.height()) * 3);
    for (int y = 0; y < f.height(); ++y)
        for (int x = 0; x < f.width(); ++x)
            for (int c = 0; c < 3; ++c) out.px.push_back(f.pixel(x, y)[c]);
    return out;
}

// Half floats (a relative step of 1e-3, far below the noise): the file stays small.
inline void writeRgb(const std::string& path, const Rgb& image) {
    Imf::Header header(image.width, image.height);
    for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(Imf::HALF));
    // (OpenEXR converts half to float as it reads, not float to half as it writes.)
    std::vector<half> halves(image.px.begin(), image.px.end());
    Imf::FrameBuffer fb;
    const char* names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c)
        fb.insert(names[c], Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves.data() + c),
                                       3 * sizeof(half), 3 * sizeof(half) * size_t(image.width)));
    Imf::OutputFile out(path.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(image.height);
}

inline Rgb readRgb(const std::string& path) {
    Imf::InputFile in(path.c_str());
    const Imath::Box2i dw = in.header().dataWindow();
    Rgb image{dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1, {}};
    image.px.assign(size_t(image.width) * size_t(image.height) * 3, 0.0f);
    Imf::FrameBuffer fb;
    const char* names[3] = {"R", "G", "B"};
    char* base = reinterpret_cast<char*>(image.px.data()) -
                 (size_t(dw.min.x) + size_t(dw.min.y) * size_t(image.width)) * 3 * sizeof(float);
    for (int c = 0; c < 3; ++c)
        fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + size_t(c) * sizeof(float),
                                       3 * sizeof(float), 3 * sizeof(float) * size_t(image.width)));
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    return image;
}

// The RMS of the RGB difference over `block` x `block` averages, relative to the reference's
// mean (what exrdiff --block reports). Blocks holding a pixel that `keep` (row by row, empty:
// every pixel) leaves out are left out.
inline double relativeBlockRmse(const Rgb& image, const Rgb& reference, int block,
                                const std::vector<bool>& keep = {}) {
    double sum2 = 0, mean = 0;
    size_t blocks = 0;
    auto kept = [&](int bx, int by) {
        if (keep.empty()) return true;
        for (int y = by; y < by + block; ++y)
            for (int x = bx; x < bx + block; ++x)
                if (!keep[size_t(y) * size_t(reference.width) + size_t(x)]) return false;
        return true;
    };
    for (int by = 0; by + block <= reference.height; by += block)
        for (int bx = 0; bx + block <= reference.width; bx += block) {
            if (!kept(bx, by)) continue;
            for (int c = 0; c < 3; ++c) {
                double a = 0, b = 0;
                for (int y = by; y < by + block; ++y)
                    for (int x = bx; x < bx + block; ++x) {
                        const size_t i =
                            (size_t(y) * size_t(reference.width) + size_t(x)) * 3 + size_t(c);
                        a += image.px[i];
                        b += reference.px[i];
                    }
                const double n = double(block * block);
                sum2 += (a / n - b / n) * (a / n - b / n);
                mean += b / n;
                ++blocks;
            }
        }
    if (blocks == 0) return 0;
    mean /= double(blocks);
    return std::sqrt(sum2 / double(blocks)) / mean;
}

}  // namespace reyes::test
