#include "math.h"

#define GLM_ENABLE_EXPERIMENTAL
#include <glm/gtc/quaternion.hpp>
#include <glm/gtx/matrix_decompose.hpp>

namespace reyes {

Bound3 Bound3::transformed(const Mat4& m) const {
    Bound3 out;
    if (empty()) return out;
    for (int i = 0; i < 8; ++i) out.extend(transformPoint(m, corner(i)));
    return out;
}

Mat4 interpolateMatrix(const Mat4& a, const Mat4& b, float t) {
    if (t <= 0.0f) return a;
    if (t >= 1.0f) return b;
    if (a[0] == b[0] && a[1] == b[1] && a[2] == b[2]) {
        // Translation only (the common camera and object move): no decomposition needed.
        Mat4 r = a;
        r[3] = a[3] * (1.0f - t) + b[3] * t;
        return r;
    }
    glm::vec3 sa, sb, ta, tb, ka, kb;
    glm::quat ra, rb;
    glm::vec4 pa, pb;
    bool okA = glm::decompose(a, sa, ra, ta, ka, pa);
    bool okB = glm::decompose(b, sb, rb, tb, kb, pb);
    bool affine = pa == glm::vec4(0, 0, 0, 1) && pb == glm::vec4(0, 0, 0, 1);
    if (!okA || !okB || !affine) {
        // Projective or singular: fall back to interpolating the entries.
        return a * (1.0f - t) + b * t;
    }
    // Rebuild from the interpolated parts; the "scale/shear" part is the rotation-free rest,
    // interpolated entry by entry.
    Mat4 restA = glm::mat4_cast(glm::inverse(ra)) * Mat4(glm::mat3(a));
    Mat4 restB = glm::mat4_cast(glm::inverse(rb)) * Mat4(glm::mat3(b));
    Mat4 rest = restA * (1.0f - t) + restB * t;
    Mat4 r = glm::mat4_cast(glm::slerp(ra, rb, t)) * rest;
    r[3] = glm::vec4(ta * (1.0f - t) + tb * t, 1.0f);
    return r;
}

MotionTransform::MotionTransform(std::vector<float> times, std::vector<Mat4> mats)
    : times_(std::move(times)), mats_(std::move(mats)) {
    if (mats_.empty()) {
        times_ = {0.0f};
        mats_ = {Mat4(1.0f)};
    }
    // A "motion" whose samples are all equal is static.
    bool same = true;
    for (const Mat4& m : mats_) same = same && m == mats_[0];
    if (same) {
        times_.resize(1);
        mats_.resize(1);
    }
}

Mat4 MotionTransform::at(float t) const {
    if (mats_.size() == 1 || t <= times_.front()) return mats_.front();
    if (t >= times_.back()) return mats_.back();
    size_t i = size_t(std::upper_bound(times_.begin(), times_.end(), t) - times_.begin()) - 1;
    float span = times_[i + 1] - times_[i];
    return interpolateMatrix(mats_[i], mats_[i + 1], span > 0 ? (t - times_[i]) / span : 0.0f);
}

namespace {

std::vector<float> unionTimes(const std::vector<float>& a, const std::vector<float>& b) {
    std::vector<float> t = a;
    t.insert(t.end(), b.begin(), b.end());
    std::sort(t.begin(), t.end());
    t.erase(std::unique(t.begin(), t.end()), t.end());
    return t;
}

}  // namespace

MotionTransform MotionTransform::then(const MotionTransform& next) const {
    if (!moving() && !next.moving()) return MotionTransform(next.mats_[0] * mats_[0]);
    std::vector<float> times = !moving()        ? next.times_
                               : !next.moving() ? times_
                                                : unionTimes(times_, next.times_);
    std::vector<Mat4> mats;
    for (float t : times) mats.push_back(next.at(t) * at(t));
    return MotionTransform(std::move(times), std::move(mats));
}

MotionTransform MotionTransform::after(const Mat4& before) const {
    MotionTransform r = *this;
    for (Mat4& m : r.mats_) m = m * before;
    return r;
}

void MotionTransform::concatenate(const Mat4& m) {
    for (Mat4& x : mats_) x = x * m;
}

void MotionTransform::concatenate(const MotionTransform& m) {
    // this * m at every time of either.
    *this = m.then(*this);
}

MotionTransform MotionTransform::inverse() const {
    MotionTransform r = *this;
    for (Mat4& m : r.mats_) m = glm::inverse(m);
    return r;
}

}  // namespace reyes
