// Filtered texture lookups over a footprint: anisotropic box (trilinear probes along the long
// axis of the footprint's parallelogram, the mip level picked by its width) and elliptical
// weighted averages (EWA, Heckbert 1989) with a radial filter on one mip level's texels,
// blended between the two levels around the footprint's width.
#include <algorithm>
#include <cmath>

#include "shading/texture.h"

namespace reyes {

bool textureFilterNamed(const std::string& name, TextureFilter& out) {
    if (name == "box") out = TextureFilter::Box;
    else if (name == "gaussian") out = TextureFilter::Gaussian;
    else if (name == "triangle") out = TextureFilter::Triangle;
    else if (name == "disk") out = TextureFilter::Disk;
    else if (name == "radial-bspline") out = TextureFilter::RadialBspline;
    else return false;
    return true;
}

namespace {

bool wrap(int& i, int n, TextureWrap w) {
    if (i >= 0 && i < n) return true;
    switch (w) {
        case TextureWrap::Periodic: i = ((i % n) + n) % n; return true;
        case TextureWrap::Clamp: i = std::clamp(i, 0, n - 1); return true;
        case TextureWrap::Black: return false;
    }
    return false;
}

// The radial filters' weights at squared distance r2 (0 at the centre, 1 at the ellipse's edge).
float radialWeight(TextureFilter f, float r2) {
    switch (f) {
        case TextureFilter::Gaussian: return std::exp(-2.0f * r2) - std::exp(-2.0f);
        case TextureFilter::Triangle: return 1.0f - std::sqrt(r2);
        case TextureFilter::Disk: return 1.0f;
        case TextureFilter::RadialBspline: {
            // The cubic B-spline of support [-2, 2], reaching 0 at the edge.
            float x = 2.0f * std::sqrt(r2);
            if (x < 1) return (4.0f - 6.0f * x * x + 3.0f * x * x * x) / 6.0f;
            float y = 2.0f - x;
            return y * y * y / 6.0f;
        }
        case TextureFilter::Box: break;
    }
    return 1.0f;
}

// The mip level a filter reads, finer than log2(width) by these: a 2x2-averaged level read
// bilinearly blurs more than a box of its texel size (measured against brute-force means in
// texture_filter_test.cpp: box error 0.013 at 0, 0.0045 at 0.5; EWA 0.0065 at 0.5, 0.0025 at 1,
// where the ellipse holds at most about 300 texels).
constexpr float kBoxLodBias = 0.5f;
constexpr float kEwaLodBias = 1.0f;
float cross2(const float a[2], const float b[2]) { return a[0] * b[1] - a[1] * b[0]; }
float length2(const float a[2]) { return std::sqrt(a[0] * a[0] + a[1] * a[1]); }

}  // namespace

void bilinearTexel(const TextureImage::Level& l, TextureWrap sw, TextureWrap tw, float s, float t,
                   float out[4]) {
    // Texel centres sit at (i + 0.5) / width.
    float x = s * float(l.width) - 0.5f, y = t * float(l.height) - 0.5f;
    int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    float fx = x - float(x0), fy = y - float(y0);
    for (int c = 0; c < 4; ++c) out[c] = 0;
    for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
            int xi = x0 + dx, yi = y0 + dy;
            if (!wrap(xi, l.width, sw) || !wrap(yi, l.height, tw)) continue;
            float w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
            const float* p = &l.rgba[(size_t(yi) * size_t(l.width) + size_t(xi)) * 4];
            for (int c = 0; c < 4; ++c) out[c] += w * p[c];
        }
}

void TextureImage::trilinear(float lod, float s, float t, float out[4]) const {
    lod = std::clamp(lod, 0.0f, float(levels.size() - 1));
    const int l0 = int(std::floor(lod));
    const float f = lod - float(l0);
    float a[4], b[4];
    bilinearTexel(levels[size_t(l0)], swrap, twrap, s, t, a);
    if (f > 0 && size_t(l0 + 1) < levels.size()) {
        bilinearTexel(levels[size_t(l0 + 1)], swrap, twrap, s, t, b);
        for (int c = 0; c < 4; ++c) out[c] = a[c] * (1 - f) + b[c] * f;
    } else {
        for (int c = 0; c < 4; ++c) out[c] = a[c];
    }
}

