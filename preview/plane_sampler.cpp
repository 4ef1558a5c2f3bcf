#include "preview/plane_sampler.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace preview {

namespace {
constexpr int kSub = 8;  // subsamples per pixel side for the exact pixel integrals
}

PlaneSampling::PlaneSampling(int resolution) : n_(std::max(2, resolution)) {
    const size_t count = size_t(n_) * size_t(n_);
    weight_.assign(count, 0.0f);
    cosine_.assign(count, 0.0f);
    translation_.assign(count, 0.0f);
    rotation_.assign(count, glm::vec2(0.0f));
    direction_.assign(count, Vec3(0.0f));
    // The plane at distance 1 spans [-2, 2]^2: fov = 2 atan 2 = 126.87 degrees.
    const double size = 4.0 / double(n_);
    for (int k = 0; k < n_; ++k)
        for (int j = 0; j < n_; ++j) {
            const size_t i = size_t(k) * size_t(n_) + size_t(j);
            double w = 0, rx = 0, ry = 0;
            glm::dvec3 dir(0.0);
            // Exact sums over the pixel: d omega = dA cos(theta) / |d|^2 = dA / |d|^3.
            for (int b = 0; b < kSub; ++b)
                for (int a = 0; a < kSub; ++a) {
                    const double x = -2.0 + size * (j + (a + 0.5) / kSub);
                    const double y = -2.0 + size * (k + (b + 0.5) / kSub);
                    const double len = std::sqrt(x * x + y * y + 1.0);
                    const double domega = size * size / (kSub * kSub) / (len * len * len);
                    const glm::dvec3 d(x / len, y / len, 1.0 / len);
                    w += d.z * domega;
                    // n x d = (-d.y, d.x, 0): the rotation gradient's direction (eq. 5.13)
                    rx += -d.y * domega;
                    ry += d.x * domega;
                    dir += d * domega;
                }
            // Border stretching (eq. 5.5): a pixel on the plane's edge also stands for the
            // directions between the edge and the horizon over the azimuths its outer side
            // covers. Integrated exactly: over phi, cos^2(theta_edge) / 2 for the cosine-
            // weighted solid angle (the book's (1 - cos theta_max) d phi is the cap above the
            // edge, not the band below the horizon) and the matching n x d integral.
            auto band = [&](double x0, double y0, double x1, double y1) {
                const int steps = 32;
                for (int s = 0; s < steps; ++s) {
                    const double ta = double(s) / steps, tb = double(s + 1) / steps, tm = (ta + tb) / 2;
                    const double xa = x0 + (x1 - x0) * ta, ya = y0 + (y1 - y0) * ta;
                    const double xb = x0 + (x1 - x0) * tb, yb = y0 + (y1 - y0) * tb;
                    const double xm = x0 + (x1 - x0) * tm, ym = y0 + (y1 - y0) * tm;
                    double dphi = std::atan2(yb, xb) - std::atan2(ya, xa);
                    if (dphi > M_PI) dphi -= 2 * M_PI;
                    if (dphi < -M_PI) dphi += 2 * M_PI;
                    dphi = std::abs(dphi);
                    const double phi = std::atan2(ym, xm);
                    const double theta = std::atan(std::sqrt(xm * xm + ym * ym));
                    const double c = std::cos(theta);
                    w += 0.5 * c * c * dphi;
                    // integral of sin^2 theta from theta to pi / 2
                    const double s2 = M_PI / 4 - theta / 2 + std::sin(2 * theta) / 4;
                    rx += -std::sin(phi) * s2 * dphi;
                    ry += std::cos(phi) * s2 * dphi;
                    // eq. 5.12: the band's direction halfway between the edge and the horizon
                    const double te = 0.5 * (theta + M_PI / 2);
                    dir += glm::dvec3(std::sin(te) * std::cos(phi), std::sin(te) * std::sin(phi), std::cos(te)) *
                           (0.5 * c * c * dphi);
                }
            };
            const double xl = -2.0 + size * j, xh = xl + size, yl = -2.0 + size * k, yh = yl + size;
            if (j == 0) band(xl, yl, xl, yh);
            if (j == n_ - 1) band(xh, yl, xh, yh);
            if (k == 0) band(xl, yl, xh, yl);
            if (k == n_ - 1) band(xl, yh, xh, yh);
            weight_[i] = float(w);
            rotation_[i] = glm::vec2(float(rx), float(ry));
            direction_[i] = Vec3(glm::normalize(dir));
            // The pixel centre's cosine: eq. 5.14's 4 cos^2 theta / N, the tangent-ray test.
            const double x = -2.0 + size * (j + 0.5), y = -2.0 + size * (k + 0.5);
            const double c = 1.0 / std::sqrt(x * x + y * y + 1.0);
            cosine_[i] = float(c);
            translation_[i] = float(4.0 * c * c / n_);
        }
}

