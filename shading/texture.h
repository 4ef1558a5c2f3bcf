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

/// One texture in memory: its mip levels, finest first, each RGBA float.
struct TextureImage {
    struct Level {
        int width = 0, height = 0;
        std::vector<float> rgba;  // 4 floats per texel, rows top to bottom
    };
    std::vector<Level> levels;
    int channels = 4;  // of the source: 1 (grey), 3 or 4
    TextureWrap swrap = TextureWrap::Periodic, twrap = TextureWrap::Periodic;

    /// The filtered value at (s, t) over a footprint `ds` x `dt` wide (in s and t units), in
    /// `out[0..3]`. `blur` widens the footprint by that fraction of the texture.
    void lookup(float s, float t, float ds, float dt, float blur, float out[4]) const;
};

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