void TextureImage::lookup(float s, float t, float ds, float dt, float blur, float out[4]) const {
    TextureFootprint f;
    f.s = s;
    f.t = t;
    f.ds1 = ds;
    f.dt2 = dt;
    filter(f, TextureFilter::Box, blur, out);
}

void TextureImage::filter(const TextureFootprint& f, TextureFilter kind, float blur,
                          float out[4]) const {
    for (int c = 0; c < 4; ++c) out[c] = 0;
    if (levels.empty()) return;
    if (kind != TextureFilter::Box) {
        ewa(f, kind, blur, out);
        return;
    }
    const float W = float(levels[0].width), H = float(levels[0].height);
    // The parallelogram's edges in texels of the finest level.
    const float a[2] = {f.ds1 * W, f.dt1 * H}, b[2] = {f.ds2 * W, f.dt2 * H};
    const float la = length2(a), lb = length2(b);
    const float* major = la >= lb ? a : b;
    float length = std::max(la, lb);
    // Its width across the long edge picks the mip level; the length sets the probes.
    float width = length > 0 ? std::fabs(cross2(a, b)) / length : 0.0f;
    const float blurTexels = std::max(0.0f, blur) * std::max(W, H);
    length = std::max(length, blurTexels);
    width = std::max({width, blurTexels, length / float(kMaxAnisotropy)});
    int probes = 1;
    if (width > 0) probes = std::clamp(int(std::ceil(length / width - 1e-3f)), 1, kMaxAnisotropy);
    const float lod = width > 1 ? std::max(0.0f, std::log2(width) - kBoxLodBias) : 0.0f;
    if (probes == 1) {
        trilinear(lod, f.s, f.t, out);
        return;
    }
    // Equal weights at the centres of `probes` equal pieces of the long edge: its box.
    const float step[2] = {major[0] / W, major[1] / H};
    for (int k = 0; k < probes; ++k) {
        const float o = (float(k) + 0.5f) / float(probes) - 0.5f;
        float v[4];
        trilinear(lod, f.s + o * step[0], f.t + o * step[1], v);
        for (int c = 0; c < 4; ++c) out[c] += v[c];
    }
    for (int c = 0; c < 4; ++c) out[c] /= float(probes);
}

