#include "reyes/renderer.h"

#include <algorithm>
#include <cfloat>
#include <cmath>

#include "reyes/frame_renderer.h"

namespace reyes {

FrameRenderer::FrameRenderer(FrameScene& frame, Diagnostics& diag, const RenderSettings& settings)
    : frame_(frame), diag_(diag), settings_(settings), camera_(frame.options, frame.worldToCamera) {
    if (settings.irradiance) {
        ic_ = settings.irradiance;
    } else {
        ownIrradiance_ = std::make_unique<IrradianceDriver>();
        ic_ = ownIrradiance_.get();
    }
}

void FrameRenderer::warnOnce(const std::string& what, const SourceLoc& loc) {
    std::lock_guard lock(warnMutex_);
    if (!warned_.insert(what).second) return;
    diag_.report(ErrorCode::Unimplement, Severity::Warning, loc, what);
}

void FrameRenderer::setup() {
    const RenderOptions& o = frame_.options;
    if (!filter_.set(o.filter, o.filterWidth[0], o.filterWidth[1])) {
        diag_.report(ErrorCode::BadToken, Severity::Error, SourceLoc{},
                     "PixelFilter: unknown filter \"" + o.filter + "\"; using gaussian 2 2");
        filter_.set("gaussian", 2, 2);
    }
    margin_ = int(std::ceil(0.5f * std::max(filter_.xwidth(), filter_.ywidth())));
    if (o.depthFilter == "max")
        depthFilter_ = SampleBuffer::DepthFilter::Max;
    else if (o.depthFilter == "average")
        depthFilter_ = SampleBuffer::DepthFilter::Average;
    else if (o.depthFilter == "midpoint")
        depthFilter_ = SampleBuffer::DepthFilter::Midpoint;
    bw_ = o.bucketSize[0];
    bh_ = o.bucketSize[1];
    int cw = camera_.cropX1 - camera_.cropX0, ch = camera_.cropY1 - camera_.cropY0;
    nbx_ = cw > 0 ? (cw + bw_ - 1) / bw_ : 0;
    nby_ = ch > 0 ? (ch + bh_ - 1) / bh_ : 0;
    makeBuckets();
    // Lights, in camera space at shutter open.
    float open = camera_.shutterOpen();
    shaders_ = std::make_unique<ShaderLibrary>(frame_.options.shaderPath, diag_);
    textures_ = std::make_unique<TextureCache>(frame_.options.texturePath);
    for (const FrameLight& l : frame_.lights) {
        lights_.push_back(shaders_->light(*l.binding, l.binding->shaderToCamera.at(open)));
        if (!l.area || !lights_.back()) continue;
        AreaLight a;
        a.binding = l.binding.get();
        for (const Param& p : l.binding->params)
            if (p.name == "samples") {
                if (!p.floats.empty())
                    a.samples = int(p.floats[0]);
                else if (!p.ints.empty())
                    a.samples = p.ints[0];
            }
        a.samples = std::clamp(a.samples, 1, 4096);
        areaLights_[lights_.back().get()] = a;
    }
    if (!frame_.options.imager.empty()) {
        ShaderBinding b;
        b.name = frame_.options.imager;
        b.params = frame_.options.imagerParams;
        b.loc = frame_.options.imagerLoc;
        imager_ = shaders_->shader(b, "imager", Mat4(1.0f));
    }
    // Option "icache" ...: the irradiance caches of this frame (book §2.2).
    ic_->beginFrame(frame_, diag_);
    // Option "trace" "int maxdepth": how many trace() calls deep hits are shaded.
    auto depth = frame_.options.values.find("trace:maxdepth");
    if (depth != frame_.options.values.end()) {
        const Param& d = depth->second;
        if (!d.ints.empty())
            maxTraceDepth_ = std::max(0, d.ints[0]);
        else if (!d.floats.empty())
            maxTraceDepth_ = std::max(0, int(d.floats[0]));
    }
    planOutputs();
}

void FrameRenderer::placePrimitives() {
    // Shaders bound, transformations to camera space, first buckets.
    for (const FramePrimitive& fp : frame_.primitives)
        addPrimitive(fp, mixKey(uint64_t(fp.context->id) << 20, 0), nullptr);
    placedWithHair_ = pass_.dicesHair;
    placementUsed_ = false;
}

void FrameRenderer::runPass(const RenderPass& pass) {
    pass_ = pass;
    // What an earlier pass consumed is placed anew, and so is what was placed with hair for a
    // pass that leaves hair out (book §3.2.4: hair makes no records).
    bool anyHair = false;
    for (const FramePrimitive& fp : frame_.primitives) anyHair |= fp.context->attrs->hair;
    if (placementUsed_ || (anyHair && placedWithHair_ != pass.dicesHair)) {
        bucketsDone_ = 0;
        prims_.clear();
        makeBuckets();
        placePrimitives();
    }
    if (pass.kind == PassKind::Final && passesRun_ > 0) {
        prepassSeconds_ = seconds(Clock::now() - passesStart_);
        ic_->prepassDone();
    }
    if (pass.leavesVisibleDepth) {
        const size_t pixels = size_t(std::max(0, camera_.cropX1 - camera_.cropX0)) *
                              size_t(std::max(0, camera_.cropY1 - camera_.cropY0));
        visibleDepth_.assign(pixels, FLT_MAX);
        visibleBack_.assign(pixels, 1);
    }
    if (pass.leavesCullDepth) nextCullDepth_.assign(size_t(cullW_) * size_t(cullH_), kInfinity);
    if (pass.resolvesImage) beginImage();
    runBuckets();
    placementUsed_ = true;
    ++passesRun_;
    if (pass.leavesVisibleDepth) haveDepth_ = true;
    if (pass.leavesCullDepth) {
        cullDepth_.swap(nextCullDepth_);
        nextCullDepth_.clear();
        haveCullDepth_ = true;
    }
    if (pass.kind == PassKind::IrradiancePrepass) seeThroughTranslucent();
    if (pass.kind == PassKind::Visibility)
        visibilitySeconds_ = seconds(Clock::now() - passesStart_);
}

// The passes: the visibility pass and the irradiance prepass when a bound surface shader asks
// for cached indirect light or occlusion, then the frame.
PassSchedule FrameRenderer::planPasses() {
    PassSchedule schedule;
    for (const auto& [binding, shader] : surfaces_)
        if (shader && (shader->calls("indirectdiffuse") || shader->calls("occlusion")))
            schedule.usesCache = true;
    const IrradiancePassOptions& po = ic_->passOptions();
    schedule.cacheEnabled = ic_->cache() != nullptr;
    schedule.prepass = po.prepass;
    schedule.cacheFilled = ic_->cacheFilled();
    schedule.visibilityPass = po.visibilityPass;
    schedule.passCulling = po.passCulling;
    schedule.midpointDepth = depthFilter_ == SampleBuffer::DepthFilter::Midpoint;
    // Cull depths cover the sampled image: the crop window and the filter margin around it.
    cullX0_ = camera_.cropX0 - margin_;
    cullY0_ = camera_.cropY0 - margin_;
    cullW_ = std::max(0, camera_.cropX1 - camera_.cropX0) + 2 * margin_;
    cullH_ = std::max(0, camera_.cropY1 - camera_.cropY0) + 2 * margin_;
    return schedule;
}

void FrameRenderer::render() {
    auto start = Clock::now();
    setup();
    if (frame_.options.hider == "photon") {
        photonPass(start, frame_.options.photonEmit, false);
        return;
    }
    // Option "photon" "emit" (3Delight): a photon pass at the start of the frame, its maps
    // kept in memory under the names the surfaces give them.
    if (auto emit = frame_.options.values.find("photon:emit");
        emit != frame_.options.values.end()) {
        const Param& p = emit->second;
        const int n = !p.ints.empty() ? p.ints[0] : !p.floats.empty() ? int(p.floats[0]) : 0;
        if (n > 0) photonPass(start, n, true);
    }
    if (ic_->recordPass()) {
        recordShotFrame(start);
        return;
    }
    if (ic_->recordingShot()) return;  // a frame without temporal caching: not in the shot
    placePrimitives();
    passesStart_ = Clock::now();
    for (const RenderPass& pass : schedulePasses(planPasses())) {
        if (settings_.recordsOnly && pass.kind == PassKind::Final) {
            // The records the prepass made, for the cache file; no image.
            if (passesRun_ > 0) ic_->prepassDone();
            saveCache();
            if (Stats* st = settings_.stats)
                reportStats(*st, seconds(Clock::now() - start), Clock::now());
            return;
        }
        runPass(pass);
    }
    double renderSeconds = seconds(Clock::now() - start);
    auto w0 = Clock::now();
    // Option "icache" "string file" [...] "string mode" ["w" | "rw"]: the records for later
    // frames and renders.
    saveCache();
    finishImage(renderSeconds);
    if (lost_ > 0)
        warnOnce(
            std::to_string(lost_.load()) +
                " grid pieces fell outside their displacement "
                "bounds in finished buckets and were lost; raise Attribute \"displacementbound\"",
            SourceLoc{});
    if (eyeCulled_ > 0)
        warnOnce(std::to_string(eyeCulled_.load()) + " pieces still crossed the eye plane after " +
                     std::to_string(frame_.options.eyeSplits) +
                     " eye splits and were left out; move "
                     "Clipping's near plane out or raise Option \"limits\" \"eyesplits\"",
                 SourceLoc{});
    if (Stats* st = settings_.stats) reportStats(*st, renderSeconds, w0);
}

namespace {
class PreparedFrameImpl final : public PreparedFrame {
  public:
    PreparedFrameImpl(FrameScene& frame, Diagnostics& diag, const RenderSettings& settings)
        : r_(frame, diag, settings) {
        r_.prepare();
        context_ = r_.rayContext();
    }
    const Camera& camera() const override { return r_.camera(); }
    const TraceScene& traceScene() const override { return *r_.traceScene(); }
    const HitShader& hitShader() const override { return r_; }
    icache::Cache* irradianceCache() const override { return r_.irradiance().cache(); }
    float smoothing() const override { return r_.irradiance().passOptions().smoothing; }
    int bounces() const override { return r_.irradiance().bounces(); }
    Vec3 background() const override { return context_.background; }
    const IrradianceContext& irradianceContext() const override { return context_; }
    void saveCache() override { r_.saveCache(); }

  private:
    FrameRenderer r_;
    IrradianceContext context_;
};
}  // namespace

std::unique_ptr<PreparedFrame> prepareFrame(FrameScene& frame, Diagnostics& diag,
                                            const RenderSettings& settings) {
    return std::make_unique<PreparedFrameImpl>(frame, diag, settings);
}

void renderFrame(FrameScene& frame, Diagnostics& diag, const RenderSettings& settings) {
    // What shaders, textures and rays find wrong while the frame renders is the frame's to say.
    RuntimeDiagnosticsScope runtime(diag);
    FrameRenderer r(frame, diag, settings);
    r.render();
}

}  // namespace reyes
