// Temporal irradiance caching (book chapter 6; Gautron et al., "Temporal radiance caching",
// 2007): a record made at frame t_i is reused in later frames while its irradiance changes
// little, judged by the temporal irradiance ratio tau = E(t_i + 1) / E(t_i) (eq. 6.2-6.4)
// and a maximum lifespan (eq. 6.5); between its birth and its replacement its irradiance and
// gradients move along temporal gradients (§6.3), extrapolated from the estimate of the next
// frame (eq. 6.6) or interpolated towards the record that replaces it (eq. 6.7).
//
// Frames are integers here, as in the book (t_1 - t_0 = 1): a record's `time` is the frame
// it was made in.
#pragma once

#include "icache/hemisphere.h"
#include "icache/record.h"

namespace icache {

enum class TemporalGradients {
    None,          ///< E_i as made, until the record expires (flickers when it is replaced)
    Extrapolated,  ///< eq. 6.6, from the estimate of the next frame
    Interpolated,  ///< eq. 6.7, towards the record that replaces it (needs a record pass)
};

struct TemporalSettings {
    /// a^t of eq. 6.4; 0: temporal caching off (a cache per frame).
    float accuracy = 0;
    /// delta t_max of eq. 6.5, in frames: no record is used this many frames after its birth.
    int maxLifespan = 20;
    TemporalGradients gradients = TemporalGradients::Interpolated;
    bool enabled() const { return accuracy > 0; }
};

/// What temporalRatio() gives a channel black at t_0 and lit at t_0 + 1: a change without
/// bound (finite, so that cache files keep it).
constexpr float kUnboundedRatio = 1e9f;

/// eq. 6.2: tau = E_1 / E_0, of the colour channel that changes most (relatively), so that
/// a change of colour alone shortens the record's life too. 1 where both are black.
float temporalRatio(const Color& E0, const Color& E1);

/// eq. 6.3 and 6.4 with eq. 6.5: whether record `r` may contribute at frame `t`. It may from
/// its birth frame on, while |tau - 1| (t - t_i) <= a^t (w_i^t >= 1 / a^t: the magnitude of
/// the change, whichever its sign) and t - t_i < delta t_max. Never before its birth.
bool temporallyValid(const Record& r, float t, const TemporalSettings& s);

/// How many frames from its birth on the record may contribute (eq. 6.4-6.5): its birth
/// frame counts; at least 1.
int lifespan(const Record& r, const TemporalSettings& s);

/// eq. 6.6: the extrapolated temporal gradients of `r` from `next`, the same hemisphere's
/// estimate one frame later (its rays traced in the next frame's world); sets tau too.
void setExtrapolatedGradients(Record& r, const HemisphereEstimate& next);

/// eq. 6.7: the interpolated temporal gradients of `r` towards `replacement`, the record
/// made at its position when it expired (t_l > t_i).
void setInterpolatedGradients(Record& r, const Record& replacement);

/// §6.3: record `r`'s irradiance at (p, n) at frame `t`: eq. 2.7 with E_i and both gradients
/// carried along their temporal gradients by (t - t_i).
Color extrapolateInTime(const Record& r, const Vec3& p, const Vec3& n, float t);

}  // namespace icache
