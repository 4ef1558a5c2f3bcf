// Render passes: what one run over the frame's buckets dices and shades, whether it samples
// visibility, and what it leaves for the pass after it. A frame is a schedule of passes
// (schedulePasses); the renderer runs them in order over the same primitives.
//
//   visibility pass     dices every surface (displacement shaders run, nothing else), samples
//                       it as opaque: the farthest visible depth per pixel, which tells the
//                       prepass where records can be seen
//   irradiance prepass  shades the visible surfaces without lights, only for the records their
//                       indirectdiffuse()/occlusion() calls make (book §3.1)
//   final pass          the frame itself: shades, samples, filters into the image
//
// Each pass may leave the next the depths behind which nothing it sampled can show (cull
// depths): a surface wholly behind them is neither diced nor shaded again. Later passes may
// add photon maps and records of other kinds the same way.
#pragma once

#include <vector>

namespace reyes {

enum class PassKind { Visibility, IrradiancePrepass, Final };

struct RenderPass {
    PassKind kind = PassKind::Final;
    const char* name = "final";
    /// Surface, atmosphere and emission shading (false: geometry and displacement only).
    bool shadesSurfaces = true;
    /// Shaders see the primitives' lights (the prepass keeps only records: their direct light
    /// would be thrown away).
    bool lit = true;
    /// Hair (Curves unseen by indirect rays) is diced: it takes no part in making records.
    bool dicesHair = true;
    /// Grids are sampled for visibility (the prepass after a visibility pass need not be).
    bool hides = true;
    /// Filtered pixels go to the frame buffer and the displays.
    bool resolvesImage = true;
    /// Leaves the farthest visible depth per pixel (where records may be seen).
    bool leavesVisibleDepth = false;
    /// Leaves cull depths for the next pass.
    bool leavesCullDepth = false;
    /// Collects the raster bounds of grids that are not opaque, where the visibility pass's
    /// depths (which took every surface as opaque) say nothing.
    bool collectsTranslucent = false;
};

/// What decides the schedule.
struct PassSchedule {
    bool usesCache = false;      ///< a bound surface shader calls indirectdiffuse/occlusion
    bool cacheEnabled = true;    ///< Option "icache" "int cache"
    bool prepass = true;         ///< Option "icache" "int prepass"
    bool visibilityPass = true;  ///< Option "icache" "int visibilitypass"
    bool passCulling = true;     ///< Option "icache" "int passculling"
    bool midpointDepth = false;  ///< the midpoint depth filter wants surfaces behind the nearest
    /// The cache holds the frame's records already (a shot's record pass made them): the
    /// frame alone.
    bool cacheFilled = false;
};

/// The passes of a frame, in order; the last is the final pass.
std::vector<RenderPass> schedulePasses(const PassSchedule& s);

}  // namespace reyes
