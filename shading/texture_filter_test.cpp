// Texture filtering against brute force: the anisotropic box filter against the mean of the
// finest level over the footprint's parallelogram, the radial (EWA) filters against their
// weighted mean over the ellipse, both sampled densely.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <random>

#include "shading/texture.h"

using namespace reyes;

namespace {

constexpr float kTwoPi = 6.2831853f;

// A grey texture of w x h texels, texel (x, y) = f(x + 0.5, y + 0.5), every mip level.
TextureImage makeImage(int w, int h, const std::function<float(float, float)>& f) {
    TextureImage img;
    img.channels = 1;
    img.levels.emplace_back();
    TextureImage::Level& l = img.levels[0];
    l.width = w;
    l.height = h;
    l.rgba.resize(size_t(w) * size_t(h) * 4);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float v = f(float(x) + 0.5f, float(y) + 0.5f);
            float* p = &l.rgba[(size_t(y) * size_t(w) + size_t(x)) * 4];
            p[0] = p[1] = p[2] = v;
            p[3] = 1;
        }
    img.buildMipLevels();
    return img;
}

float finest(const TextureImage& img, float s, float t) {
    float v[4];
    bilinearTexel(img.levels[0], img.swrap, img.twrap, s, t, v);
    return v[0];
}

// The mean of the finest level over the parallelogram centre +- edge1/2 +- edge2/2.
float boxReference(const TextureImage& img, const TextureFootprint& f) {
    const int m = 96;
    double sum = 0;
    for (int j = 0; j < m; ++j)
        for (int i = 0; i < m; ++i) {
            float u = (float(i) + 0.5f) / m - 0.5f, v = (float(j) + 0.5f) / m - 0.5f;
            sum += finest(img, f.s + u * f.ds1 + v * f.ds2, f.t + u * f.dt1 + v * f.dt2);
        }
    return float(sum / (m * m));
}

// The Gaussian-weighted mean of the finest level over the ellipse through the corners of the
// footprint's parallelogram, conjugate semi-axes edge / sqrt 2 (weight exp(-2 r^2) - exp(-2),
// r = 1 at the edge).
float gaussianReference(const TextureImage& img, const TextureFootprint& f) {
    const int m = 128;
    double sum = 0, weights = 0;
    for (int j = 0; j < m; ++j)
        for (int i = 0; i < m; ++i) {
            float u = 2 * (float(i) + 0.5f) / m - 1, v = 2 * (float(j) + 0.5f) / m - 1;
            float r2 = u * u + v * v;
            if (r2 >= 1) continue;
            double w = std::exp(-2.0 * r2) - std::exp(-2.0);
            u *= 0.70710678f;
            v *= 0.70710678f;
            sum += w * finest(img, f.s + u * f.ds1 + v * f.ds2, f.t + u * f.dt1 + v * f.dt2);
            weights += w;
        }
    return float(sum / weights);
}

// What the filter did before it was anisotropic: trilinear at the longer edge's size.
float isotropic(const TextureImage& img, const TextureFootprint& f) {
    const float W = float(img.levels[0].width), H = float(img.levels[0].height);
    float texels = std::max(std::hypot(f.ds1 * W, f.dt1 * H), std::hypot(f.ds2 * W, f.dt2 * H));
    float v[4];
    img.trilinear(texels > 1 ? std::log2(texels) : 0.0f, f.s, f.t, v);
    return v[0];
}

// Footprints `minor` to `minor * aspect` texels, any orientation, anywhere.
std::vector<TextureFootprint> footprints(int count, float minTexels, float maxTexels,
                                         float maxAspect, float size, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::vector<TextureFootprint> out;
    for (int k = 0; k < count; ++k) {
        float width = (minTexels + (maxTexels - minTexels) * unit(rng)) / size;
        float length = width * (1 + (maxAspect - 1) * unit(rng));
        float angle = kTwoPi * unit(rng);
        TextureFootprint f;
        f.s = unit(rng);
        f.t = unit(rng);
        f.ds1 = length * std::cos(angle);
        f.dt1 = length * std::sin(angle);
        f.ds2 = -width * std::sin(angle);
        f.dt2 = width * std::cos(angle);
        out.push_back(f);
    }
    return out;
}

