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
    std::vector<uint8_t> skip;  ///< per micropolygon: 1 when culled (backfacing, behind the eye)
    int csg = -1;               ///< the CSG primitive solid it bounds (FrameScene::csg), or -1
    std::vector<uint8_t> back;  ///< CSG grids, per micropolygon: 1 when facing away (leaving)
    bool smooth = false;
    bool matte = false;
    bool opaque = true;                            ///< every O is 1
    std::shared_ptr<const class TrimRegion> trim;  ///< trim curves, tested at each sample
    std::vector<Vec2> uv;                          ///< per vertex (u, v), when trimmed
    std::vector<Vec2> disk;  ///< per vertex: position in a point's disk (keep |d| <= 1)
    Box2 bound;              ///< raster bound over the shutter and the lens
    /// Raster bounds (shutter and lens) of blocks of kBlock x kBlock micropolygons, row by
    /// row: buckets skip the blocks they do not touch. Made by prepareForSampling().
    static constexpr int kBlock = 8;
    int blocksU = 0, blocksV = 0;
    std::vector<Box2> blockBound;
    std::vector<float> blockZmin;  ///< nearest depth of each block
    float zmin = 0, zmax = 0;
    uint64_t key = 0;  ///< deterministic order
};

/// Computes the grid's block bounds (and its overall bound) for sampling with `camera`.
void prepareForSampling(ShadedGrid& grid, const Camera& camera);

struct HiderStats {
    uint64_t micropolygons = 0;
    uint64_t sampleTests = 0;
    uint64_t sampleHits = 0;
    uint64_t culledBlocks = 0;  ///< blocks of micropolygons wholly behind what the pixels see
};

/// The samples of one bucket (its pixels plus the filter's margin), their visible points, and
/// the pixels they reconstruct.
class SampleBuffer {
  public:
    /// Samples `xs` x `ys` per pixel; `margin` pixels around each bucket are sampled too (for
    /// the filter). A buffer is reused from bucket to bucket by start().
    SampleBuffer(const Camera& camera, int margin, int xs, int ys, bool jitter, int aovSize,
                 uint32_t seed);
    /// The same, started on pixels [x0, x1) x [y0, y1).
    SampleBuffer(const Camera& camera, int x0, int y0, int x1, int y1, int margin, int xs, int ys,
                 bool jitter, int aovSize, uint32_t seed);
    /// Empties the buffer and places the samples of pixels [x0, x1) x [y0, y1) (and the margin).
    void start(int x0, int y0, int x1, int y1);

    void sample(const ShadedGrid& grid, HiderStats& stats);
    /// True when raster bound `box` lies within the sampled pixels and every pixel it touches
    /// already sees opaque surfaces nearer than `zmin` at all its samples.
    bool hidden(const Box2& box, float zmin) const;
    /// The farthest nearest-opaque depth over pixel (px, py)'s samples: infinite while one of
    /// them sees no opaque surface. The pixel must lie in the sampled region.
    float pixelOpaqueDepth(int px, int py) const {
        if (!placed_) return kInfinity;  // nothing sampled yet
        return pixelMaxZ_[size_t(py - sy0_) * size_t(sx1_ - sx0_) + size_t(px - sx0_)];
    }
    /// The frame's CSG solids (RISpec 3.2 §5.8): grids with ShadedGrid::csg set are the
    /// boundaries of its primitive solids, shown only where the composite solid begins or ends.
    void setCsg(const std::vector<struct CsgNode>* tree);
    /// Keep the second-nearest depth too (for the midpoint depth filter).
    void trackSecondDepth(bool on) { trackSecond_ = on; }

    /// Filters the samples into pixels: out gets R G B A Z then the AOVs, per pixel, row-major
    /// over [x0, x1) x [y0, y1).
    enum class DepthFilter { Min, Max, Average, Midpoint };
    void resolve(const PixelFilter& filter, DepthFilter depth, std::vector<float>& out) const;
    /// resolve()'s Max depths alone, one per pixel (FLT_MAX where nothing opaque was hit), for
    /// a pass that only says where surfaces are: no colours composited, no filter. Not with CSG
    /// (false: resolve() then).
    /// `back`, when given: per pixel, 1 where a sample's nearest surface has C.x > 0.5 (the
    /// visibility pass marks so the vertices it sees from behind).
    bool farthestDepths(std::vector<float>& out, std::vector<uint8_t>* back = nullptr) const;