void TextureImage::ewa(const TextureFootprint& f, TextureFilter kind, float blur,
                       float out[4]) const {
    const float W = float(levels[0].width), H = float(levels[0].height);
    // The ellipse's conjugate semi-axes in texels of the finest level, the longer first: the
    // ellipse through the corners of the footprint's parallelogram (edges / sqrt 2), so that
    // a radial filter reaches as far as the box's corners.
    const float k = 0.70710678f;
    float a[2] = {f.ds1 * W * k, f.dt1 * H * k}, b[2] = {f.ds2 * W * k, f.dt2 * H * k};
    if (length2(b) > length2(a)) {
        std::swap(a[0], b[0]);
        std::swap(a[1], b[1]);
    }
    const float tiny = 1e-6f;
    float la = length2(a);
    if (la < tiny) {
        a[0] = tiny;
        a[1] = 0;
        la = tiny;
    }
    // The width across the long axis: a degenerate (line) footprint gets a perpendicular one.
    float width = std::fabs(cross2(a, b)) / la;
    if (width < tiny) {
        b[0] = -a[1] / la * tiny;
        b[1] = a[0] / la * tiny;
        width = tiny;
    }
    // blur: at least that fraction of the texture across; eccentricity at most kMaxAnisotropy
    // (the width grows, as hardware filtering does, so the texel count stays bounded).
    const float blurTexels = std::max(0.0f, blur) * std::max(W, H);
    if (la < blurTexels) {
        a[0] *= blurTexels / la;
        a[1] *= blurTexels / la;
        la = blurTexels;
    }
    const float minWidth = std::max(blurTexels, la / float(kMaxAnisotropy));
    if (width < minWidth) {
        // Stretch b's component across a (keeping its share along a).
        const float along = (a[0] * b[0] + a[1] * b[1]) / (la * la);
        const float grow = minWidth / width;
        b[0] = along * a[0] + (b[0] - along * a[0]) * grow;
        b[1] = along * a[1] + (b[1] - along * a[1]) * grow;
        width = minWidth;
    }
    // The level where the ellipse is about four texels across, and the next coarser one.
    const float lod =
        std::clamp(std::log2(std::max(width, 1e-6f)) - kEwaLodBias, 0.0f, float(levels.size() - 1));
    const int l0 = int(std::floor(lod));
    const float frac = lod - float(l0);
    ewaLevel(l0, f.s, f.t, a, b, kind, out);
    if (frac > 0 && size_t(l0 + 1) < levels.size()) {
        float v[4];
        ewaLevel(l0 + 1, f.s, f.t, a, b, kind, v);
        for (int c = 0; c < 4; ++c) out[c] = out[c] * (1 - frac) + v[c] * frac;
    }
}

void TextureImage::ewaLevel(int level, float s, float t, const float axis1[2],
                            const float axis2[2], TextureFilter kind, float out[4]) const {
    const Level& L = levels[size_t(level)];
    const float sx = float(L.width) / float(levels[0].width),
                sy = float(L.height) / float(levels[0].height);
    const float a[2] = {axis1[0] * sx, axis1[1] * sy}, b[2] = {axis2[0] * sx, axis2[1] * sy};
    // The implicit ellipse A x^2 + B x y + C y^2 <= 1 with conjugate semi-axes a and b, widened
    // by a one-texel circle (the reconstruction filter, so that a magnified texture still
    // gets several texels).
    float A = a[1] * a[1] + b[1] * b[1] + 1, B = -2 * (a[0] * a[1] + b[0] * b[1]),
          C = a[0] * a[0] + b[0] * b[0] + 1;
    const float F = A * C - B * B / 4;
    A /= F;
    B /= F;
    C /= F;
    const float det = 4 * A * C - B * B;
    const float xr = std::sqrt(4 * C / det), yr = std::sqrt(4 * A / det);
    for (int c = 0; c < 4; ++c) out[c] = 0;
    const float x = s * float(L.width) - 0.5f, y = t * float(L.height) - 0.5f;
    if (!(xr < 256 && yr < 256)) {  // the footprint covers the whole level several times
        bilinearTexel(levels.back(), swrap, twrap, s, t, out);
        return;
    }
    float sum = 0;
    for (int yi = int(std::ceil(y - yr)); yi <= int(std::floor(y + yr)); ++yi) {
        const float dy = float(yi) - y;
        for (int xi = int(std::ceil(x - xr)); xi <= int(std::floor(x + xr)); ++xi) {
            const float dx = float(xi) - x;
            const float r2 = A * dx * dx + B * dx * dy + C * dy * dy;
            if (r2 >= 1) continue;
            const float w = radialWeight(kind, r2);
            sum += w;
            int tx = xi, ty = yi;
            if (!wrap(tx, L.width, swrap) || !wrap(ty, L.height, twrap)) continue;  // black
            const float* p = &L.rgba[(size_t(ty) * size_t(L.width) + size_t(tx)) * 4];
            for (int c = 0; c < 4; ++c) out[c] += w * p[c];
        }
    }
    if (sum > 0) {
        for (int c = 0; c < 4; ++c) out[c] /= sum;
    } else {
        bilinearTexel(L, swrap, twrap, s, t, out);
    }
}

}  // namespace reyes