// Detail in both directions at several scales (periods 7, 11 and 29 texels).
float pattern(float x, float y) {
    return 0.5f + 0.2f * std::sin(kTwoPi * x / 7) + 0.15f * std::sin(kTwoPi * (x + y) / 11) +
           0.15f * std::sin(kTwoPi * y / 29);
}

// The mean (and worst) error of `filter` and of the isotropic filter against `reference` over
// the footprints.
struct Errors {
    double filter = 0, isotropic = 0, worst = 0;
};
Errors errors(const TextureImage& img, const std::vector<TextureFootprint>& fs, TextureFilter filter,
              float (*reference)(const TextureImage&, const TextureFootprint&)) {
    Errors e;
    for (const TextureFootprint& f : fs) {
        float ref = reference(img, f), v[4];
        img.filter(f, filter, 0, v);
        e.filter += std::fabs(v[0] - ref);
        e.isotropic += std::fabs(isotropic(img, f) - ref);
        e.worst = std::max(e.worst, double(std::fabs(v[0] - ref)));
    }
    e.filter /= double(fs.size());
    e.isotropic /= double(fs.size());
    return e;
}

}  // namespace

TEST_CASE("texture box filter: elongated footprints average their parallelogram",
          "[shading][texture]") {
    const int size = 256;
    TextureImage img = makeImage(size, size, pattern);
    const Errors e = errors(img, footprints(200, 1.5f, 4.0f, 12.0f, float(size), 7), TextureFilter::Box,
                            boxReference);
    INFO("mean error: anisotropic " << e.filter << ", isotropic " << e.isotropic << "; worst " << e.worst);
    CHECK(e.filter < 0.008);
    CHECK(e.isotropic > 5 * e.filter);
    CHECK(e.worst < 0.04);
}

TEST_CASE("texture gaussian filter (EWA) matches the weighted mean over its ellipse",
          "[shading][texture]") {
    const int size = 256;
    TextureImage img = makeImage(size, size, pattern);
    const Errors e = errors(img, footprints(120, 2.0f, 5.0f, 10.0f, float(size), 11),
                            TextureFilter::Gaussian, gaussianReference);
    INFO("mean error: EWA " << e.filter << ", isotropic " << e.isotropic);
    CHECK(e.filter < 0.006);
    CHECK(e.isotropic > 5 * e.filter);
}

TEST_CASE("texture filters keep a constant, split a step evenly, widen with blur",
          "[shading][texture]") {
    TextureImage flat = makeImage(64, 64, [](float, float) { return 0.37f; });
    TextureImage step = makeImage(64, 64, [](float x, float) { return x < 32 ? 0.0f : 1.0f; });
    step.swrap = TextureWrap::Clamp;
    const TextureFilter all[] = {TextureFilter::Box, TextureFilter::Gaussian, TextureFilter::Triangle,
                                 TextureFilter::Disk, TextureFilter::RadialBspline};
    for (TextureFilter k : all) {
        // An ellipse 8 x 2 texels, long axis across the step and along it.
        for (int along = 0; along < 2; ++along) {
            TextureFootprint f;
            f.s = 0.5f;
            f.t = 0.5f;
            f.ds1 = along ? 0 : 8.0f / 64;
            f.dt1 = along ? 8.0f / 64 : 0;
            f.ds2 = along ? 2.0f / 64 : 0;
            f.dt2 = along ? 0 : 2.0f / 64;
            float v[4];
            flat.filter(f, k, 0, v);
            CHECK(v[0] == Approx(0.37f).margin(1e-5));
            step.filter(f, k, 0, v);
            CHECK(v[0] == Approx(0.5f).margin(0.02));
        }
    }
    // Beside the step, a small footprint sees one side; blur reaches across.
    TextureFootprint f;
    f.s = 28.0f / 64;
    f.t = 0.5f;
    f.ds1 = f.dt2 = 1.0f / 64;
    for (TextureFilter k : all) {
        float sharp[4], blurred[4];
        step.filter(f, k, 0, sharp);
        step.filter(f, k, 0.5f, blurred);
        CHECK(sharp[0] < 0.01f);
        CHECK(blurred[0] > 0.2f);
    }
    TextureFilter named = TextureFilter::Box;
    CHECK(textureFilterNamed("radial-bspline", named));
    CHECK(named == TextureFilter::RadialBspline);
    CHECK_FALSE(textureFilterNamed("lanczos", named));
}
