// Which buckets a raster box reaches: a bucket samples its pixels and the filter's margin
// around them, so a surface is placed in (and its grids handed to) every bucket whose samples
// its bound may cover, and in no other.
#pragma once

#include <algorithm>
#include <cmath>

#include "reyes/math.h"

namespace reyes {

struct BucketGrid {
    int originX = 0, originY = 0;  ///< the crop window's first pixel
    int width = 16, height = 16;   ///< a bucket's pixels
    int countX = 0, countY = 0;    ///< buckets across and down
    int margin = 1;                ///< pixels sampled around each bucket (the filter's reach)

    /// The buckets [i0, i1] x [j0, j1] whose samples raster box `box` may reach; false when
    /// it reaches none (off the image, or a NaN box).
    bool range(const Box2& box, int& i0, int& j0, int& i1, int& j1) const {
        return span(box.min.x, box.max.x, originX, width, countX, i0, i1) &&
               span(box.min.y, box.max.y, originY, height, countY, j0, j1);
    }

  private:
    // Bucket i samples pixels [x0 - margin, x1 + margin): raster [x0 - margin, x1 + margin).
    bool span(float lo, float hi, int origin, int size, int count, int& a, int& b) const {
        const double first = std::floor((double(lo) - margin - origin) / size);
        const double last = std::floor((double(hi) + margin - origin) / size);
        if (!(last >= 0) || !(first <= count - 1)) return false;
        a = int(std::max(0.0, first));
        b = int(std::min(double(count - 1), last));
        return a <= b;
    }
};

}  // namespace reyes
