// The stochastic hider: shaded grids, busted into micropolygons, sampled at jittered pixel
// samples that each have their own time in the shutter and their own lens position; visible
// points composited front to back; samples reconstructed into pixels by the pixel filter.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "reyes/camera.h"
#include "reyes/filters.h"
#include "reyes/math.h"

namespace reyes {

/// A grid after shading: raster positions at its motion times, and what each vertex shows.
struct ShadedGrid {
    int nu = 0, nv = 0;
    size_t count() const { return size_t(nu + 1) * size_t(nv + 1); }
    std::vector<float> times;  ///< motion sample times (one: not moving)
    std::vector<Vec3> pos;     ///< per time, per vertex: raster x, y and camera depth z
    std::vector<Vec3> C, O;    ///< per vertex: colour and opacity
    std::vector<float> aov;    ///< per vertex: the frame's AOV values, `aovSize` each
    int aovSize = 0;
    std::vector<uint8_t> skip; ///< per micropolygon: 1 when culled (backfacing, behind the eye)
    bool smooth = false;
    bool matte = false;
    bool opaque = true;        ///< every O is 1
    std::shared_ptr<const class TrimRegion> trim;  ///< trim curves, tested at each sample
    std::vector<Vec2> uv;      ///< per vertex (u, v), when trimmed
    std::vector<Vec2> disk;    ///< per vertex: position in a point's disk (keep |d| <= 1)
    Box2 bound;                ///< raster bound over the shutter and the lens
    float zmin = 0, zmax = 0;
    uint64_t key = 0;          ///< deterministic order
};

struct HiderStats {
    uint64_t micropolygons = 0;
    uint64_t sampleTests = 0;
    uint64_t sampleHits = 0;
};

/// The samples of one bucket (its pixels plus the filter's margin), their visible points, and
/// the pixels they reconstruct.
class SampleBuffer {
public:
    /// Pixels [x0, x1) x [y0, y1) are reconstructed; samples cover `margin` more on each side.
    SampleBuffer(const Camera& camera, int x0, int y0, int x1, int y1, int margin, int xs, int ys,
                 bool jitter, int aovSize, uint32_t seed);

    void sample(const ShadedGrid& grid, HiderStats& stats);
    /// Keep the second-nearest depth too (for the midpoint depth filter).
    void trackSecondDepth(bool on) { trackSecond_ = on; }

    /// Filters the samples into pixels: out gets R G B A Z then the AOVs, per pixel, row-major
    /// over [x0, x1) x [y0, y1).
    enum class DepthFilter { Min, Max, Average, Midpoint };
    void resolve(const PixelFilter& filter, DepthFilter depth, std::vector<float>& out) const;

private:
    struct Layer {
        float z;
        Vec3 C, O;
        bool matte;
        uint32_t aov;  // offset into layerAov_
    };
    struct Sample {
        float x, y, time, lensX, lensY;
        float z = kInfinity;  // nearest opaque hit
        float z2 = kInfinity; // second nearest (the midpoint depth filter)
        Vec3 C{0.0f};
        bool matte = false;
        bool hit = false;
    };
    void hit(size_t s, float z, const Vec3& C, const Vec3& O, bool matte, const float* aov);
    void composite(size_t s, Vec3& C, float& alpha, float* aov) const;

    const Camera& camera_;
    int x0_, y0_, x1_, y1_, margin_;
    int sx0_, sy0_, sx1_, sy1_;  // sample region in pixels
    int xs_, ys_, spp_;
    int aovSize_;
    bool trackSecond_ = false;
    std::vector<Sample> samples_;  // per pixel of the sample region, spp each
    std::vector<float> aov_;       // opaque hit AOVs, aovSize_ per sample
    std::vector<std::vector<Layer>> layers_;  // transparent hits, per sample (lazily)
    std::vector<float> layerAov_;
};

}  // namespace reyes
