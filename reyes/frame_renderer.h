// The frame renderer's inside (not an interface: renderer.h is). One FrameRenderer renders one
// frame as a schedule of passes (passes.h) over buckets. Its parts live in files named for
// what they do:
//   renderer.cpp           setup, the pass schedule run in order, PreparedFrame
//   buckets.cpp            bounds, bucket placement, the wavefront of buckets, one bucket's work
//   grid_shading.cpp       a diced grid to a shaded, projected grid, in named steps
//   pass_depths.cpp        what a pass leaves the next: visible and cull depths
//   primitive_binding.cpp  primitives' shaders, lights and transformations; level of detail
//   hit_shading.cpp        what rays hit: shading, hit light for indirect rays, volumes
//   outputs.cpp            AOV planning, the imager, the frame buffer, the displays
//   render_stats.cpp       the --stats report
// The irradiance caches belong to the IrradianceDriver (irradiance_driver.h), not the frame.
#pragma once

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "reyes/camera.h"
#include "reyes/filters.h"
#include "reyes/geometry/nurbs.h"
#include "reyes/grid_services.h"
#include "reyes/hider.h"
#include "reyes/image.h"
#include "reyes/image_bands.h"
#include "reyes/irradiance_driver.h"
#include "reyes/passes.h"
#include "reyes/ray_services.h"
#include "reyes/renderer.h"
#include "reyes/shader_library.h"
#include "reyes/trace_scene.h"
#include "reyes/vertex_radiance.h"
#include "shading/texture.h"
#include "util/hash.h"
#include "util/parallel.h"

namespace reyes {

using Clock = std::chrono::steady_clock;

inline double seconds(Clock::duration d) {
    return std::chrono::duration<double>(d).count();
}

// The frame's AOVs: where each gets its values, and how many floats it has.
struct AovSpec {
    std::string name;
    int size = 1;
    ParamType type = ParamType::Float;
    int offset = 0;  // into a vertex's AOV values
};

// A primitive bound for this frame: its shaders, lights and transformations.
struct PrimState {
    std::shared_ptr<const PrimitiveContext> ctx;
    const Attributes* attrs = nullptr;
    MotionTransform objectToCamera;
    Mat4 open{1.0f}, openInverse{1.0f};
    bool flip = false;                   // normals from object space turn round
    bool flipCalculatedNormals = false;  // camera-space cross products turn round
    std::shared_ptr<const Shader> surface, displacement, atmosphere, interior, exterior;
    std::shared_ptr<const TrimRegion> trim;
    std::vector<const LightShader*> lights;
    float displacementPad = 0;  // object space
    bool visible = true;
};

/// An area light's shape glows with its radiance (hit_shading.cpp).
void addEmission(const PrimState& prim, ShadingGrid& g, float shapeArea);
/// True where a surface's light at ray hits is its shader's Ci (it reads no light).
bool emitsByShader(const PrimState& prim);
/// Attribute "irradiance" "color emission" (0: none).
Vec3 glowOf(const Attributes& a);
/// A grid of hits idx of one primitive (hit_shading.cpp): all primitive variables
/// (`everything`) or Cs alone; normals facing the ray, or as interpolated.
ShadingGrid hitGrid(const PrimState& prim, const raytrace::SurfacePoint* hits,
                    const std::vector<size_t>& idx, const ShadeVec* I, bool everything,
                    bool facingRay);

// A surface waiting in its first bucket to be split or diced.
struct Item {
    std::unique_ptr<Surface> surface;
    PrimState* prim = nullptr;
    uint64_t key = 0;
    int eyeSplits = 0;       // splits of its ancestors while they crossed the eye plane
    bool straddles = false;  // it crosses the eye plane (set when placed)
    float zmin = 0;          // nearest camera depth of its bound (set when placed)
    Box2 box{};              // raster bound (set when placed)
};

struct Bucket {
    int i = 0, j = 0;
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    std::mutex mutex;
    std::vector<Item> queue;
    std::vector<std::shared_ptr<const ShadedGrid>> grids;
    std::atomic<int> waiting{0};  // unfinished neighbours above and to the left
    std::atomic<bool> done{false};
};

class FrameRenderer : public RayProvider, public HitShader {
  public:
    FrameRenderer(FrameScene& frame, Diagnostics& diag, const RenderSettings& settings);

