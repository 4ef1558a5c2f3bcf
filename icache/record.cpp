#include "icache/record.h"

#include <algorithm>
#include <cmath>

namespace icache {

namespace {
// 1 / sqrt(1 - cos 10 degrees): the normal term of eq. 2.12 reaches 1 at 10 degrees.
const float kNormalScale = 1.0f / std::sqrt(1.0f - std::cos(10.0f * 3.14159265f / 180.0f));
}  // namespace

Record& Record::operator=(const Record& o) {
    P = o.P;
    N = o.N;
    E = o.E;
    for (int c = 0; c < 3; ++c) {
        rotationGradient[c] = o.rotationGradient[c];
        translationGradient[c] = o.translationGradient[c];
        dominant[c] = o.dominant[c];
    }
    R.store(o.R.load(std::memory_order_relaxed), std::memory_order_relaxed);
    Roriginal.store(o.Roriginal.load(std::memory_order_relaxed), std::memory_order_relaxed);
    Rmin = o.Rmin;
    Rmax = o.Rmax;
    time = o.time;
    owner = o.owner;
    return *this;
}

float validityRadius(Weighting w, float accuracy, float R) {
    return w == Weighting::Ward ? accuracy * R : R / (2.0f * accuracy);
}

float weight(Weighting w, float accuracy, const Record& r, const Vec3& p, const Vec3& n) {
    const float R = r.R.load(std::memory_order_relaxed);
    if (!(R > 0)) return 0;
    const float distance = glm::length(p - r.P);
    const float normalTerm = std::sqrt(std::max(0.0f, 1.0f - glm::dot(n, r.N)));
    if (w == Weighting::Ward) {
        // eq. 2.8, with the 1/a subtraction: zero at the border of the validity area.
        const float error = distance / R + normalTerm;
        if (!(error > 0)) return 1e10f;
        return std::max(0.0f, 1.0f / error - 1.0f / accuracy);
    }
    // eq. 2.11-2.12
    const float ep = distance / (0.5f * R), en = normalTerm * kNormalScale;
    return std::max(0.0f, 1.0f - accuracy * std::max(ep, en));
}

bool inFront(const Record& r, const Vec3& p, const Vec3& n, float tolerance) {
    // eq. 2.10: d_i(p) = (p - p_i) . (n + n_i) / 2
    const float d = glm::dot(p - r.P, 0.5f * (n + r.N));
    return d < -tolerance * r.R.load(std::memory_order_relaxed);
}

Color extrapolate(const Record& r, const Vec3& p, const Vec3& n) {
    // eq. 2.7: E_i + (n_i x n) . grad_r E_i + (p - p_i) . grad_t E_i, per channel
    const Vec3 axis = glm::cross(r.N, n), offset = p - r.P;
    Color e = r.E;
    for (int c = 0; c < 3; ++c)
        e[c] += glm::dot(axis, r.rotationGradient[c]) + glm::dot(offset, r.translationGradient[c]);
    return glm::max(e, Color(0.0f));
}

}  // namespace icache
