#include "reyes/frame_renderer.h"

namespace reyes {

void FrameRenderer::reportStats(Stats& st, double renderSeconds,
                                Clock::time_point outputStart) const {
    if (trace_) trace_->report(st);
    if (ic_->cache()) {
        ic_->report(st);
        // "hitlight" "baked": lattice points shaded (both sides), of all there are.
        if (vertexLight_) {
            st.add("irradiance.hitlight_baked", int64_t(vertexLight_->bakedPoints()));
            st.add("irradiance.hitlight_lattice", int64_t(vertexLight_->points()));
            st.add("irradiance.hitlight_contrast_shaded", int64_t(vertexLight_->contrastHits()));
        }
        st.add("time.irradiance_prepass_s", prepassSeconds_);
        st.add("time.irradiance_visibility_pass_s", visibilitySeconds_);
    }
    // Final gathering through photon maps: estimates made, and answered by their cache.
    if (!photonMaps_.empty()) {
        st.add("photon.estimates", int64_t(photonEstimates_.load()));
        st.add("photon.estimates_cached", int64_t(photonEstimatesCached_.load()));
        size_t records = 0;
        for (const auto& [key, cache] : estimateCaches_) records += cache->size();
        st.add("photon.estimate_records", int64_t(records));
    }
    st.add("reyes.eye_culled", int64_t(eyeCulled_.load()));
    st.add("reyes.buckets", int64_t(buckets_.size()));
    // The most rows of the image held at once in any frame (the rest were in the files).
    st.set("reyes.image_rows_held",
           std::max(int64_t(st.get("reyes.image_rows_held")), int64_t(imageRowsHeld_)));
    st.add("reyes.primitives", int64_t(frame_.primitives.size()));
    st.add("reyes.procedural_primitives", int64_t(expanded_.load()));
    st.add("reyes.splits", int64_t(surfacesSplit_.load()));
    st.add("reyes.grids", int64_t(gridsDiced_.load()));
    st.add("reyes.micropolygons", int64_t(micropolygons_.load()));
    st.add("reyes.micropolygon_visits", int64_t(micropolygonVisits_.load()));
    st.add("reyes.hidden_blocks", int64_t(culledBlocks_.load()));
    st.add("reyes.hidden_surfaces", int64_t(occluded_.load()));
    st.add("reyes.sample_tests", int64_t(sampleTests_.load()));
    st.add("reyes.sample_hits", int64_t(sampleHits_.load()));
    st.add("reyes.culled", int64_t(culled_.load()));
    st.add("time.tessellate_s", double(tessNs_.load()) * 1e-9);
    st.add("time.shade_s", double(shadeNs_.load()) * 1e-9);
    st.add("time.sample_s", double(sampleNs_.load()) * 1e-9);
    st.add("time.filter_s", double(filterNs_.load()) * 1e-9);
    st.add("time.output_s", seconds(Clock::now() - outputStart));
    st.add("time.render_s", renderSeconds);
}

}  // namespace reyes