    void render();
    /// What a PreparedFrame needs: the frame set up for rays, nothing rendered.
    void prepare() {
        setup();
        traceScene();
    }
    const Camera& camera() const { return camera_; }
    const IrradianceDriver& irradiance() const { return *ic_; }
    /// The cache context of rays that are not a bucket's (the whole cache visible).
    IrradianceContext rayContext() const { return ic_->rayContext(textures_.get()); }
    void saveCache() { ic_->save(diag_); }

    // RayProvider, HitShader (hit_shading.cpp).
    const TraceScene* traceScene() const override;
    const HitShader* hitShader() const override { return this; }
    int maxTraceDepth() const override { return maxTraceDepth_; }
    void shadeHits(const raytrace::SurfacePoint* hits, const ShadeVec* I, size_t n, int depth,
                   ShadeVec* Ci, const Shader* const* incident = nullptr) const override;
    void shadeVolume(const Shader& volume, const ShadeVec* from, const ShadeVec* to, size_t n,
                     ShadeVec* Ci) const override;
    bool bakedRadiance(const raytrace::Scene& scene, const raytrace::Hit* hits, const Vec3* dirs,
                       size_t n, const IrradianceContext* context, ShadeVec* L, uint8_t* baked,
                       bool mayBake = true) const override;
    void hitRadiance(const raytrace::SurfacePoint* hits, const ShadeVec* I, size_t n, ShadeVec* L,
                     const IrradianceContext* context, int level, int samples, float maxerror,
                     ShadeVec* reflectance = nullptr,
                     const HitLightProfile* profile = nullptr) const override;
    const icache::PhotonMap* photonMap(const std::string& file) const override;
    int frameBounces() const override { return ic_->bounces(); }

  private:
    /// Adds the light hits idx of `prim` send of their own to L (see hitEmission in
    /// hit_shading.cpp); false: they reflect none.
    bool hitEmission(const PrimState& prim, const raytrace::SurfacePoint* hits,
                     const std::vector<size_t>& idx, const ShadeVec* I, ShadeVec* L) const;
    /// photon_pass.cpp: Hider "photon": photons from the lights into the maps the surfaces
    /// name (book §4.3.3.1); no image.
    /// `keep`: the maps stay in this frame's memory (Option "photon" "emit") instead of files.
    void photonPass(std::chrono::steady_clock::time_point start, int emit, bool keep);
    /// hit_shading.cpp: one path step from hits idx of one primitive (grid g of them, bounce
    /// `level`): each hit's reflected indirect light added to L.
    void pathStep(const PrimitiveContext& ctx, const ShadingGrid& g, const std::vector<size_t>& idx,
                  const IrradianceContext* context, int level, ShadeVec* L) const;
    // renderer.cpp
    void setup();
    void warnOnce(const std::string& what, const SourceLoc& loc);
    /// Places every primitive of the frame for pass `pass_`, from the first bucket.
    void placePrimitives();
    /// What the frame's passes depend on (and the cull depths' extent).
    PassSchedule planPasses();
    /// Runs `pass` over the placed primitives, after what it needs of the one before.
    void runPass(const RenderPass& pass);

    // shot_pass.cpp
    /// The frame's part of a shot's record pass (temporal caching): no image.
    void recordShotFrame(Clock::time_point start);

    // buckets.cpp
    bool bound(const Surface& s, const PrimState& p, Box2& box, bool* straddles = nullptr,
               float* nearest = nullptr) const;
    bool bucketRange(const Box2& box, int& i0, int& j0, int& i1, int& j1) const;
    void place(Item item, const Bucket* current);
    void makeBuckets();
    void runBuckets();
    void processBucket(Bucket& b);

