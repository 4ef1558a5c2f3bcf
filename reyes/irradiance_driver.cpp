#include "reyes/irradiance_driver.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "reyes/image.h"
#include "reyes/renderer.h"
#include "util/hash.h"

namespace reyes {

namespace {

// Option "icache" "NAME" as a number (float or int), or `fallback`.
float optionNumber(const RenderOptions& o, const char* name, float fallback) {
    auto it = o.values.find(std::string("icache:") + name);
    if (it == o.values.end()) return fallback;
    if (!it->second.floats.empty()) return it->second.floats[0];
    if (!it->second.ints.empty()) return float(it->second.ints[0]);
    return fallback;
}

// Option "icache" "string NAME": true and its value when it is set.
bool optionString(const RenderOptions& o, const char* name, std::string& value) {
    auto it = o.values.find(std::string("icache:") + name);
    if (it == o.values.end() || it->second.strings.empty()) return false;
    value = it->second.strings[0];
    return true;
}

std::string optionString(const RenderOptions& o, const char* name) {
    std::string value;
    optionString(o, name, value);
    return value;
}

}  // namespace

CacheAccuracy cacheAccuracy(const RenderOptions& o) {
    CacheAccuracy out;
    if (optionString(o, "weighting") == "tabellion") {
        out.weighting = icache::Weighting::Tabellion;
        out.accuracy = 1.5f;
    } else {
        out.accuracy = icache::Settings{}.accuracy;
    }
    out.accuracy = std::max(1e-3f, optionNumber(o, "accuracy", out.accuracy));
    return out;
}

std::string IrradianceDriver::CallCacheKey::file(const std::string& frameFile) const {
    char text[512];
    std::snprintf(text, sizeof text, "%d %.9g %d %.9g %.9g %.9g %.9g %.9g ", occlusion ? 1 : 0,
                  double(accuracy), weighting, double(minPixels), double(maxPixels),
                  double(background[0]), double(background[1]), double(background[2]));
    uint64_t h = kKeyBasis;
    for (const std::string& part : {std::string(text), environment, std::string("|"), space})
        h = fnv1a(part, h);
    char suffix[32];
    std::snprintf(suffix, sizeof suffix, ".%016llx", static_cast<unsigned long long>(h));
    return frameFile + suffix;
}

// Option "icache" ...: the irradiance cache's settings (book §2.2).
void IrradianceDriver::beginFrame(const FrameScene& frame, Diagnostics& diag) {
    frame_ = &frame;
    diag_ = &diag;
    const RenderOptions& o = frame.options;
    passes_ = IrradiancePassOptions{};
    irradiance_.reset();
    occlusion_.reset();
    hairCache_.reset();
    bounceCaches_.clear();
    callCaches_.clear();
    background_ = ShadeVec(0.0f);
    file_.clear();
    write_ = read_ = false;
    prepassRecords_ = loadedRecords_ = loadedCallRecords_ = 0;
    recordsCreated_ = 0;
    recordsInterpolated_ = 0;
    recordTimes_.totalNs = 0;
    recordTimes_.raysNs = 0;
    recordTimes_.hitLightNs = 0;

    icache::Settings ic;
    const CacheAccuracy asked = cacheAccuracy(o);
    ic.weighting = asked.weighting;
    ic.minimumDistance = asked.weighting == icache::Weighting::Tabellion;
    ic.accuracy = asked.accuracy;
    // "baked" (the default): on a lattice over each triangle, "float hitlightspacing" apart
    // (world units; by default 1/128 of the scene's size: on Sibenik as accurate as 1/256,
    // and 1.5 s faster at 1000x1000), hits in cells a shadow's edge crosses shaded; "vertex":
    // at the vertices alone; "shaded": every hit shaded.
    std::string hitMode = optionString(o, "hitlight");
    if (hitMode.empty()) hitMode = "baked";
    passes_.bakedHitLight = hitMode == "vertex" || hitMode == "baked";
    // (VertexLight reads a negative spacing as that fraction of the scene's diagonal.)
    const float spacing = optionNumber(o, "hitlightspacing", 0);
    passes_.hitLightSpacing = hitMode != "baked" ? 0.0f : spacing > 0 ? spacing : -1.0f / 128.0f;
    // "float hitlightcontrast" [0.25]: a hit whose lattice cell's corners differ by more than
    // this fraction of the brightest (a shadow's edge) is shaded; 1: every hit interpolated
    // (as "vertex" does: the vertices' light alone, what the preview's planes draw).
    passes_.hitLightContrast =
        hitMode != "baked" ? 1.0f
                           : std::clamp(optionNumber(o, "hitlightcontrast", 0.25f), 0.0f, 1.0f);
    if (!passes_.bakedHitLight && hitMode != "shaded")
        diag.report(ErrorCode::BadToken, Severity::Warning, SourceLoc{},
                    "Option \"icache\" \"string hitlight\": unknown \"" + hitMode +
                        "\" (shaded, baked or vertex); shading each hit");
    // Option "icache" "string distance" ["harmonic" | "minimum"]: R_i by eq. 2.13 or 2.14.
    std::string distance;
    if (optionString(o, "distance", distance)) ic.minimumDistance = distance == "minimum";
    ic.minPixels = std::max(0.0f, optionNumber(o, "minpixels", ic.minPixels));
    ic.maxPixels = std::max(ic.minPixels, optionNumber(o, "maxpixels", ic.maxPixels));
    // Option "icache" "float supersample" [0.125]: the most of a hemisphere's cells given
    // three more rays where their light differs from a neighbour's (0: none).
    ic.superSampling.fraction =
        std::clamp(optionNumber(o, "supersample", ic.superSampling.fraction), 0.0f, 1.0f);
    ic.useGradients = optionNumber(o, "gradients", 1) != 0;
    ic.neighbourClamping = optionNumber(o, "neighbourclamping", 1) != 0;
    ic.gradientSpacingLimit = optionNumber(o, "gradientlimit", 1) != 0;
    // Option "icache" "float gradientspacing" [3]: R_i up to that many times the split
    // sphere's distance where E / |grad E| allows (off below 1).
    ic.gradientSpacing = std::max(0.0f, optionNumber(o, "gradientspacing", 3));
    passes_.prepass = optionNumber(o, "prepass", 1) != 0;
    passes_.visibilityPass = optionNumber(o, "visibilitypass", 1) != 0;
    passes_.passCulling = optionNumber(o, "passculling", 1) != 0;
    passes_.smoothing = std::max(1.0f, optionNumber(o, "smoothing", 1.5f));
    ic.maxSmoothing = std::max(ic.maxSmoothing, passes_.smoothing);
    if (optionNumber(o, "cache", 1) != 0) {
        irradiance_ = std::make_unique<icache::Cache>(ic);
        occlusion_ = std::make_unique<icache::Cache>(ic);
    }
    settings_ = ic;
    const std::string secondary = optionString(o, "secondary");
    pathTrace_ = secondary == "pathtrace";
    if (!secondary.empty() && !pathTrace_ && secondary != "cache")
        diag.report(ErrorCode::BadToken, Severity::Warning, SourceLoc{},
                    "Option \"icache\" \"string secondary\": unknown \"" + secondary +
                        "\" (cache or pathtrace); using cache");
    bounces_ = std::clamp(int(optionNumber(o, "bounces", 1)), 1,
                          pathTrace_ ? kMaxPathBounces : kMaxBounces);
    // Levels past the Option's are made when a call's own "bounces" first reaches them.
    bounceCaches_.resize(size_t(kMaxBounces));
    for (int level = 1; level < bounces_ && irradiance_ && !pathTrace_; ++level) bounceCache(level);
    // Option "icache" "string file" ["shot.#4f.icache"] "string mode" ["r"|"w"|"rw"]: read the
    // records at the start of the frame, write them at its end. A file that cannot be read is
    // reported and ignored: the render computes what it needs.
    std::string file, mode = "w";
    optionString(o, "mode", mode);
    bool named = optionString(o, "file", file);
    if (!cacheFileOverride_.empty()) file = cacheFileOverride_, named = true;
    if (!cacheModeOverride_.empty()) mode = cacheModeOverride_;
    if (named && irradiance_) {
        file_ = substituteFrame(file, frame.frameNumber);
        write_ = mode.find('w') != std::string::npos;
        read_ = mode.find('r') != std::string::npos;
        if (read_ && std::filesystem::exists(file_)) {
            std::string why;
            if (!irradiance_->load(file_, &why, frame.worldKey)) {
                diag.report(ErrorCode::System, Severity::Warning, SourceLoc{},
                            "icache: " + why + "; computing the cache anew");
                irradiance_ = std::make_unique<icache::Cache>(ic);
            } else {
                loadedRecords_ = irradiance_->size();
            }
        }
    }
    auto bg = o.values.find("icache:background");
    if (bg != o.values.end() && bg->second.floats.size() >= 3)
        background_ = Vec3(bg->second.floats[0], bg->second.floats[1], bg->second.floats[2]);
    beginShotFrame(frame, diag);
}

// Option "icache" "float temporalaccuracy" (a^t, eq. 6.4; 0: off), "int maxlifespan" (eq.
// 6.5), "string temporalgradients" (§6.3), "string shotfile".
void IrradianceDriver::beginShotFrame(const FrameScene& frame, Diagnostics& diag) {
    const RenderOptions& o = frame.options;
    icache::TemporalSettings t;
    t.accuracy = std::max(0.0f, optionNumber(o, "temporalaccuracy", 0));
    t.maxLifespan = std::max(1, int(optionNumber(o, "maxlifespan", float(t.maxLifespan))));
    const std::string gradients = optionString(o, "temporalgradients");
    if (gradients == "extrapolated")
        t.gradients = icache::TemporalGradients::Extrapolated;
    else if (gradients == "none")
        t.gradients = icache::TemporalGradients::None;
    else if (!gradients.empty() && gradients != "interpolated")
        diag.report(ErrorCode::BadToken, Severity::Warning, SourceLoc{},
                    "Option \"icache\" \"string temporalgradients\": unknown \"" + gradients +
                        "\" (interpolated, extrapolated or none); using interpolated");
    temporal_ = t.enabled() && shot_ && irradiance_;
    shotFile_ = shotFileOverride_.empty() ? optionString(o, "shotfile") : shotFileOverride_;
    if (!temporal_) return;
    // Only the first level's cache lives across frames: the deeper bounces', the occlusion
    // cache and calls' own caches stay the frame's.
    icache::Settings shot = settings_;
    shot.temporal = t;
    irradiance_ = std::make_unique<icache::Cache>(shot);
    irradiance_->setFrame(float(frame.frameNumber));
    loadedRecords_ = 0;
    if (recordPass_) {
        if (shot_->empty()) shot_->settings = t;
        return;
    }
    const int n = frame.frameNumber;
    auto holds = [&](const ShotCache& s) {
        const ShotCache::Frame* f = s.frame(n);
        return f && f->worldKey == frame.worldKey;
    };
    if (!holds(*shot_) && !shotFile_.empty() && std::filesystem::exists(shotFile_)) {
        std::string why;
        ShotCache fromFile;
        if (!fromFile.load(shotFile_, &why))
            diag.report(ErrorCode::System, Severity::Warning, SourceLoc{}, "icache: " + why);
        else if (!fromFile.frame(n))
            diag.report(
                ErrorCode::System, Severity::Warning, SourceLoc{},
                "icache: the shot cache " + shotFile_ + " does not hold frame " +
                    std::to_string(n) +
                    (fromFile.frames().empty()
                         ? std::string()
                         : " (it holds frames " + std::to_string(fromFile.frames().begin()->first) +
                               "-" + std::to_string(fromFile.frames().rbegin()->first) + ")") +
                    "; the shot is recorded again");
        else if (!holds(fromFile))
            diag.report(ErrorCode::System, Severity::Warning, SourceLoc{},
                        "icache: the shot cache " + shotFile_ +
                            " was made for another world at frame " + std::to_string(n) +
                            "; the shot is recorded again");
        else
            *shot_ = std::move(fromFile);
    }
    if (!holds(*shot_)) {
        if (!shotPassDone_)
            throw ShotPassNeeded("frame " + std::to_string(n) + " needs the shot's record pass");
        diag.report(ErrorCode::System, Severity::Error, SourceLoc{},
                    "icache: the shot's record pass made nothing for frame " + std::to_string(n) +
                        "; it gets a cache of its own");
        temporal_ = false;
        irradiance_ = std::make_unique<icache::Cache>(settings_);
        return;
    }
    shot.temporal = shot_->settings;
    irradiance_ = std::make_unique<icache::Cache>(shot);
    irradiance_->setFrame(float(n));
    // Visible to every tile of every pass (owner 0), clamped by none.
    loadedRecords_ = shot_->fill(*irradiance_, n, 0);
    prepassRecords_ = loadedRecords_;
}

void IrradianceDriver::fillFromShot() {
    if (!recordPass()) return;
    loadedRecords_ = shot_->fill(*irradiance_, frame_->frameNumber, 0);
}

void IrradianceDriver::endRecordFrame() {
    if (!recordPass()) return;
    shot_->endFrame(frame_->frameNumber, *irradiance_, passes_.smoothing);
}

void IrradianceDriver::save(Diagnostics& diag) const {
    if (!irradiance_ || !write_ || file_.empty()) return;
    std::string why;
    if (!irradiance_->save(file_, &why, frame_->worldKey))
        diag.report(ErrorCode::System, Severity::Error, SourceLoc{}, "icache: " + why);
    // Calls with settings of their own: a file each beside it.
    std::lock_guard lock(callCachesMutex_);
    for (const auto& [key, cache] : callCaches_)
        if (!cache->save(key.file(file_), &why, key.sceneKey(*frame_)))
            diag.report(ErrorCode::System, Severity::Error, SourceLoc{}, "icache: " + why);
}

void IrradianceDriver::prepassDone() {
    prepassRecords_ = irradiance_ ? irradiance_->size() : 0;
}

// The accuracy eased by sqrt 2 per level (§4.3.2).
icache::Cache* IrradianceDriver::bounceCache(int level) const {
    if (!irradiance_ || level < 1 || level >= kMaxBounces) return nullptr;
    std::lock_guard lock(bounceMutex_);
    auto& slot = bounceCaches_[size_t(level)];
    if (!slot) {
        icache::Settings deeper = settings_;
        const float ease = std::pow(std::sqrt(2.0f), float(level));
        deeper.accuracy = deeper.weighting == icache::Weighting::Ward ? deeper.accuracy * ease
                                                                      : deeper.accuracy / ease;
        slot = std::make_unique<icache::Cache>(deeper);
    }
    return slot.get();
}

icache::Cache* IrradianceDriver::callCache(bool occlusion, float maxerror, const CacheOverrides& o,
                                           const ShadeVec& background,
                                           const std::string& environment) const {
    icache::Cache* frameCache = occlusion ? occlusion_.get() : irradiance_.get();
    if (!frameCache) return nullptr;
    // The call's settings over the frame's: "weight" picks the weighting (Tabellion's kappa
    // 1.5 where Ward's a is 0.25, inversely proportional to it); "maxerror" the accuracy;
    // "minpixeldist"/"maxpixeldist" the spacing limits.
    icache::Settings s = settings_;
    const icache::Weighting w = o.weighting == 0   ? icache::Weighting::Ward
                                : o.weighting == 1 ? icache::Weighting::Tabellion
                                                   : s.weighting;
    if (w != s.weighting) {
        s.accuracy = 1.5f * 0.25f / s.accuracy;  // a <-> kappa
        s.minimumDistance = w == icache::Weighting::Tabellion;
        s.weighting = w;
    }
    if (maxerror > 0)
        s.accuracy = w == icache::Weighting::Ward ? maxerror : 1.5f * 0.25f / maxerror;
    if (o.minPixels >= 0) s.minPixels = o.minPixels;
    if (o.maxPixels >= 0)
        s.maxPixels = std::max(o.minPixels >= 0 ? o.minPixels : s.minPixels, o.maxPixels);
    const ShadeVec frameBackground = occlusion ? ShadeVec(0.0f) : background_;
    if (s.weighting == settings_.weighting && s.accuracy == settings_.accuracy &&
        s.minPixels == settings_.minPixels && s.maxPixels == settings_.maxPixels &&
        background == frameBackground && environment.empty() && o.coordsystem.empty())
        return frameCache;
    CallCacheKey key{occlusion,   s.accuracy,   int(s.weighting),
                     s.minPixels, s.maxPixels,  {background.x, background.y, background.z},
                     environment, o.coordsystem};
    std::lock_guard lock(callCachesMutex_);
    auto& slot = callCaches_[key];
    if (!slot) {
        slot = std::make_unique<icache::Cache>(s);
        // With a cache file, its records come from a file of their own (before any bucket can
        // add to it: what every bucket sees does not depend on which asked first).
        if (read_ && !file_.empty()) {
            const std::string file = key.file(file_);
            std::string why;
            if (std::filesystem::exists(file) && !slot->load(file, &why, key.sceneKey(*frame_))) {
                diag_->report(ErrorCode::System, Severity::Warning, SourceLoc{},
                              "icache: " + why + "; computing the cache anew");
                slot = std::make_unique<icache::Cache>(s);
            }
            loadedCallRecords_ += slot->size();
        }
    }
    return slot.get();
}

std::function<icache::Cache*(bool, float, const CacheOverrides&, const ShadeVec&,
                             const std::string&)>
IrradianceDriver::callCacheFunction() const {
    return [this](bool occlusion, float maxerror, const CacheOverrides& o,
                  const ShadeVec& background, const std::string& environment) {
        return callCache(occlusion, maxerror, o, background, environment);
    };
}

IrradianceContext IrradianceDriver::rayContext(TextureCache* textures) const {
    IrradianceContext ic;
    ic.cache = irradiance_.get();
    ic.occlusion = occlusion_.get();
    ic.background = background_;
    ic.textures = textures;
    ic.frameTime = frame_ ? float(frame_->frameNumber) : 0.0f;
    return ic;
}

IrradianceContext IrradianceDriver::bucketContext(const BucketCacheView& view,
                                                  TextureCache* textures) const {
    IrradianceContext ic;
    ic.cache = irradiance_.get();
    ic.occlusion = occlusion_.get();
    ic.cacheFor = callCacheFunction();
    ic.textures = textures;
    // A bucket starts when the buckets above and to its left are done, so the records of
    // every bucket (i', j') with i' <= i and j' <= j are in the cache before it starts, and no
    // others are certain to be: it sees exactly those (and its own), whatever the threads.
    // Tags: bit 31 the pass, bits 16-30 the bucket row, 0-15 its column. The final pass sees
    // the whole prepass too (it is done before the frame starts).
    const uint32_t i = uint32_t(view.i) & 0xffffu, j = uint32_t(view.j) & 0x7fffu;
    const uint32_t pass = view.finalPass ? 1u : 0u;
    ic.owner = (pass << 31) | (j << 16) | i;
    ic.visible = [i, j, pass](const icache::Record& r) {
        const uint32_t rp = r.owner >> 31, ri = r.owner & 0xffffu, rj = (r.owner >> 16) & 0x7fffu;
        return rp < pass || (ri <= i && rj <= j);
    };
    // Smoothing (§3.1.3): the frame reads the prepass's records with the accuracy eased.
    ic.smoothing = view.finalPass && prepassRecords_ > 0 ? passes_.smoothing : 1.0f;
    ic.pixelSize = view.pixelSize;
    ic.finalPass = view.finalPass;
    ic.bakesHitLight = !view.finalPass || prepassRecords_ == 0;
    ic.maybeVisible = view.maybeVisible;
    ic.background = background_;
    ic.created = &recordsCreated_;
    ic.interpolated = &recordsInterpolated_;
    ic.times = &recordTimes_;
    ic.frameTime = frame_ ? float(frame_->frameNumber) : 0.0f;
    ic.earlierAsMade = recordPass() && !view.finalPass;
    ic.looseFirst = cacheFilled();
    ic.perspective = view.perspective;
    if (view.finalPass && irradiance_) {
        std::lock_guard lock(hairMutex_);
        if (!hairCache_) hairCache_ = std::make_unique<icache::Cache>(settings_);
        ic.hairCache = hairCache_.get();
    }
    return ic;
}

IrradianceContext IrradianceDriver::nextBounce(const IrradianceContext* context, int level) const {
    IrradianceContext next = context ? *context : IrradianceContext{};
    next.level = level + 1;
    next.cache = bounceCache(level);
    next.cacheFor = nullptr;  // deeper levels: the frame's caches per level
    next.smoothing = 1;
    next.created = next.interpolated = nullptr;
    next.times = nullptr;  // inside the hit light of the level above
    // What the camera sees says nothing of where rays land, and these results count (they are
    // the light of this level's records) in either pass.
    next.maybeVisible = nullptr;
    next.finalPass = true;
    return next;
}

IrradianceContext IrradianceDriver::hitContext(bool prepassFinished, TextureCache* textures) const {
    IrradianceContext ic;
    ic.cache = irradiance_.get();
    ic.occlusion = occlusion_.get();
    ic.cacheFor = callCacheFunction();
    ic.textures = textures;
    // (During the prepass the cache is still filling: hits then sample for themselves.)
    ic.visible = [prepassFinished](const icache::Record& r) {
        return prepassFinished && (r.owner >> 31) == 0;
    };
    ic.mayCreate = false;
    ic.smoothing = passes_.smoothing;
    ic.background = background_;
    ic.frameTime = frame_ ? float(frame_->frameNumber) : 0.0f;
    return ic;
}

void IrradianceDriver::report(Stats& st) const {
    if (!irradiance_) return;
    st.add("irradiance.records", int64_t(irradiance_->size()));
    {
        std::lock_guard lock(callCachesMutex_);
        int64_t callRecords = 0;
        for (const auto& [key, cache] : callCaches_) callRecords += int64_t(cache->size());
        st.add("irradiance.call_caches", int64_t(callCaches_.size()));
        st.add("irradiance.call_records", callRecords);
        st.add("irradiance.loaded_call_records", int64_t(loadedCallRecords_));
    }
    st.add("irradiance.records_made", int64_t(recordsCreated_.load()));
    // Made at hair roots no record reached, read by hair alone.
    st.add("irradiance.hair_records", int64_t(hairCache_ ? hairCache_->size() : 0));
    st.add("irradiance.interpolated", int64_t(recordsInterpolated_.load()));
    st.add("irradiance.prepass_records", int64_t(prepassRecords_));
    st.add("irradiance.loaded_records", int64_t(loadedRecords_));
    st.add("occlusion.records", int64_t(occlusion_ ? occlusion_->size() : 0));
    // Making records, summed over threads: all of it, and of that the hemisphere rays and the
    // light at their hits (the rest is the cache's own work).
    st.add("time.irradiance_records_thread_s", double(recordTimes_.totalNs.load()) * 1e-9);
    st.add("time.irradiance_record_rays_thread_s", double(recordTimes_.raysNs.load()) * 1e-9);
    st.add("time.irradiance_record_hitlight_thread_s",
           double(recordTimes_.hitLightNs.load()) * 1e-9);
}

}  // namespace reyes
