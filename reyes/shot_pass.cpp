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
            const TraceServices rays = recordRaysFor(r, userOf, context);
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
    const size_t uncovered = endUncovered(t, userOf);
    ic_->fillFromShot();
    schedule.prepass = true;  // the records are the prepass's
    passesStart_ = Clock::now();
    std::vector<RenderPass> passes = schedulePasses(schedule);
    passes.pop_back();  // not the frame itself
    size_t replaced = 0;
    const bool hasBefore = shot.previous(t, before);
    for (const RenderPass& pass : passes) {
        // The expiring records' replacements go in before the prepass looks for gaps (after
        // the visibility pass, which tells which of them can be seen).
        if (pass.kind == PassKind::IrradiancePrepass && hasBefore)
            replaced = replaceExpired(t, before, userOf);
        runPass(pass);
    }
    const size_t firstNew = shot.records().size();
    ic_->endRecordFrame();
    // Which of the new records' points another surface hides (the depth test let them
    // through along its silhouette): what they saw is not what a point shows once it is
    // uncovered, which tau, measured while the point stays hidden, cannot tell.
    {
        const IrradianceContext context = rayContext();
        for (size_t k = firstNew; k < shot.records().size(); ++k) {
            const uint32_t occluder = occluderOf(shot.records()[k], userOf, context);
            if (occluder != icache::Record::kNoSurface) shot.hidden()[k] = occluder;
        }
    }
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
        st->add("temporal.replacements_in_place", int64_t(replaced));
        st->add("temporal.uncovered", int64_t(uncovered));
        st->add("time.temporal_future_estimate_s", futureSeconds);
        st->add("time.temporal_record_pass_s", seconds(Clock::now() - start));
        if (trace_) trace_->report(*st);
    }
}

uint32_t FrameRenderer::occluderOf(const icache::Record& at,
                                   const std::map<uint32_t, uint32_t>& userOf,
                                   const IrradianceContext& context) const {
    const ShadeVec Pc = ShadeVec(traceScene()->worldToCamera() * glm::vec4(at.P, 1.0f));
    const uint32_t user =
        recordRaysFor(at, userOf, context).occluderToEye(at.P, at.N, eyeVectorAt(Pc));
    if (user == raytrace::kNone) return icache::Record::kNoSurface;
    const auto prim = traceScene()->primitive(user);
    // Its own surface does not count: a displaced one bulges over the undisplaced point a
    // record sits at, and what hides a point of an object from itself moves with it.
    return prim && prim->id != at.surface ? prim->id : icache::Record::kNoSurface;
}

// Records made at hidden points end where they are uncovered: where their occluder has
// moved since their birth, or where nothing hides their place any more.
size_t FrameRenderer::endUncovered(int t, const std::map<uint32_t, uint32_t>& userOf) {
    ShotCache& shot = *ic_->shot();
    const IrradianceContext context = rayContext();
    size_t ended = 0;
    for (auto it = shot.hidden().begin(); it != shot.hidden().end();) {
        const icache::Record& r = shot.records()[it->first];
        Mat4 m;
        if (!icache::temporallyValid(r, float(t), shot.settings) || !shot.motion(r, t, m)) {
            it = shot.hidden().erase(it);  // over anyway
            continue;
        }
        if (shot.surfaceMoved(it->second, int(r.time), t) ||
            occluderOf(ShotCache::carried(r, m), userOf, context) == icache::Record::kNoSurface) {
            shot.endAt(it->first, t);
            ++ended;
            it = shot.hidden().erase(it);
            continue;
        }
        ++it;
    }
    return ended;
}

TraceServices FrameRenderer::recordRaysFor(const icache::Record& r,
                                           const std::map<uint32_t, uint32_t>& userOf,
                                           const IrradianceContext& context) const {
    const TraceScene& ts = *traceScene();
    RaySource source;
    auto user = userOf.find(r.surface);
    if (user != userOf.end()) source = ts.sourceFor(ts.primitive(user->second).get());
    return TraceServices(ts, source, ts.rayTime(camera_.shutterOpen()), 0, this, maxTraceDepth_,
                         &context);
}