    // grid_shading.cpp
    std::shared_ptr<ShadedGrid> shade(DicedGrid& diced, const PrimState& prim, uint64_t key,
                                      const Bucket& bucket);
    void runShaders(DicedGrid& d, const PrimState& prim, std::vector<Vec3>& Pobj,
                    const Bucket& bucket, bool geometryOnly, ShadingGrid& g);
    void collectAovs(ShadingGrid& g, ShadedGrid& s);
    /// The irradiance cache's view for a grid of bucket `b` in this pass.
    IrradianceContext irradianceFor(const Bucket& b) const;
    /// Needs the visibility pass's depths (haveDepth_).
    bool maybeVisible(const ShadeVec& cameraP, bool farSide) const;
    /// The camera-space length of a pixel at a camera-space point (0 behind the eye).
    float pixelSizeAt(const ShadeVec& cameraP) const;
    /// A camera-space point's I (from the eye, as the projection has it).
    ShadeVec eyeVectorAt(const ShadeVec& cameraP) const {
        return camera_.perspective() ? cameraP : ShadeVec(0.0f, 0.0f, cameraP.z);
    }
    /// A shot's record pass: records that expire at this frame and can be seen get their
    /// replacement at their own place, from their own directions (book §6.5).
    size_t replaceExpired(int t, int before, const std::map<uint32_t, uint32_t>& userOf);
    /// The surface tag of what hides a shot's record from the eye, its own surface aside
    /// (kNoSurface: nothing).
    uint32_t occluderOf(const icache::Record& at, const std::map<uint32_t, uint32_t>& userOf,
                        const IrradianceContext& context) const;
    /// Ends the shot's records made at hidden points that frame t uncovers; how many.
    size_t endUncovered(int t, const std::map<uint32_t, uint32_t>& userOf);
    /// The rays of a shot's record, traced in this frame's world from its surface.
    TraceServices recordRaysFor(const icache::Record& r, const std::map<uint32_t, uint32_t>& userOf,
                                const IrradianceContext& context) const;

    // pass_depths.cpp
    bool hiddenByEarlierPass(const Box2& box, float zmin) const;
    void seeThroughTranslucent();
    void keepCullDepth(const Bucket& b, const SampleBuffer& samples);
    /// `pixels`: a depth each (stride 1), or resolve()'s pixels (Z at 4).
    void keepVisibleDepth(const Bucket& b, const std::vector<float>& pixels, int stride,
                          const std::vector<uint8_t>* back = nullptr);

    // primitive_binding.cpp
    /// Binds a primitive's shaders and transformations and places its surfaces, from bucket
    /// `current` on (null: from the start). Nothing when it is not visible to the camera.
    void addPrimitive(const FramePrimitive& fp, uint64_t key, const Bucket* current);
    /// Shaders, lights and transformations of a primitive (primsMutex_ held).
    void bindPrimitive(PrimState& p, const FramePrimitive& fp);
    bool inDetailRange(const Attributes& a) const;

    // hit_shading.cpp
    /// The bound state of a primitive rays hit (made at its first hit).
    const PrimState* rayPrimitive(const std::shared_ptr<const PrimitiveContext>& ctx) const;
    /// The area of the whole shape of the area light a primitive belongs to (0: none).
    float lightShapeArea(const PrimState& p) const;

    // outputs.cpp
    void planOutputs();
    void writeBucket(const Bucket& b, const std::vector<float>& pixels);
    void copyBucket(const Bucket& b, const std::vector<float>& pixels);
    ImageMetadata imageMetadata(double renderSeconds) const;
    /// Before the pass that resolves the image: the displays opened, rows streamed to them.
    void beginImage();
    /// The last rows written, the files completed and renamed into place (onImage first).
    void finishImage(double renderSeconds);

    // render_stats.cpp
    void reportStats(Stats& st, double renderSeconds, Clock::time_point outputStart) const;

