#include "icache/temporal.h"

#include <algorithm>
#include <cmath>

namespace icache {

float temporalRatio(const Color& E0, const Color& E1) {
    // eq. 6.2: tau = E_1 / E_0, the channel farthest from 1.
    float tau = 1.0f, change = 0.0f;
    for (int c = 0; c < 3; ++c) {
        float ratio;
        if (E0[c] > 0)
            ratio = E1[c] / E0[c];
        else
            ratio = E1[c] > 0 ? kUnboundedRatio : 1.0f;
        if (std::fabs(ratio - 1.0f) > change) {
            change = std::fabs(ratio - 1.0f);
            tau = ratio;
        }
    }
    return tau;
}

bool temporallyValid(const Record& r, float t, const TemporalSettings& s) {
    const float age = t - r.time;
    if (age < 0) return false;                        // made in a later frame
    if (!(age < float(s.maxLifespan))) return false;  // eq. 6.5
    // eq. 6.3-6.4: w^t = 1 / ((tau - 1)(t - t_i)) >= 1 / a^t, i.e. |tau - 1| age <= a^t (the
    // birth frame itself has an infinite weight).
    return !(std::fabs(r.tau - 1.0f) * age > s.accuracy);
}

int lifespan(const Record& r, const TemporalSettings& s) {
    const float change = std::fabs(r.tau - 1.0f);
    int frames = s.maxLifespan;
    if (change > 0) {
        const float ages = std::floor(s.accuracy / change) + 1.0f;  // ages 0 .. a^t / |tau - 1|
        if (ages < float(frames)) frames = int(ages);
    }
    return std::max(1, frames);
}

void setExtrapolatedGradients(Record& r, const HemisphereEstimate& next) {
    // eq. 6.6, with t_1 - t_0 = 1 frame.
    r.tau = temporalRatio(r.E, next.E);
    r.temporalE = next.E - r.E;
    for (int c = 0; c < 3; ++c) {
        r.temporalRotationGradient[c] = next.rotationGradient[c] - r.rotationGradient[c];
        r.temporalTranslationGradient[c] = next.translationGradient[c] - r.translationGradient[c];
    }
}

void setInterpolatedGradients(Record& r, const Record& replacement) {
    // eq. 6.7
    const float span = replacement.time - r.time;
    if (!(span > 0)) return;
    r.temporalE = (replacement.E - r.E) / span;
    for (int c = 0; c < 3; ++c) {
        r.temporalRotationGradient[c] =
            (replacement.rotationGradient[c] - r.rotationGradient[c]) / span;
        r.temporalTranslationGradient[c] =
            (replacement.translationGradient[c] - r.translationGradient[c]) / span;
    }
}

Color extrapolateInTime(const Record& r, const Vec3& p, const Vec3& n, float t) {
    // §6.3: E_i(p, t) = E_i + dE_i/dt (t - t_i) + (n_i x n) . (grad_n E_i + d grad_n E_i/dt
    // (t - t_i)) + (p - p_i) . (grad_p E_i + d grad_p E_i/dt (t - t_i)), per channel.
    const float age = t - r.time;
    const Vec3 axis = glm::cross(r.N, n), offset = p - r.P;
    Color e = r.E + r.temporalE * age;
    for (int c = 0; c < 3; ++c)
        e[c] += glm::dot(axis, r.rotationGradient[c] + r.temporalRotationGradient[c] * age) +
                glm::dot(offset, r.translationGradient[c] + r.temporalTranslationGradient[c] * age);
    return glm::max(e, Color(0.0f));
}

}  // namespace icache