// Book §6.5: "a new record l is computed at location p_l = p_i" for each record that
// expires here and can still be seen (the others are deleted by endFrame). Made where the
// expiring record was, from its own seed, so a record whose surroundings did not change is
// made again the same (no step where it is replaced), and before the prepass, which then
// finds those places covered.
size_t FrameRenderer::replaceExpired(int t, int before,
                                     const std::map<uint32_t, uint32_t>& userOf) {
    ShotCache& shot = *ic_->shot();
    icache::Cache& cache = *ic_->cache();
    const icache::TemporalSettings& ts = shot.settings;
    const Mat4& toCamera = traceScene()->worldToCamera();
    const glm::mat3 normalToCamera = glm::transpose(glm::inverse(glm::mat3(toCamera)));
    struct Expiring {
        const icache::Record* r;
        icache::Record at;  // carried to this frame
    };
    std::vector<Expiring> expiring;
    for (const icache::Record& r : shot.records()) {
        if (icache::temporallyValid(r, float(t), ts) ||
            !icache::temporallyValid(r, float(before), ts))
            continue;
        Mat4 m;
        if (!shot.motion(r, t, m)) continue;  // its surface is gone
        const icache::Record at = ShotCache::carried(r, m);
        const ShadeVec Pc = ShadeVec(toCamera * glm::vec4(at.P, 1.0f));
        const ShadeVec Nc = ShadeVec(normalToCamera * at.N);
        if (haveDepth_ && !maybeVisible(Pc, glm::dot(Nc, eyeVectorAt(Pc)) > 0)) continue;
        expiring.push_back({&r, at});
    }
    std::vector<icache::Record> made(expiring.size());
    const IrradianceContext context = rayContext();
    parallel::forEach(size_t(0), expiring.size(), [&](size_t k) {
        const Expiring& e = expiring[k];
        const TraceServices rays = recordRaysFor(*e.r, userOf, context);
        const icache::HemisphereSampler sampler = [&](const Vec3& P, const Vec3& N,
                                                      const std::vector<Vec3>& dirs,
                                                      std::vector<icache::RadianceSample>& out) {
            rays.recordRays(P, N, dirs, out, e.r->maxDistance, e.r->samples);
        };
        const ShadeVec Pc = ShadeVec(toCamera * glm::vec4(e.at.P, 1.0f));
        icache::Record rec =
            cache.make(e.at.P, e.at.N, pixelSizeAt(Pc), sampler, e.r->seed, float(t), e.r->samples);
        rec.maxDistance = e.r->maxDistance;
        rec.surface = e.r->surface;
        rec.owner = kInPlaceOwner;
        made[k] = rec;
    });
    // In the records' order, whatever the threads. One that measured what its predecessor
    // did (nothing changed around it) is its predecessor, as clamped by its neighbours then:
    // clamped again here, in another order among other records, it would differ.
    std::vector<uint8_t> same(made.size());
    for (size_t k = 0; k < made.size(); ++k) {
        const icache::Record &rec = made[k], &was = expiring[k].at;
        bool s = rec.E == was.E && rec.Rmade == was.Rmade;
        for (int c = 0; c < 3; ++c)
            s = s && rec.rotationGradient[c] == was.rotationGradient[c] &&
                rec.translationGradient[c] == was.translationGradient[c];
        same[k] = s;
    }
    // The unchanged first, then the others by their reach as made, widest first; one of
    // those whose place the records in the cache reach at half their validity radius (the
    // accuracy halved) is left out. Where an object moved away, records made close to it
    // (small R) are made again with the larger R they have now, and reach their neighbours'
    // places: the trail thins out. Replaced one for one, a moving cube's trail on the floor
    // kept the spacing of contact (floor records 229 at frame 1, 849 at frame 100). Left out
    // wherever the prepass's test would find them covered (the whole radius), the cache came
    // out too sparse: the cube in a box's flicker 0.53 of a cache per frame's, against 0.47.
    std::vector<size_t> order(made.size());
    for (size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        if (same[a] != same[b]) return same[a] > same[b];
        return made[a].Rmade > made[b].Rmade;
    });
    const auto never = [](const icache::Record&) { return false; };
    size_t kept = 0;
    for (size_t k : order) {
        icache::Record& rec = made[k];
        const icache::Record& was = expiring[k].at;
        if (same[k]) {
            rec.R.store(was.R.load());
            rec.Roriginal.store(was.Roriginal.load());
        } else if (cache.covers(rec.P, rec.N, 0.5f, nullptr)) {
            continue;
        }
        cache.insert(rec, same[k] ? std::function<bool(const icache::Record&)>(never) : nullptr,
                     never);
        ++kept;
    }
    return kept;
}

}  // namespace reyes
