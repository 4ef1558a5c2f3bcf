// The irradiance driver: everything about a render's irradiance caches that is not the cache
// itself. It reads Option "icache", owns the first-level caches, the caches of the deeper
// bounces and of calls with settings of their own, their files, and the owner tags that keep
// what a bucket sees independent of the threads; it is the one place an IrradianceContext
// (what a grid's indirectdiffuse() and occlusion() reach) is made.
//
// A render session holds one driver for all the frames of a RIB file (RenderSettings::
// irradiance); each frame begins it anew (Option "icache" may change between frames), so frames
// stay independent: records cross frames only through cache files. Records carry the frame
// they were made in (icache::Record::time), what temporal caching (book chapter 6) builds on.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "icache/cache.h"
#include "reyes/frame.h"
#include "reyes/ray_services.h"
#include "reyes/shot_cache.h"
#include "util/diagnostics.h"
#include "util/stats.h"

namespace reyes {

class TextureCache;

/// Option "icache"'s choices about the passes and the hit light (what the renderer asks).
struct IrradiancePassOptions {
    bool prepass = true;         ///< "int prepass": fill the cache before the frame (§3.1)
    bool visibilityPass = true;  ///< "int visibilitypass": records only where seen
    bool passCulling = true;     ///< "int passculling": each pass culls what the last hid
    float smoothing = 1.5f;      ///< "float smoothing": the final pass's accuracy eased (§3.1.3)
    /// "string hitlight" ["baked"|"vertex"]: hemisphere rays' hits read light baked on the
    /// trace scene; the lattice spacing (negative: that fraction of the scene's diagonal).
    bool bakedHitLight = false;
    float hitLightSpacing = 0;
    float hitLightContrast = 0.25f;  ///< lattice cells of more contrast are shaded at the hit
};

/// Which records a bucket's grid may read, and what it is for.
struct BucketCacheView {
    int i = 0, j = 0;        ///< the bucket's column and row
    bool finalPass = false;  ///< the frame itself (else a pass that only fills the cache)
    /// The raster footprint of a camera-space step (what minpixels/maxpixels measure).
    std::function<float(const ShadeVec& cameraP)> pixelSize;
    /// Null: every point may be seen (no depth pass ran).
    std::function<bool(const ShadeVec& cameraP, bool farSide)> maybeVisible;
    bool perspective = true;  ///< the camera's projection
};

/// Thrown by beginFrame() when a frame of a shot with temporal caching on (Option "icache"
/// "float temporalaccuracy") needs the shot's record pass and no shot cache (in memory or its
/// file) holds that frame: the session runs the record pass over the shot, then the frame.
struct ShotPassNeeded : std::runtime_error {
    explicit ShotPassNeeded(const std::string& why) : std::runtime_error(why) {}
};

/// The weighting and accuracy a of the frame's first-level cache, as its Option "icache"
/// "string weighting" and "float accuracy" ask (each weighting's own default a).
struct CacheAccuracy {
    icache::Weighting weighting = icache::Weighting::Ward;
    float accuracy = 0;
};
CacheAccuracy cacheAccuracy(const RenderOptions& o);

class IrradianceDriver {
  public:
    static constexpr int kMaxBounces = 8;
    /// Paths may go deeper than caches (Russian roulette ends most of them long before).
    static constexpr int kMaxPathBounces = 64;

    /// Temporal caching (book chapter 6): the session's shot cache, and whether frames now
    /// run the shot's record pass (else they render from it). Without one, a frame's Option
    /// "icache" "temporalaccuracy" is ignored (a cache per frame).
    void setShot(ShotCache* shot, bool recordPass) {
        shot_ = shot;
        recordPass_ = recordPass;
    }
    ShotCache* shot() const { return shot_; }
    /// The shot cache file (Option "icache" "string shotfile"; `override`, the command
    /// line's, wins). Empty: the shot lives in memory only.
    void setShotFileOverride(const std::string& path) { shotFileOverride_ = path; }
    /// The cache file and its mode over each frame's Option "icache" "string file" / "mode"
    /// (empty: the frame's own): what a farm's tasks use to keep their records apart.
    void setCacheFileOverride(const std::string& path, const std::string& mode) {
        cacheFileOverride_ = path;
        cacheModeOverride_ = mode;
    }
    const std::string& shotFile() const { return shotFile_; }
    /// After a record pass in this session: a frame the shot still lacks is an error for
    /// that frame (rendered with a cache of its own), not another record pass.
    void setShotPassDone() { shotPassDone_ = true; }