    FrameScene& frame_;
    Diagnostics& diag_;
    RenderSettings settings_;
    Camera camera_;
    // The session's irradiance driver, or the frame's own when the session has none.
    IrradianceDriver* ic_ = nullptr;
    std::unique_ptr<IrradianceDriver> ownIrradiance_;
    RenderPass pass_;  // the pass being run (the final pass outside render())
    PixelFilter filter_;
    SampleBuffer::DepthFilter depthFilter_ = SampleBuffer::DepthFilter::Min;
    int margin_ = 1;
    int bw_ = 16, bh_ = 16, nbx_ = 0, nby_ = 0;
    std::vector<std::unique_ptr<Bucket>> buckets_;
    std::mutex primsMutex_;  // procedurals add primitives while buckets render
    std::vector<std::unique_ptr<PrimState>> prims_;
    std::vector<std::shared_ptr<const LightShader>> lights_;
    std::vector<const LightShader*> lights_none_;  // imagers and the prepass see no lights
    std::map<const ShaderBinding*, std::shared_ptr<const Shader>> surfaces_, displacements_,
        atmospheres_;
    std::unique_ptr<ShaderLibrary> shaders_;
    std::shared_ptr<const Shader> imager_;
    Attributes imagerAttributes_;
    std::unique_ptr<TextureCache> textures_;
    std::map<const TrimLoops*, std::shared_ptr<const TrimRegion>> trims_;
    std::vector<AovSpec> aovs_;
    int aovSize_ = 0;
    std::vector<OutputPlan> outputs_;
    parallel::PerThread<std::unique_ptr<SampleBuffer>> sampleBuffers_;  // reused per thread
    std::vector<std::string> channelNames_;  // R G B A Z, then the AOVs' channels
    FrameBuffer fb_;                         // the whole image, only for settings_.onImage
    std::unique_ptr<ImageBands> bands_;      // the image pass's rows on their way to the files
    std::vector<std::unique_ptr<ImageWriter>> writers_;  // per output (null: failed)
    std::vector<std::string> writerErrors_;
    int imageRowsHeld_ = 0;  // the most image rows held at once (stats)
    std::mutex warnMutex_, progressMutex_;
    std::set<std::string> warned_;
    std::atomic<int> bucketsDone_{0};
    std::atomic<uint64_t> surfacesSplit_{0}, gridsDiced_{0}, micropolygons_{0},
        micropolygonVisits_{0}, culledBlocks_{0}, occluded_{0}, sampleTests_{0}, sampleHits_{0},
        culled_{0}, lost_{0}, expanded_{0}, eyeCulled_{0};
    std::atomic<int64_t> tessNs_{0}, shadeNs_{0}, sampleNs_{0}, filterNs_{0};
    // The trace scene, made by the first grid that asks for rays (the threads that ask while
    // it is built help build it).
    mutable parallel::OnceFlag traceOnce_;
    mutable std::unique_ptr<TraceScene> trace_;
    mutable std::mutex rayPrimsMutex_;
    mutable std::map<const PrimitiveContext*, std::unique_ptr<PrimState>> rayPrims_;
    int maxTraceDepth_ = 4;
    AreaLightTable areaLights_;
    // Photon maps the frame's shaders and hits read, by file (null: could not be read).
    struct LoadedPhotons {
        std::unique_ptr<icache::PhotonMap> map;  // null: it could not be read
        float typicalRadius = 0;
    };
    mutable std::mutex photonMutex_;
    mutable std::map<std::string, LoadedPhotons> photonMaps_;
    // Final gathering's cached estimates (§4.3.3.4), per map and the bounces its lookups take.
    mutable std::map<std::pair<std::string, int>, std::unique_ptr<icache::EstimateCache>>
        estimateCaches_;
    struct PhotonTarget {
        const icache::PhotonMap* map = nullptr;  // null: none
        icache::EstimateCache* estimates = nullptr;
    };
    /// Map `file` (read at first use) and the estimate cache of lookups that take photons of
    /// `bounces` bounces or fewer.
    PhotonTarget photonTarget(const std::string& file, int bounces) const;
    mutable std::atomic<uint64_t> photonEstimates_{0}, photonEstimatesCached_{0};
    // Option "icache" "string hitlight" ["vertex"]: hemisphere rays' hits take the light
    // baked at the trace scene's vertices, made at the first such hit.
    mutable parallel::OnceFlag vertexOnce_;
    mutable std::unique_ptr<VertexLight> vertexLight_;

    // What passes leave each other (pass_depths.cpp).
    // The visibility pass's farthest depth per pixel of the crop window (FLT_MAX: empty).
    std::vector<float> visibleDepth_;
    // Per pixel of the crop window: 1 where the visibility pass saw a surface from behind
    // (Ng . I > 0) at some sample, or cannot say. A point on a surface's far side may be
    // seen only near such a pixel.
    std::vector<uint8_t> visibleBack_;
    bool haveDepth_ = false;
    // Occlusion culling across passes: per pixel of the sampled image (the crop window and
    // the filter margin around it), the farthest depth at which its samples all see opaque
    // surfaces (infinite where one sees none). Made by one pass, read by the next: a surface
    // wholly behind it is neither diced nor shaded.
    std::vector<float> cullDepth_, nextCullDepth_;
    bool haveCullDepth_ = false;
    int cullX0_ = 0, cullY0_ = 0, cullW_ = 0, cullH_ = 0;
    // The raster bounds of the prepass's grids that are not opaque.
    std::mutex translucentMutex_;
    std::vector<Box2> translucentBounds_;
    // Whether the placed primitives were placed for a pass that dices hair, and whether a
    // pass has consumed them.
    bool placedWithHair_ = true, placementUsed_ = false;
    int passesRun_ = 0;
    Clock::time_point passesStart_;
    double prepassSeconds_ = 0, visibilitySeconds_ = 0;
};

}  // namespace reyes
