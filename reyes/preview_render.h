// Fast previews of indirect light (book chapter 5): the frame's visible points found by rays
// through the trace scene (a G-buffer of the coarse tessellation), shaded with direct light
// x Cs as indirect light sees surfaces, and irradiance records splatted over them on the GPU
// (preview::Splatter), records made only where splatting finds a pixel no record reaches.
#pragma once

#include <string>

#include "preview/preview.h"
#include "reyes/frame.h"
#include "reyes/renderer.h"

namespace reyes {

/// Where the G-buffer's visible points come from.
enum class GBufferSource {
    Automatic,  ///< rasterised on a hardware GPU, traced with Embree otherwise
    Rays,       ///< one ray per pixel centre through the trace scene
    OpenGL,     ///< the trace scene's triangles rasterised (a visibility buffer)
    Reyes,      ///< a REYES pass of the frame itself (fine surfaces, displacement, one sample
                ///< per pixel centre), every surface shaded as previewmatte
};

struct PreviewOptions {
    /// The preview's accuracy by default: kLooseness times the frame's (Ward's a; Tabellion's
    /// over it), with kSamples rays a record. A quarter as many records, each with less noise,
    /// look more like the final than as many records as it makes with a quarter of its rays:
    /// scenes/irradiance.rib (0.25, 1024 rays a record) 3.34% from the final in 0.95 s, where
    /// its accuracy with 256 rays gave 4.19% in 1.39 s (docs/preview.md).
    static constexpr float kLooseness = 2.0f;
    static constexpr int kSamples = 512;
    float accuracy = 0;     ///< --preview-accuracy (0: kLooseness x Option "icache" "accuracy")
    std::string cacheFile;  ///< --preview-cache: records to start from (none: the frame's own file)
    int samples = kSamples;    ///< hemisphere rays per new record
    bool fill = true;          ///< make records where none reaches (false: splat what there is)
    size_t maxNewRecords = 0;  ///< progressive filling (0: no limit)
    preview::SplatterChoice splatter = preview::SplatterChoice::Automatic;
    GBufferSource gbuffer = GBufferSource::Automatic;
    /// Records by rasterising the scene on a plane above each (book §5.3) instead of rays.
    bool planeSampling = false;
    int planeResolution = 64;
    /// The image by the scene's own surface shaders at the visible points, their
    /// indirectdiffuse() reading the preview's records (false: every surface a matte of its
    /// Cs, direct light plus the splatted irradiance / pi). Not with the REYES G-buffer.
    bool shadeSurfaces = true;
    /// The shaded samples (one per pixel centre) reconstructed by the frame's PixelFilter.
    bool filterPixels = true;
    /// Pixels whose one sample differs from a neighbour's by more than a tenth of the image's
    /// mean (silhouettes, creases, shadow edges) are shaded again at edgeSamples x edgeSamples
    /// points within them and take their mean (0 or 1: one sample per pixel everywhere).
    int edgeSamples = 3;
    /// Ray-traced records made at once, on all cores (the next misses in scan order, 8 pixels
    /// or more apart; those an earlier one then covers are dropped). 1: one at a time, on one.
    int batch = 16;
};

struct PreviewResult {
    preview::GBuffer gbuffer;
    preview::Composite image;
    preview::FillReport fill;
    std::string splatter;
    std::string gbufferSource;  ///< "rays" or the GL renderer that rasterised it
    size_t loadedRecords = 0, records = 0;
    double gbufferSeconds = 0, finalSplatSeconds = 0, shadeSeconds = 0, totalSeconds = 0;
    size_t edgePixels = 0;  ///< pixels shaded again at several points (edgeSamples)
    bool shaded = false;    ///< the image is the scene's shaders' (PreviewOptions::shadeSurfaces)
};

/// The accuracy a preview of a frame with these options makes and reads its records at.
float previewAccuracy(const RenderOptions& frameOptions, const PreviewOptions& options);

/// Previews `frame` (its camera, full resolution, no crop).
PreviewResult renderPreview(FrameScene& frame, Diagnostics& diag, const RenderSettings& settings,
                            const PreviewOptions& options);

/// Writes a preview: EXR (RGBA, Z, irradiance.RGB) or PNG (RGB through the display
/// transform), by the file name's extension. False with the reason in `error`.
bool writePreview(const PreviewResult& result, const FrameScene& frame, const std::string& path,
                  std::string& error);

}  // namespace reyes
