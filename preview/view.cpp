#include <algorithm>
#include <cmath>

#include "preview/preview.h"

namespace preview {

Vec3 View::toRaster(const Vec3& c) const {
    float x = c.x, y = c.y;
    if (perspective) {
        const float iz = 1.0f / c.z;
        x *= iz * focal;
        y *= iz * focal;
    }
    const float sx = float(width) / (screen[1] - screen[0]), sy = float(height) / (screen[3] - screen[2]);
    return Vec3((x - screen[0]) * sx, (screen[3] - y) * sy, c.z);
}

void View::rasterRay(float x, float y, Vec3& origin, Vec3& direction) const {
    const float xs = screen[0] + x * (screen[1] - screen[0]) / float(width);
    const float ys = screen[3] - y * (screen[3] - screen[2]) / float(height);
    if (perspective) {
        origin = Vec3(0.0f);
        direction = glm::normalize(Vec3(xs / focal, ys / focal, 1.0f));
    } else {
        origin = Vec3(xs, ys, 0.0f);
        direction = Vec3(0, 0, 1);
    }
}

float View::pixelSize(float z) const {
    const float size = (screen[1] - screen[0]) / float(width);
    return perspective ? size * std::max(z, 0.0f) / focal : size;
}

bool View::sphereRect(const Vec3& centre, float radius, int& x0, int& y0, int& x1, int& y1) const {
    // The camera may scale: the sphere's camera-space radius by the largest axis scale.
    const glm::mat3 m(worldToCamera);
    const float scale = std::max({glm::length(m[0]), glm::length(m[1]), glm::length(m[2])});
    const Vec3 c = Vec3(worldToCamera * glm::vec4(centre, 1.0f));
    const float r = radius * scale;
    if (perspective && c.z + r <= hither) return false;  // wholly behind the eye
    if (perspective && c.z - r <= hither) {
        // It reaches the eye plane: its projection is unbounded, take the whole image.
        x0 = y0 = 0;
        x1 = width;
        y1 = height;
        return width > 0 && height > 0;
    }
    // The projection of the sphere lies in that of its bounding cube, the hull of the
    // cube's projected corners (all in front of the eye).
    float lox = 1e30f, loy = 1e30f, hix = -1e30f, hiy = -1e30f;
    for (int k = 0; k < 8; ++k) {
        const Vec3 corner = c + Vec3(k & 1 ? r : -r, k & 2 ? r : -r, k & 4 ? r : -r);
        const Vec3 p = toRaster(corner);
        lox = std::min(lox, p.x);
        hix = std::max(hix, p.x);
        loy = std::min(loy, p.y);
        hiy = std::max(hiy, p.y);
    }
    if (!(hix >= 0 && hiy >= 0 && lox <= float(width) && loy <= float(height))) return false;
    x0 = int(std::floor(std::max(lox, 0.0f)));
    y0 = int(std::floor(std::max(loy, 0.0f)));
    x1 = int(std::ceil(std::min(hix, float(width))));
    y1 = int(std::ceil(std::min(hiy, float(height))));
    return x1 > x0 && y1 > y0;
}

void GBuffer::resize(const View& v) {
    view = v;
    const size_t n = size_t(std::max(v.width, 0)) * size_t(std::max(v.height, 0));
    P.assign(n, Vec3(0.0f));
    N.assign(n, Vec3(0.0f, 0.0f, 1.0f));
    albedo.assign(n, Vec3(0.0f));
    direct.assign(n, Vec3(0.0f));
    valid.assign(n, 0);
}

SplatSettings splatSettingsFor(const icache::Settings& cache, float smoothing) {
    SplatSettings s;
    s.weighting = cache.weighting;
    const float k = std::max(smoothing, 1e-3f);
    s.accuracy = cache.weighting == icache::Weighting::Ward ? cache.accuracy * k : cache.accuracy / k;
    s.inFrontTolerance = cache.inFrontTolerance;
    s.useGradients = cache.useGradients;
    return s;
}

Composite compose(const GBuffer& g, const std::vector<Vec4>& sums) {
    // Algorithm 17 step 5: E /= w, L_o = direct + E rho / pi (the direct term already carries
    // its reflectance).
    Composite c;
    const size_t n = g.size();
    c.irradiance.assign(n, Vec3(0.0f));
    c.radiance.assign(n, Vec3(0.0f));
    for (size_t i = 0; i < n && i < sums.size(); ++i) {
        if (!g.valid[i]) continue;
        if (sums[i].w > 0)
            c.irradiance[i] = Vec3(sums[i]) / sums[i].w;
        else
            ++c.uncovered;
        c.radiance[i] = g.direct[i] + g.albedo[i] * c.irradiance[i] * (1.0f / 3.14159265f);
    }
    return c;
}

}  // namespace preview