  private:
    /// Places the started bucket's samples (positions, times, lens positions) and empties
    /// what they saw: start() leaves it to the first grid.
    void place();
    bool placed_ = false;
    struct Layer {
        float z;
        Vec3 C, O;
        bool matte;
        uint32_t aov;   // offset into layerAov_
        uint32_t next;  // the sample's previous layer, or kNoLayer
        int32_t csg = -1;     // the CSG primitive solid it bounds, or -1
        bool back = false;    // CSG: facing away (the ray leaves the solid there)
        bool hidden = false;  // CSG: inside or outside the composite solid on both sides
    };
    static constexpr uint32_t kNoLayer = 0xffffffffu;
    // What the sample loops read (hot), and the rest.
    struct Sample {
        float x, y, time;
        float z = kInfinity;  // nearest opaque hit
    };
    struct SampleInfo {
        float lensX = 0, lensY = 0;
        float z2 = kInfinity;  // second nearest (the midpoint depth filter)
        Vec3 C{0.0f};
        bool matte = false;
        bool hit = false;
        uint32_t stratumIndex = 0;  // where byStratum_ keeps it
        uint32_t lensIndex = 0;     // where byLens_ keeps it
    };
    void hit(size_t s, float z, const Vec3& C, const Vec3& O, bool matte, const float* aov,
             int csg = -1, bool back = false);
    bool insideCsg(int node) const;
    const std::vector<struct CsgNode>* csg_ = nullptr;
    std::vector<int> csgRoot_;
    mutable std::vector<uint8_t> csgInside_;
    mutable std::vector<float> csgDepth_;  // per sample: the nearest opaque CSG surface shown
    void composite(size_t s, Vec3& C, float& alpha, float* aov) const;

    const Camera& camera_;
    int x0_ = 0, y0_ = 0, x1_ = 0, y1_ = 0, margin_;
    int sx0_ = 0, sy0_ = 0, sx1_ = 0, sy1_ = 0;  // sample region in pixels
    int xs_, ys_, spp_;
    int aovSize_;
    bool jitter_;
    uint32_t seed_;
    std::vector<int> timePerm_, lensPerm_;
    // x % d without a division (Lemire, Kaser and Kurz 2019: exact for every 32-bit x): the
    // per-pixel shuffles of place() take 2 spp of them.
    struct FastModulo {
        uint64_t m = 0;
        uint32_t d = 1;
        FastModulo() = default;
        explicit FastModulo(uint32_t divisor) : m(~uint64_t(0) / divisor + 1), d(divisor) {}
        uint32_t operator()(uint32_t x) const {
            return uint32_t((static_cast<unsigned __int128>(m * x) * d) >> 64);
        }
    };
    std::vector<FastModulo> modulo_;        // by divisor, 1 .. spp
    std::vector<float> jitterX_, jitterY_;  // one pixel's offsets within its strata
    mutable std::vector<float> sampleWeights_;  // resolve(): one pixel's samples' weights
    mutable std::vector<Layer> compositeLayers_;
    mutable std::vector<float> resolveValues_, weightX_, weightY_;
    mutable std::vector<uint8_t> reachedPixels_;  // resolve(): per sample-region pixel
    bool trackSecond_ = false;
    std::vector<Sample> samples_;   // per pixel of the sample region, spp each
    std::vector<SampleInfo> info_;  // the same order
    // Per pixel of the sample region: the farthest opaque depth of its samples (infinite while
    // one of them has none), and how many have none. Micropolygons and blocks wholly behind
    // it are skipped without visiting samples.
    std::vector<float> pixelMaxZ_;
    std::vector<int> unhit_;
    bool hiddenBehind(int px0, int py0, int px1, int py1, float zmin) const;
    // The sample of each time stratum in each pixel, stratum by stratum (motion blur visits
    // one stratum at a time across pixels); the same by lens stratum for depth of field.
    // Structure of arrays: visits test four neighbouring pixels' samples at once.
    struct StrataSamples {
        std::vector<float> x, y, time, z;  // z: a copy of the sample's nearest opaque depth
        std::vector<float> lensX, lensY;   // by lens stratum only
        std::vector<uint32_t> sample;
        void resize(size_t n, bool lens);
        void set(size_t i, const Sample& s, float lx, float ly, uint32_t index);
    };
    StrataSamples byStratum_, byLens_;
    std::vector<uint32_t> lensHits_;  // sample(): lens-strata samples to test
    bool strataFilled_ = false;       // byStratum_ made (only moving grids use it)
    void fillStrata();
    // The part of the lens disk (x, y in -1..1) each lens stratum covers.
    std::vector<Box2> lensCell_;
    size_t pixelCount_ = 0;
    std::vector<float> aov_;            // opaque hit AOVs, aovSize_ per sample
    std::vector<Layer> layers_;         // transparent hits, a list per sample
    std::vector<uint32_t> firstLayer_;  // per sample: its latest layer, or kNoLayer
    std::vector<float> layerAov_;
};

}  // namespace reyes
