// Comparing two rendered frames value by value (the tests that claim two renders are the same).
#pragma once

#include <cstddef>

#include "reyes/image.h"

namespace reyes::test {

/// How many values differ at all between two images of the same channels: colour, alpha,
/// depth and AOVs.
inline size_t differingValues(const FrameBuffer& a, const FrameBuffer& b) {
    size_t n = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x)
            for (int c = 0; c < a.channels(); ++c) n += a.pixel(x, y)[c] != b.pixel(x, y)[c];
    return n;
}

}  // namespace reyes::test
