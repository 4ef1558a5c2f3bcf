// A frame of a shot's record pass (temporal caching, book chapter 6; docs/temporal.md): the
// future estimates of the frame before's records (§6.4: their own rays traced again in this
// frame's world), the shot's records valid here into the cache, then the visibility pass
// and the prepass, which make records only where none of them reaches. No image.
#include "reyes/frame_renderer.h"

namespace reyes {

void FrameRenderer::recordShotFrame(Clock::time_point start) {
    ShotCache& shot = *ic_->shot();
    const int t = frame_.frameNumber;
    placePrimitives();
    PassSchedule schedule = planPasses();
    if (!schedule.usesCache) {
        // No shader asks for the cache: the frame is in the shot with nothing to record (and
        // no trace scene to build for it).
        shot.beginFrame(t, frame_.worldKey, {});
        ic_->endRecordFrame();
        return;
    }
    const TraceScene& ts = *traceScene();
    const float open = camera_.shutterOpen();
    // Where each surface is now, and which of the trace scene's primitives it is.
    std::map<uint32_t, Mat4> surfaces;
    std::map<uint32_t, uint32_t> userOf;
    for (uint32_t user = 0; user < uint32_t(ts.primitiveCount()); ++user)
        if (const auto ctx = ts.primitive(user)) {
            surfaces[ctx->id] = ctx->objectToWorld.at(open);
            userOf[ctx->id] = user;
        }
    shot.beginFrame(t, frame_.worldKey, std::move(surfaces));
    // §6.4: tau and the extrapolated gradients of the records born in the frame before.
    auto futureStart = Clock::now();
    int before = 0;
    size_t estimated = 0;
    if (shot.previous(t, before)) {
        std::vector<size_t> born;
        for (size_t k = 0; k < shot.records().size(); ++k)
            if (shot.records()[k].time == float(before)) born.push_back(k);
        estimated = born.size();
        const IrradianceContext context = rayContext();
        icache::Cache& cache = *ic_->cache();
        parallel::forEach(size_t(0), born.size(), [&](size_t b) {
            icache::Record& r = shot.records()[born[b]];
            Mat4 motion;
            if (!shot.motion(r, t, motion)) {
                r.tau = icache::kUnboundedRatio;  // its surface is gone: it ends here
                return;
            }
            RaySource source;
            auto user = userOf.find(r.surface);
            if (user != userOf.end()) source = ts.sourceFor(ts.primitive(user->second).get());
            const TraceServices rays(ts, source, ts.rayTime(open), 0, this, maxTraceDepth_,
                                     &context);
            const icache::HemisphereSampler next = [&](const Vec3& P, const Vec3& N,
                                                       const std::vector<Vec3>& dirs,
                                                       std::vector<icache::RadianceSample>& out) {
                rays.recordRays(P, N, dirs, out, r.maxDistance, r.samples);
            };
            cache.futureEstimate(r, Vec3(motion * glm::vec4(r.P, 1.0f)),
                                 ShotCache::rotationOf(motion), next);
        });
    }
    const double futureSeconds = seconds(Clock::now() - futureStart);
    ic_->fillFromShot();
    schedule.prepass = true;  // the records are the prepass's
    passesStart_ = Clock::now();
    std::vector<RenderPass> passes = schedulePasses(schedule);
    passes.pop_back();  // not the frame itself
    for (const RenderPass& pass : passes) runPass(pass);
    ic_->endRecordFrame();
    if (Stats* st = settings_.stats) {
        const ShotFrameCounts& c = shot.frame(t)->counts;
        const std::string at = "temporal.frame." + std::to_string(t) + ".";
        st->add(at + "made", c.made);
        st->add(at + "reused", c.reused);
        st->add(at + "expired", c.expired);
        st->add(at + "replaced", c.replaced);
        st->add(at + "deleted", c.deleted);
        st->add("temporal.records_made", c.made);
        st->add("temporal.future_estimates", int64_t(estimated));
        st->add("time.temporal_future_estimate_s", futureSeconds);
        st->add("time.temporal_record_pass_s", seconds(Clock::now() - start));
        if (trace_) trace_->report(*st);
    }
}

}  // namespace reyes
