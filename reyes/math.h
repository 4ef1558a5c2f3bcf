// Small math vocabulary of the renderer on top of GLM: vectors, matrices in RenderMan's
// convention, bounds, and motion-blurred transformations.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <glm/glm.hpp>
#include <limits>
#include <vector>

#include "util/constants.h"

namespace reyes {

using Vec2 = glm::vec2;
using Vec3 = glm::vec3;
using Vec4 = glm::vec4;
using Mat4 = glm::mat4;  // column vectors: p' = M * p (RIB's row-major rows are GLM's columns)

inline float radians(float degrees) { return degrees * (kPi / 180.0f); }

/// A RIB matrix (16 numbers, row-major, row vectors) as a GLM matrix.
inline Mat4 fromRib(const std::array<float, 16>& m) {
    Mat4 r;
    for (int c = 0; c < 4; ++c)
        for (int k = 0; k < 4; ++k) r[c][k] = m[size_t(4 * c + k)];
    return r;
}

// Written out, with the sums paired as glm pairs them (the same bits): GCC leaves glm's
// mat4 x vec4 a call, and these run for every grid point of every pass.
inline Vec3 transformPoint(const Mat4& m, const Vec3& p) {
    const float x = (m[0][0] * p.x + m[1][0] * p.y) + (m[2][0] * p.z + m[3][0]);
    const float y = (m[0][1] * p.x + m[1][1] * p.y) + (m[2][1] * p.z + m[3][1]);
    const float z = (m[0][2] * p.x + m[1][2] * p.y) + (m[2][2] * p.z + m[3][2]);
    const float w = (m[0][3] * p.x + m[1][3] * p.y) + (m[2][3] * p.z + m[3][3]);
    return Vec3(x / w, y / w, z / w);
}
inline Vec3 transformVector(const Mat4& m, const Vec3& v) {
    return Vec3((m[0][0] * v.x + m[1][0] * v.y) + (m[2][0] * v.z + m[3][0] * 0.0f),
                (m[0][1] * v.x + m[1][1] * v.y) + (m[2][1] * v.z + m[3][1] * 0.0f),
                (m[0][2] * v.x + m[1][2] * v.y) + (m[2][2] * v.z + m[3][2] * 0.0f));
}
/// Normals transform by the inverse transpose.
inline Vec3 transformNormal(const Mat4& inverse, const Vec3& n) {
    return Vec3(glm::transpose(inverse) * Vec4(n, 0.0f));
}

/// An axis-aligned box; empty when min > max.
struct Bound3 {
    Vec3 min{kInfinity};
    Vec3 max{-kInfinity};

    Bound3() = default;
    Bound3(const Vec3& a, const Vec3& b) : min(glm::min(a, b)), max(glm::max(a, b)) {}
    bool empty() const { return min.x > max.x || min.y > max.y || min.z > max.z; }
    void extend(const Vec3& p) {
        min = glm::min(min, p);
        max = glm::max(max, p);
    }
    void extend(const Bound3& b) {
        min = glm::min(min, b.min);
        max = glm::max(max, b.max);
    }
    void pad(float r) {
        min -= Vec3(r);
        max += Vec3(r);
    }
    Vec3 corner(int i) const {
        return Vec3(i & 1 ? max.x : min.x, i & 2 ? max.y : min.y, i & 4 ? max.z : min.z);
    }
    float diagonal() const { return empty() ? 0.0f : glm::length(max - min); }
    /// The bound of this box's corners under `m` (a point transform).
    Bound3 transformed(const Mat4& m) const;
};

/// A 2D box in raster space.
struct Box2 {
    Vec2 min{kInfinity};
    Vec2 max{-kInfinity};
    bool empty() const { return min.x > max.x || min.y > max.y; }
    void extend(const Vec2& p) {
        min = glm::min(min, p);
        max = glm::max(max, p);
    }
    void extend(const Box2& b) {
        min = glm::min(min, b.min);
        max = glm::max(max, b.max);
    }
    bool overlaps(const Box2& b) const {
        return !(b.min.x > max.x || b.max.x < min.x || b.min.y > max.y || b.max.y < min.y);
    }
};

/// A transformation over the shutter: matrices at increasing times (one when not moving).
/// Between times it is interpolated by decomposing into translation, rotation and
/// scale/shear, so a spinning object keeps its size.
class MotionTransform {
public:
    MotionTransform() : times_{0.0f}, mats_{Mat4(1.0f)} {}
    explicit MotionTransform(const Mat4& m) : times_{0.0f}, mats_{m} {}
    MotionTransform(std::vector<float> times, std::vector<Mat4> mats);

    bool moving() const { return mats_.size() > 1; }
    size_t samples() const { return mats_.size(); }
    const std::vector<float>& times() const { return times_; }
    const Mat4& sample(size_t i) const { return mats_[i]; }
    /// The transformation at time `t` (clamped to the sample range).
    Mat4 at(float t) const;

    /// this then `after` (after * this, in column-vector terms), sample by sample; when the two
    /// have different times, the result is sampled at the union of both.
    MotionTransform then(const MotionTransform& after) const;
    /// `before` then this.
    MotionTransform after(const Mat4& before) const;
    /// Right-multiplies every sample by `m` (m is applied first to points).
    void concatenate(const Mat4& m);
    void concatenate(const MotionTransform& m);
    MotionTransform inverse() const;

private:
    std::vector<float> times_;
    std::vector<Mat4> mats_;
};

/// Interpolates two matrices by translation, rotation (quaternion) and scale/shear.
Mat4 interpolateMatrix(const Mat4& a, const Mat4& b, float t);

}  // namespace reyes