    /// Reads `frame`'s Option "icache", makes its caches empty (or from their file) and
    /// forgets the previous frame's. Problems with the file are reported to `diag`. With a
    /// shot and temporal caching on: in the record pass, the cache starts empty at the
    /// frame's time; otherwise it holds the shot's records valid in the frame.
    void beginFrame(const FrameScene& frame, Diagnostics& diag);
    /// Whether this frame uses the shot (temporal caching on, a shot given).
    bool temporal() const { return temporal_; }
    bool recordPass() const { return temporal_ && recordPass_; }
    /// The session runs a record pass (this frame takes part only with temporal caching on).
    bool recordingShot() const { return shot_ && recordPass_; }
    /// Whether the cache came filled from the shot (the frame needs no prepass).
    bool cacheFilled() const { return temporal_ && !recordPass_; }
    /// Record pass: the shot's records valid in the frame into the cache (after the future
    /// estimates of the frame before's records), then, after the prepass, the frame's own
    /// records into the shot.
    void fillFromShot();
    void endRecordFrame();
    /// Writes the caches to Option "icache" "file" when its mode says "w".
    void save(Diagnostics& diag) const;
    /// The records the frame's prepass left: from here on the final pass reads them smoothed.
    void prepassDone();

    const IrradiancePassOptions& passOptions() const { return passes_; }
    icache::Cache* cache() const { return irradiance_.get(); }  ///< null with "cache" 0
    icache::Cache* occlusionCache() const { return occlusion_.get(); }
    int bounces() const { return bounces_; }
    /// Option "icache" "string secondary" ["pathtrace"]: the bounces below the first by paths
    /// (book §4.3.1) instead of the deeper levels' caches ("cache", the default).
    bool secondaryPathTrace() const { return pathTrace_; }
    ShadeVec background() const { return background_; }
    /// The cache of bounce `level` (1: the second; §4.3.2), made at first use.
    icache::Cache* bounceCache(int level) const;
    /// The cache of a call whose own settings (`maxerror`, overrides, what escaping rays
    /// bring) differ from the frame's; the frame's own cache when they do not.
    icache::Cache* callCache(bool occlusion, float maxerror, const CacheOverrides& o,
                             const ShadeVec& background, const std::string& environment) const;

    /// For rays that are not a bucket's: the whole cache visible.
    IrradianceContext rayContext(TextureCache* textures) const;
    /// For the grids of one bucket in one pass.
    IrradianceContext bucketContext(const BucketCacheView& view, TextureCache* textures) const;
    /// For the hits of bounce `level`'s hemisphere rays, below the last bounce: the next
    /// level's cache (§4.3.2), with what `context` (the level above's, or null) says otherwise.
    IrradianceContext nextBounce(const IrradianceContext* context, int level) const;
    /// For trace() hits: the finished prepass's records only, never a new one.
    IrradianceContext hitContext(bool prepassFinished, TextureCache* textures) const;

    /// Counters and times under "irradiance." and "occlusion." (nothing with "cache" 0).
    void report(Stats& st) const;

  private:
    void beginShotFrame(const FrameScene& frame, Diagnostics& diag);
    // A call cache's settings: what tells two apart, and names its file.
    struct CallCacheKey {
        bool occlusion;
        float accuracy;
        int weighting;
        float minPixels, maxPixels;
        float background[3];
        std::string environment, space;
        auto tied() const {
            return std::tie(occlusion, accuracy, weighting, minPixels, maxPixels, background[0],
                            background[1], background[2], environment, space);
        }
        bool operator<(const CallCacheKey& o) const { return tied() < o.tied(); }
        /// What its file must have been written for: the same world, or for records in a
        /// space of their own, the same world placed anywhere.
        uint64_t sceneKey(const FrameScene& frame) const {
            return space.empty() ? frame.worldKey : frame.shapeKey;
        }
        /// Its cache file: the frame's name and a hash of the settings.
        std::string file(const std::string& frameFile) const;
    };
    std::function<icache::Cache*(bool, float, const CacheOverrides&, const ShadeVec&,
                                 const std::string&)>
    callCacheFunction() const;

    const FrameScene* frame_ = nullptr;
    ShotCache* shot_ = nullptr;
    bool recordPass_ = false, temporal_ = false, shotPassDone_ = false;
    std::string shotFile_, shotFileOverride_;
    IrradiancePassOptions passes_;
    icache::Settings settings_;
    std::unique_ptr<icache::Cache> irradiance_, occlusion_;
    int bounces_ = 1;
    bool pathTrace_ = false;
    // [0] unused: the first level is irradiance_.
    mutable std::vector<std::unique_ptr<icache::Cache>> bounceCaches_;
    mutable std::mutex bounceMutex_;
    ShadeVec background_{0.0f};
    std::string file_;
    bool write_ = false, read_ = false;
    size_t prepassRecords_ = 0, loadedRecords_ = 0;
    mutable std::mutex callCachesMutex_;
    mutable std::map<CallCacheKey, std::unique_ptr<icache::Cache>> callCaches_;
    mutable size_t loadedCallRecords_ = 0;  // (callCachesMutex_)
    mutable Diagnostics* diag_ = nullptr;
    mutable std::atomic<uint64_t> recordsCreated_{0}, recordsInterpolated_{0};
    mutable RecordTimes recordTimes_;  // first-level records, every pass
    // Records at hair roots no record of the frame's cache reaches (final pass only).
    mutable std::unique_ptr<icache::Cache> hairCache_;
    std::string cacheFileOverride_, cacheModeOverride_;
    mutable std::mutex hairMutex_;
};

}  // namespace reyes
