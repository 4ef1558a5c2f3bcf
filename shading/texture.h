// Textures for shaders: mip-mapped images made by MakeTexture (tiled OpenEXR with every mip
// level, wrap modes in the header) and filtered lookups over a footprint (trilinear: bilinear
// in the two mip levels around the footprint's size, blended). OpenEXR already reads and
// writes tiled mip-mapped files, so no other image library is needed for them.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace reyes {

enum class TextureWrap { Periodic, Clamp, Black };

/// The filter texture() and environment() weigh the footprint with (the "filter" option):
/// "box" averages the footprint's parallelogram (anisotropic: up to kMaxAnisotropy trilinear
/// probes along its long axis); the radial ones weigh an elliptical footprint (EWA, Heckbert
/// 1989) by distance from its centre: "gaussian", "triangle", "disk", "radial-bspline".
enum class TextureFilter { Box, Gaussian, Triangle, Disk, RadialBspline };
/// False (and `out` unchanged) for a name that is none of them.
bool textureFilterNamed(const std::string& name, TextureFilter& out);

/// What one lookup covers, in (s, t) units: the centre and the two edges of the parallelogram
/// (from the grid: the differences of s and t to the next point along u and along v).
struct TextureFootprint {
    float s = 0, t = 0;
    float ds1 = 0, dt1 = 0, ds2 = 0, dt2 = 0;
};

/// One texture in memory: its mip levels, finest first, each RGBA float.
struct TextureImage {
    struct Level {
        int width = 0, height = 0;
        std::vector<float> rgba;  // 4 floats per texel, rows top to bottom
    };
    std::vector<Level> levels;
    int channels = 4;  // of the source: 1 (grey), 3 or 4
    TextureWrap swrap = TextureWrap::Periodic, twrap = TextureWrap::Periodic;

    /// Every coarser level from the finest (2x2 box averages down to 1x1).
    void buildMipLevels();

    /// Footprints longer than this many times their width are widened (their long axis
    /// still averaged, with that many probes).
    static constexpr int kMaxAnisotropy = 16;

    /// The filtered value over `footprint`, in `out[0..3]`. `blur` widens the footprint to at
    /// least that fraction of the texture.
    void filter(const TextureFootprint& footprint, TextureFilter filter, float blur,
                float out[4]) const;
    /// An axis-aligned footprint `ds` x `dt` wide, box filtered.
    void lookup(float s, float t, float ds, float dt, float blur, float out[4]) const;
    /// Trilinear: bilinear in the two mip levels around `lod` (0: the finest), blended.
    void trilinear(float lod, float s, float t, float out[4]) const;

private:
    void ewa(const TextureFootprint& f, TextureFilter filter, float blur, float out[4]) const;
    void ewaLevel(int level, float s, float t, const float axis1[2], const float axis2[2],
                  TextureFilter filter, float out[4]) const;
};

/// Bilinear interpolation of one level at (s, t) (texel centres at (i + 0.5) / width), the
/// wrap modes deciding what lies beyond its edges.
void bilinearTexel(const TextureImage::Level& level, TextureWrap swrap, TextureWrap twrap,
                   float s, float t, float out[4]);

/// A depth map for shadow(): camera-space depths seen from a light, with that view's
/// matrices (column vectors, as glm stores them).
struct ShadowMap {
    int width = 0, height = 0;
    std::vector<float> depth;  // rows top to bottom
    float worldToNDC[16], worldToCamera[16];

    /// The fraction of `samples` depth comparisons over the footprint (in NDC units) around
    /// the world-space point that find something nearer than its depth minus `bias`.
    float occlusion(const float world[3], float width, int samples, float bias) const;
};

/// Writes a zfile (the "zfile"/"shadow" display's output) as a shadow map. False with the
/// reason in `why`.
bool makeShadow(const std::string& zfile, const std::string& output, std::string& why);

/// Writes `input` (OpenEXR, PNG or TIFF) as a tiled mip-mapped texture `output`. 8-bit
/// pictures are decoded as `colorspace` says ("srgb", "linear"; "": PNG sRGB, TIFF linear).
/// False with the reason in `why`.
bool makeTexture(const std::string& input, const std::string& output, TextureWrap swrap,
                 TextureWrap twrap, std::string& why, const std::string& colorspace = {});

/// Six cube faces (px nx py ny pz nz, each a 90-degree view down its axis with y up, or for
/// the y faces -z / +z up) resampled into a lat-long environment map `output`.
bool makeCubeEnvironment(const std::string faces[6], const std::string& output, std::string& why);

TextureWrap wrapNamed(const std::string& name);

/// Textures by file name, loaded once, shared by all threads; names are looked up on a
/// ':'-separated search path. A texture that cannot be read is reported once and looks black.
class TextureCache {
public:
    explicit TextureCache(std::string searchPath) : searchPath_(std::move(searchPath)) {}
    /// Null when it cannot be read (`why` says why, the first time).
    std::shared_ptr<const TextureImage> get(const std::string& name, std::string* why = nullptr);
    std::shared_ptr<const ShadowMap> shadow(const std::string& name, std::string* why = nullptr);

private:
    std::string find(const std::string& name) const;
    std::string searchPath_;
    std::mutex mutex_;
    std::map<std::string, std::shared_ptr<const TextureImage>> loaded_;
    std::map<std::string, std::shared_ptr<const ShadowMap>> shadows_;
};

}  // namespace reyes
