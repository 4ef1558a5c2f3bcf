#include "reyes/passes.h"

namespace reyes {

std::vector<RenderPass> schedulePasses(const PassSchedule& s) {
    std::vector<RenderPass> passes;
    // Two-pass rendering (book §3.1) when a surface asks for cached indirect light: a prepass
    // that only fills the cache, then the frame, reading it with the accuracy eased by the
    // smoothing factor (records are still made where the prepass left a gap).
    // A cache filled already (a shot's record pass made the frame's records, where its own
    // visibility pass saw surfaces): the frame alone.
    if (s.usesCache && s.cacheEnabled && s.prepass && !s.cacheFilled) {
        // Each pass culls what the one before found hidden (not for the midpoint depth
        // filter, which wants the surfaces behind the nearest).
        const bool cull = s.passCulling && !s.midpointDepth;
        if (s.visibilityPass) {
            // First where the visible surfaces are (no shading): records only where they can
            // be seen. REYES shades hidden surfaces too, and records there would be wasted.
            // It takes every surface as opaque, so the prepass may skip surfaces behind a
            // transparent one; they then get their records in the frame.
            RenderPass v;
            v.kind = PassKind::Visibility;
            v.name = "visibility";
            v.shadesSurfaces = false;
            v.dicesHair = false;
            v.resolvesImage = false;
            v.leavesVisibleDepth = true;
            v.leavesCullDepth = cull;
            passes.push_back(v);
        }
        RenderPass p;
        p.kind = PassKind::IrradiancePrepass;
        p.name = "irradiance prepass";
        p.lit = false;
        p.dicesHair = false;
        p.resolvesImage = false;
        // It hides (samples) its grids only to give the frame its depths; after a visibility
        // pass it need not: those depths are the frame's but where a surface is not opaque,
        // and the raster bounds of its non-opaque grids mark where. Its shaders give true
        // opacities, so its own depths cull for the frame exactly.
        p.hides = !(cull && s.visibilityPass);
        p.leavesCullDepth = cull && p.hides;
        p.collectsTranslucent = s.visibilityPass;
        passes.push_back(p);
    }
    passes.push_back(RenderPass{});
    return passes;
}

}  // namespace reyes