double PlaneSampling::totalWeight() const {
    double s = 0;
    for (float w : weight_) s += w;
    return s;
}

icache::HemisphereEstimate PlaneSampling::estimate(const icache::Frame& frame, const Vec4* px,
                                                   float tangentCosine) const {
    icache::HemisphereEstimate e;
    const float inf = std::numeric_limits<float>::infinity();
    Vec3 E(0.0f), dominant[3] = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
    glm::vec2 rot[3] = {glm::vec2(0.0f), glm::vec2(0.0f), glm::vec2(0.0f)};
    glm::vec2 trans[3] = {glm::vec2(0.0f), glm::vec2(0.0f), glm::vec2(0.0f)};
    double weights = 0, inverse = 0;
    float nearest = inf;
    auto distance = [&](size_t i) { return px[i].w > 0 ? px[i].w : inf; };
    for (int k = 0; k < n_; ++k)
        for (int j = 0; j < n_; ++j) {
            const size_t i = size_t(k) * size_t(n_) + size_t(j);
            const Vec3 L(px[i]);
            const float r = distance(i);
            // E = sum L_jk Omega_jk cos theta_jk (§5.3.2), with the border bands
            E += L * weight_[i];
            for (int c = 0; c < 3; ++c) {
                rot[c] += L[c] * rotation_[i];  // eq. 5.13
                dominant[c] += L[c] * weight_[i] * direction_[i];
            }
            weights += weight_[i];
            if (r < inf) inverse += weight_[i] / r;
            if (cosine_[i] > tangentCosine) nearest = std::min(nearest, r);
            // eq. 5.14: radiance exchanged across the pixel's lower x and y edges as the point
            // moves, at the rate of the nearer of the two surfaces.
            if (j > 0) {
                const size_t o = i - 1;
                const float rm = std::min(r, distance(o));
                if (rm < inf)
                    for (int c = 0; c < 3; ++c) trans[c].x += translation_[i] / rm * (L[c] - px[o][c]);
            }
            if (k > 0) {
                const size_t o = i - size_t(n_);
                const float rm = std::min(r, distance(o));
                if (rm < inf)
                    for (int c = 0; c < 3; ++c) trans[c].y += translation_[i] / rm * (L[c] - px[o][c]);
            }
        }
    e.E = E;
    for (int c = 0; c < 3; ++c) {
        // local tangent-plane vectors to world space (stored so, §5.3.3)
        e.rotationGradient[c] = rot[c].x * frame.t + rot[c].y * frame.b;
        e.translationGradient[c] = trans[c].x * frame.t + trans[c].y * frame.b;
        const float len = glm::length(dominant[c]);
        e.dominant[c] = len > 0 ? frame.toWorld(dominant[c] / len) : Vec3(0.0f);
    }
    e.harmonicDistance = inverse > 0 ? float(weights / inverse) : inf;
    e.minimumDistance = nearest;
    return e;
}

}  // namespace preview
