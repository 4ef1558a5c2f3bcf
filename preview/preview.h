// Irradiance splatting for previews (book chapter 5): records splatted onto the image through
// a G-buffer of visible points, on the GPU (OpenGL 4.3+ through headless EGL) or on the CPU
// with the same arithmetic (the reference, and the fallback where no GL context can be made).
//
// The preview knows no renderer and no ray tracer: it gets a G-buffer, an icache::Cache and a
// record maker (a callback that samples one hemisphere) from whoever drives it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "icache/cache.h"

namespace preview {

using Vec3 = glm::vec3;
using Vec4 = glm::vec4;

/// The camera the G-buffer was seen through, in RenderMan's conventions: camera space is
/// left-handed (+z into the screen); raster x, y in pixels with y down.
struct View {
    int width = 1, height = 1;
    glm::mat4 worldToCamera{1.0f};
    bool perspective = true;
    float focal = 1;  ///< 1 / tan(fov / 2)
    float screen[4] = {-1, 1, -1, 1};  ///< ScreenWindow left right bottom top
    float hither = 1e-4f;

    /// Camera space to raster (z stays the camera depth).
    Vec3 toRaster(const Vec3& cameraP) const;
    /// The camera-space point on the z = 1 plane (perspective) or the z = 0 plane
    /// (orthographic) through raster point (x, y), and the direction of the ray through it.
    void rasterRay(float x, float y, Vec3& origin, Vec3& direction) const;
    /// The world size of one pixel at camera depth z (the projected pixel size of eq. 2.15).
    float pixelSize(float z) const;
    /// A conservative raster rectangle of the sphere (world centre, radius): [x0, x1) x [y0, y1)
    /// in pixels, clipped to the image; false when it covers no pixel.
    bool sphereRect(const Vec3& centre, float radius, int& x0, int& y0, int& x1, int& y1) const;
};

/// The points seen through pixel centres, world space: position, unit normal (facing the
/// camera), diffuse reflectance, and the direct light they reflect (what a matte surface of
/// that reflectance returns: Cs x sum of Cl cos, RenderMan's diffuse() convention).
struct GBuffer {
    View view;
    std::vector<Vec3> P, N, albedo, direct;
    std::vector<uint8_t> valid;  ///< 0: nothing seen (background)
    void resize(const View& v);
    size_t size() const { return valid.size(); }
};

/// How records are weighed when splatted: as the cache weighs them in queries.
struct SplatSettings {
    icache::Weighting weighting = icache::Weighting::Ward;
    float accuracy = 0.25f;  ///< a (Ward) or kappa (Tabellion), smoothing included
    float inFrontTolerance = 0.01f;
    bool useGradients = true;
};

/// The settings the cache's queries at `smoothing` use (Ward: a x s, Tabellion: kappa / s).
SplatSettings splatSettingsFor(const icache::Settings& cache, float smoothing);

/// Accumulates (sum w E, sum w) per pixel over the records splatted since clear().
class Splatter {
  public:
    virtual ~Splatter() = default;
    /// "OpenGL: <renderer string>" or "CPU".
    virtual std::string name() const = 0;
    /// The visible points to splat over; g must outlive the splats (the CPU splatter reads it
    /// where it is: a copy of a 512 x 512 G-buffer was a tenth of a preview's splatting).
    virtual void setGBuffer(const GBuffer& g) = 0;
    virtual void clear() = 0;
    /// Splats records [first, first + count) of `cache` (Algorithm 14) with their current R.
    virtual void splat(const icache::Cache& cache, size_t first, size_t count,
                       const SplatSettings& settings) = 0;
    /// The accumulated buffer, row by row from the top (raster order).
    virtual void read(std::vector<Vec4>& sums) = 0;
};

/// The CPU splatter (icache's own weight, in-front test and extrapolation), on all cores.
std::unique_ptr<Splatter> makeCpuSplatter();
/// The OpenGL splatter, or null with `why` when no context can be made here.
std::unique_ptr<Splatter> makeGlSplatter(std::string* why);
enum class SplatterChoice {
    Automatic,  ///< OpenGL on a hardware GPU; the CPU where GL is software (llvmpipe) or absent
    OpenGL,     ///< OpenGL whatever renders it (the CPU one only where no context can be made)
    Cpu,
};
/// The splatter `choice` asks for; a fallback to the CPU one is said once on stderr.
std::unique_ptr<Splatter> makeSplatter(SplatterChoice choice = SplatterChoice::Automatic);
/// True for Mesa's software rasterisers (llvmpipe, softpipe, swrast): slower than the CPU splatter.
bool softwareRenderer(const std::string& name);
/// Whether the machine shows a GPU device a hardware EGL context could use (a DRM render
/// node, /dev/dri/renderD*, or NVIDIA's /dev/nvidia*). Without one, OpenGL here is Mesa's
/// software rasteriser, and the automatic choices need not start it to find that out
/// (starting it took a tenth of a second, a tenth of a preview).
bool gpuDevicePresent();

/// Splats one record into `sums` on the CPU (the scan of Algorithm 17 step 4). Returns how
/// far it reaches on screen: half the shorter side of its raster rectangle (0: no pixel).
float splatRecord(const GBuffer& g, const icache::Record& r, const SplatSettings& settings,
                  std::vector<Vec4>& sums);

/// Makes the record for G-buffer pixel (x, y): the hemisphere above g.P/g.N sampled by the
/// renderer (ray tracing) or by preview::PlaneSampler (rasterising, §5.3).
using RecordMaker = std::function<icache::Record(const GBuffer& g, int x, int y)>;
/// Makes the records of several pixels at once (a GPU draws many hemispheres per read-back).
using BatchRecordMaker =
    std::function<std::vector<icache::Record>(const GBuffer& g, const std::vector<glm::ivec2>& pixels)>;

struct FillSettings {
    SplatSettings detect;   ///< weighing for the cache-miss scan (the cache's own accuracy)
    size_t maxNewRecords = 0;  ///< progressive filling (§5.5.2): at most this many (0: no limit)
    int maxRounds = 16;     ///< rescans after neighbour clamping shrank records
    /// Misses made together (BatchRecordMaker): the next ones in scan order at least
    /// `batchSpacing` pixels from each other; those an earlier one of the batch then covers
    /// are dropped. 1: one at a time (Algorithm 17 as written).
    int batch = 1;
    float batchSpacing = 8;
    /// Misses of a batch at least as far apart as the last batch's records reach on screen
    /// (the median, half its rectangle's shorter side), batchSpacing the least: a record
    /// that reaches a later miss of its batch makes that one's record wasted. For records
    /// that cost more than a batch's read-back (ray-traced); the plane sampler wants its
    /// batches full.
    bool spacingFromReach = false;
};

struct FillReport {
    size_t created = 0;
    int rounds = 0;
    size_t uncovered = 0;  ///< valid pixels no record reaches after the last round
    size_t discarded = 0;  ///< records of a batch dropped: an earlier one reached their pixel
    double splatSeconds = 0, createSeconds = 0, scanSeconds = 0;
};

/// Algorithm 17 steps 2-4: splat the cache's records, read the weights back, scan them in
/// scanline order and make a record (through `make`, stored in `cache` with neighbour
/// clamping) wherever a valid pixel has zero weight, splatting it on the CPU at once. Rounds
/// repeat while neighbour clamping leaves pixels uncovered.
FillReport fillCache(Splatter& splatter, const GBuffer& g, icache::Cache& cache,
                     const RecordMaker& make, const FillSettings& settings);
/// The same with records made in batches (settings.batch): deterministic for a scene, the
/// batch composition depends only on the scan.
FillReport fillCache(Splatter& splatter, const GBuffer& g, icache::Cache& cache,
                     const BatchRecordMaker& make, const FillSettings& settings);

/// The preview image (Algorithm 17 step 5): per pixel the normalised irradiance E = sum wE /
/// sum w, and the radiance Cs (direct + E / pi). Pixels no record reaches get E = 0.
struct Composite {
    std::vector<Vec3> irradiance, radiance;
    size_t uncovered = 0;
};
Composite compose(const GBuffer& g, const std::vector<Vec4>& sums);

}  // namespace preview
