// An irradiance cache record (book §2.2.3) and the weights that decide where it is reused:
// Ward et al.'s (eq. 2.8) and Tabellion and Lamorlette's (eq. 2.11-2.12), the "in front" test
// (eq. 2.10) and extrapolation with both gradients (eq. 2.7).
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>

#include "icache/hemisphere.h"

namespace icache {

/// 1 / sqrt(1 - cos 10 degrees): the normal term of eq. 2.12 reaches 1 at 10 degrees.
inline const float kNormalScale = 1.0f / std::sqrt(1.0f - std::cos(10.0f * 3.14159265f / 180.0f));

struct Record {
    Vec3 P{0.0f}, N{0.0f, 0.0f, 1.0f};
    Color E{0.0f};
    /// per colour channel, world space
    Vec3 rotationGradient[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    /// per colour channel, world space
    Vec3 translationGradient[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    /// R_i^clamp: the distance to surfaces interpolation uses (changed by neighbour clamping
    /// while other threads read it: atomic).
    std::atomic<float> R{0};
    std::atomic<float> Roriginal{0};  ///< R_i before the spacing limits (neighbour clamping)
    float Rmin = 0, Rmax = 0;         ///< spacing limits (eq. 2.15), world units
    /// R_i as made (the limits applied), before neighbour clamping lowered it: what a shot's
    /// later frames test their points' coverage with, so that a point covered when its
    /// frame made records is covered in every frame that keeps them (temporal caching).
    float Rmade = 0;
    /// per colour channel (§4.2.4.2)
    Vec3 dominant[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    float time = 0;                   ///< the frame it was made in (temporal caching)
    uint32_t owner = 0;               ///< the renderer's tag (which pass and tile made it)
    /// Temporal caching (icache/temporal.h): tau = E(t_i + 1) / E(t_i) (eq. 6.2; 1: no change
    /// known), and the temporal gradients of E and of both gradients, per frame (eq. 6.6-6.7).
    float tau = 1;
    Color temporalE{0.0f};
    Vec3 temporalRotationGradient[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    Vec3 temporalTranslationGradient[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    /// How its hemisphere was sampled, so that a later frame can trace the same directions
    /// again (the future estimate, §6.4): the directions' seed, the samples asked for, the
    /// rays' reach, and the renderer's tag of the surface the record lies on (kNoSurface:
    /// none known), whose motion carries it from frame to frame.
    static constexpr uint32_t kNoSurface = 0xffffffffu;
    uint32_t seed = 0;
    int samples = 0;
    uint32_t surface = kNoSurface;
    float maxDistance = 1e30f;

    Record() = default;
    Record(const Record& o) { *this = o; }
    Record& operator=(const Record& o);
};

enum class Weighting {
    Ward,       ///< eq. 2.8, w = 1 / (|p - pi| / Ri + sqrt(1 - n . ni)) - 1 / a
    Tabellion,  ///< eq. 2.11, w = 1 - kappa max(|p - pi| / (Ri / 2), sqrt(1 - n . ni) / sqrt(1 - cos 10))
};

/// How far from its position a record can have weight, for the accuracy `a` (Ward) or
/// `kappa` (Tabellion): a R (Ward, for an equal normal), R / (2 kappa) (Tabellion).
inline float validityRadius(Weighting w, float accuracy, float R) {
    return w == Weighting::Ward ? accuracy * R : R / (2.0f * accuracy);
}

/// The weight of record `r` at (p, n) with its distance to surfaces taken as `R`, 0 outside
/// its validity area.
inline float weight(Weighting w, float accuracy, const Record& r, const Vec3& p, const Vec3& n,
                    float R) {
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

/// The weight of record `r` at (p, n), 0 outside its validity area.
inline float weight(Weighting w, float accuracy, const Record& r, const Vec3& p, const Vec3& n) {
    return weight(w, accuracy, r, p, n, r.R.load(std::memory_order_relaxed));
}

/// eq. 2.10: true when the record lies in front of p (it must not be used there).
/// `tolerance` is the "small negative value", as a fraction of the record's R.
inline bool inFront(const Record& r, const Vec3& p, const Vec3& n, float tolerance, float R) {
    // eq. 2.10: d_i(p) = (p - p_i) . (n + n_i) / 2
    const float d = glm::dot(p - r.P, 0.5f * (n + r.N));
    return d < -tolerance * R;
}
inline bool inFront(const Record& r, const Vec3& p, const Vec3& n, float tolerance = 0.01f) {
    return inFront(r, p, n, tolerance, r.R.load(std::memory_order_relaxed));
}

/// eq. 2.7: the record's irradiance carried to (p, n) with both gradients.
inline Color extrapolate(const Record& r, const Vec3& p, const Vec3& n) {
    // eq. 2.7: E_i + (n_i x n) . grad_r E_i + (p - p_i) . grad_t E_i, per channel
    const Vec3 axis = glm::cross(r.N, n), offset = p - r.P;
    Color e = r.E;
    for (int c = 0; c < 3; ++c)
        e[c] += glm::dot(axis, r.rotationGradient[c]) + glm::dot(offset, r.translationGradient[c]);
    return glm::max(e, Color(0.0f));
}

}  // namespace icache
