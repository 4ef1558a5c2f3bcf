// shading: what shaders run on and what they may ask of the renderer.
//
// A ShadingGrid is the REYES batch: every point of a diced grid, shaded together at shutter
// open, in camera space. A Shader runs over a whole grid. Shaders reach the renderer only
// through ShadingServices (lights, coordinate systems; later trace, occlusion, irradiance).
// The shading-language compiler and its grid-SIMD interpreter implement Shader; until then the
// renderer provides C++ stand-ins behind the same interface.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace reyes {

using ShadeVec = glm::vec3;

/// A variable on a grid beyond the standard ones: a primitive variable (input) or a shader
/// output (AOV). `components` floats per point, or once when uniform.
struct ShadingVar {
    std::string name;
    int components = 1;
    bool uniform = false;
    std::vector<float> values;
};

struct ShadingGrid {
    int nu = 0, nv = 0;  ///< micropolygons across and down: (nu+1) x (nv+1) points
    size_t count() const { return size_t(nu + 1) * size_t(nv + 1); }
    size_t index(int i, int j) const { return size_t(j) * size_t(nu + 1) + size_t(i); }

    // Inputs, camera space, at shutter open
    std::vector<ShadeVec> P, N, Ng, dPdu, dPdv, I;
    std::vector<float> u, v, s, t;
    float du = 0, dv = 0;
    std::vector<ShadeVec> Cs, Os;
    /// Area lights only: the point sampled on the light's shape for each lit point, and the
    /// shape's normal there (a light shader's P and N).
    std::vector<ShadeVec> areaP, areaN;
    /// Displaced grids: the surface before displacement (positions, geometric normals), where
    /// irradiance records live (book §3.2.3); empty otherwise.
    std::vector<ShadeVec> Pbase, Nbase;
    std::vector<ShadingVar> inputs;  ///< primitive variables
    /// A diced surface: points next to each other in u and v are neighbours on it. (The
    /// hits of a ray batch and the points of RiPoints are unrelated points.)
    bool surface = false;
    /// calculatenormal() turns Du(P) x Dv(P) round: the surface's orientation differs from the
    /// handedness of its object space (a mirroring transformation), so that the normal faces
    /// the way N did.
    bool flipCalculatedNormals = false;
    // Outputs
    std::vector<ShadeVec> Ci, Oi;
    std::vector<float> alpha;         ///< imager shaders: each pixel's coverage
    std::vector<ShadingVar> outputs;  ///< shader output variables (AOVs)

    ShadingVar* findOutput(const std::string& name);
    const ShadingVar* findInput(const std::string& name) const;
};

/// Light arriving at every point of a grid from one light source.
struct LightSample {
    std::vector<ShadeVec> Cl;  ///< colour arriving at each point
    std::vector<ShadeVec> L;   ///< from the surface point towards the light (unnormalised)
    bool ambient = false;      ///< no direction: ambient light
    /// The light's parameters and outputs, for lightsource() in illuminance (uniform values).
    std::vector<ShadingVar> params;
    /// Its "__category" parameter: comma-separated names illuminance("name", ...) selects by.
    std::string category;
};

/// A value the renderer answers a shader's attribute(), option() or message with.
struct ShaderValue {
    std::vector<float> floats;
    std::vector<std::string> strings;
};

/// A call's own cache settings (PRMan's names), where they differ from the frame's Option
/// "icache": such calls read and fill a cache of their own.
struct CacheOverrides {
    int weighting = -1;          ///< "weight": 0 "ward", 1 "tabellion"; -1: the frame's
    float minPixels = -1;        ///< "minpixeldist": record spacing at least (pixels)
    float maxPixels = -1;        ///< "maxpixeldist": at most
    /// "coordsystem": the space the call's records are kept in (and written to cache files
    /// in), "world" when empty; with the matrix taking world points there for this frame. A
    /// rigid object's own space keeps its records valid from frame to frame as it moves.
    std::string coordsystem;
    glm::mat4 cacheFromWorld{1.0f};
};

/// occlusion()'s options (RISpec-era PRMan names).
struct OcclusionRequest : CacheOverrides {
    int samples = 16;
    float maxdist = 1e30f;
    float coneangle = 1.5707963f;  ///< half-angle of the cone around N
    /// The occlusion cache's accuracy: negative, the renderer's; 0, every point samples.
    float maxerror = -1;
};

/// indirectdiffuse()'s options (PRMan names).
struct IndirectRequest : CacheOverrides {
    int samples = 64;
    float maxdist = 1e30f;
    /// What rays that escape bring: "environmentmap" (a lat-long map, looked up with the
    /// ray's direction in "environmentspace", world by default), else "environmentcolor"
    /// (or "background"), else the frame's Option "icache" "color background".
    std::string environmentMap;
    glm::mat4 environmentFromWorld{1.0f};
    bool hasBackground = false;
    ShadeVec background{0.0f};
    int bounces = 0;  ///< "bounces": levels of indirect light (0: the frame's)
    /// "pathtrace": the bounces below the first by Monte Carlo paths (1) or by the caches of
    /// the deeper levels (0); -1: the frame's Option "icache" "string secondary".
    int pathTrace = -1;
    /// The irradiance cache's accuracy (Ward's a); negative: the renderer's setting; 0: no
    /// cache (every point samples its own hemisphere).
    float maxerror = -1;
    /// The surface's own normals (Ng, facing like N) at the points, when known: the cache is
    /// queried with them and extrapolated to N, so bump maps do not multiply records.
    const ShadeVec* geometricNormals = nullptr;
    /// Displaced surfaces: the points before displacement (records and queries go there, the
    /// rays leave from P), with geometricNormals then the undisplaced normals (§3.2.3).
    const ShadeVec* basePositions = nullptr;
    /// Per point, its I (camera space, from the eye) where its surface turns its back to the
    /// camera (Ng . I > 0, Ng as the primitive orients it), else zero. On a closed object such
    /// a point lies on the far side, hidden by the object's own front, which a depth test
    /// cannot tell along the silhouette: no record is made there when the front hides it.
    const ShadeVec* farSideI = nullptr;
    /// Reads the cache only, never making a record (hair's lookups at its roots): where no
    /// record reaches, looser reaches, then (if `shadedPositions` may be seen) a small
    /// hemisphere of the point's own.
    bool readOnly = false;
    /// Hair: where the strand's own points are (the query points are its roots), one per
    /// query point; or, with `shadedCount`, all of them for the one query point.
    const ShadeVec* shadedPositions = nullptr;
    size_t shadedCount = 0;
};

/// photonmap() and caustic()'s settings: "estimator" (the nearest photons to gather),
/// "maxdist" (how far to look), "filter" ("box", "cone" or "epanechnikov").
struct PhotonLookup {
    int count = 100;
    float maxDistance = 1e30f;
    int filter = 0;  ///< 0 box, 1 cone, 2 Epanechnikov (icache::PhotonFilter)
};

/// The ray-traced queries of shaders (trace, transmission, occlusion, ray-traced shadows),
/// over a batch of points in current space. The renderer answers them from its trace scene;
/// rays leave the surface being shaded, offset past its coarse version.
class RayServices {
public:
    virtual ~RayServices() = default;
    /// How much light gets from from[i] to to[i] (per channel: 1 where nothing blocks).
    virtual void transmission(const ShadeVec* from, const ShadeVec* to, size_t n,
                              ShadeVec* out) const = 0;
    /// The same towards direction dir[i] without end (distant lights).
    virtual void transmissionToward(const ShadeVec* from, const ShadeVec* dir, size_t n,
                                    ShadeVec* out) const = 0;
    /// The fraction of a cosine-weighted cone of rays around N[i] that hits something.
    virtual void occlusion(const ShadeVec* P, const ShadeVec* N, size_t n,
                           const OcclusionRequest& request, float* out) const = 0;
    /// The colour seen along each ray from P[i] in direction R[i] (the hit surface's shader;
    /// black unless `shade`), and the distance to the hit (a very large value when nothing is
    /// hit).
    /// `originNormals` (optional): the geometric normals where the rays leave, which decide the
    /// volume each ray crosses (along the normal: the Exterior shader's, against it: the
    /// Interior's), applied to the colour it brings back.
    virtual void trace(const ShadeVec* P, const ShadeVec* R, size_t n, ShadeVec* colour,
                       float* distance, bool shade = true,
                       const ShadeVec* originNormals = nullptr) const = 0;
    /// Indirect diffuse light at each point (one bounce, from the irradiance cache or brute
    /// force), scaled like diffuse(): a white surface under a uniform environment of 1 gets 1.
    virtual void indirectDiffuse(const ShadeVec* P, const ShadeVec* N, size_t n,
                                 const IndirectRequest& request, ShadeVec* out) const {
        for (size_t i = 0; i < n; ++i) out[i] = ShadeVec(0.0f);
    }
    /// Reads the irradiance cache without adding to it: irradiance E and its dominant
    /// direction (§4.2.4.2) where records reach (found[i] = 1), nothing elsewhere.
    virtual void queryIrradiance(const ShadeVec* P, const ShadeVec* N, size_t n, ShadeVec* E,
                                 ShadeVec* direction, uint8_t* found) const {
        for (size_t i = 0; i < n; ++i) found[i] = 0;
    }
    /// How many trace() calls deep the grid being shaded is (0: seen by the camera).
    virtual int depth() const { return 0; }
    /// The irradiance at P[i] (normal N[i]) that photon map `file` estimates (book §4.3.3.2)
    /// from its `request.count` nearest photons, in diffuse()'s units. False where the map
    /// cannot be read (out untouched; the renderer has said why).
    virtual bool photonIrradiance(const std::string& file, const ShadeVec* P, const ShadeVec* N,
                                  size_t n, const PhotonLookup& request, ShadeVec* out) const {
        return false;
    }
};

/// The volume shaders a surface's messages ask about (RISpec 3.2 §15.7): the atmosphere, the
/// volume the incident ray came through (the atmosphere for camera rays; a traced ray's
/// Interior or Exterior), and the one on the other side of the surface (its Interior seen
/// from outside, its Exterior from inside).
enum class VolumeRole { Atmosphere, Incident, Opposite };

class Shader;

class ShadingServices {
public:
    /// The volume shader in `role` for the grid being shaded; null when there is none.
    virtual const Shader* volume(VolumeRole role) const { return nullptr; }
    /// Ray-traced queries; null when the renderer has no trace scene (the shadeops then answer
    /// their neutral values).
    virtual const RayServices* rays() const { return nullptr; }
    virtual ~ShadingServices() = default;
    /// Lights that illuminate this grid.
    virtual size_t lightCount() const = 0;
    /// Runs light `index` for every point of `grid`.
    virtual void illuminate(size_t index, const ShadingGrid& grid, LightSample& out) const = 0;
    /// The matrix taking points from space `from` to space `to` (RISpec 3.2 §15 names:
    /// "current", "camera", "world", "object", "screen", "raster", "NDC", and CoordinateSystem
    /// names; "shader" is the running shader's own and never asked here). Column vectors:
    /// p' = m * (p, 1), divided by w. False when a space is unknown. This default knows only
    /// "current" and "camera" (the same space).
    virtual bool transformMatrix(const std::string& from, const std::string& to,
                                 glm::mat4& m) const {
        auto known = [](const std::string& s) { return s == "current" || s == "camera"; };
        if (!known(from) || !known(to)) return false;
        m = glm::mat4(1.0f);
        return true;
    }
    /// attribute("name") of the primitive being shaded (RISpec 3.2 §15.7: "ShadingRate",
    /// "Sides", "Matte", "identifier:name", and any Attribute as "name:token"). False if unknown.
    virtual bool attribute(const std::string& name, ShaderValue& out) const { return false; }
    /// The textures shaders read (null: every texture is black).
    virtual class TextureCache* textures() const { return nullptr; }
    /// option("name") of the frame ("Format", "FrameAspectRatio", "Shutter", "Clipping", and
    /// any Option as "name:token"). False if unknown.
    virtual bool option(const std::string& name, ShaderValue& out) const { return false; }
};

/// A shader bound to its parameters.
class Shader {
public:
    virtual ~Shader() = default;
    virtual void run(ShadingGrid& grid, const ShadingServices& services) const = 0;
    /// True when the shader calls the built-in `name` (the renderer plans passes by it).
    virtual bool calls(const std::string& name) const { return false; }
    /// True when what it computes cannot depend on light arriving at the surface (it reads
    /// no light: no illuminance loop, diffuse(), indirectdiffuse(), trace()...): its Ci is
    /// light the surface sends out of its own, which ray hits bring as emission (constant).
    virtual bool lightIndependent() const { return false; }
    /// True when the shader may change the global variable `name` (a surface shader's P).
    virtual bool writes(const std::string& global) const { return false; }
    /// The value of its parameter `name` as bound (or its default), for message passing from
    /// other shaders; false if it has none of that name.
    virtual bool parameter(const std::string& name, ShaderValue& out) const { return false; }
};

/// A light source bound to its parameters and coordinate system.
class LightShader {
public:
    virtual ~LightShader() = default;
    /// `services`: the surface's renderer services (spaces, textures, shadow maps), if any.
    virtual void illuminate(const ShadingGrid& grid, LightSample& out,
                            const ShadingServices* services = nullptr) const = 0;
};

// Grid derivatives (RISpec 3.2 §15: Du, Dv, calculatenormal), by finite differences on the grid:
// centred inside, one-sided at the borders.

/// df/du and df/dv of a float over the grid.
void gridDerivatives(const ShadingGrid& g, const std::vector<float>& f, std::vector<float>& dfdu,
                     std::vector<float>& dfdv);
/// dP/du and dP/dv of a point variable over the grid.
void gridDerivatives(const ShadingGrid& g, const std::vector<ShadeVec>& p,
                     std::vector<ShadeVec>& dpdu, std::vector<ShadeVec>& dpdv);
/// calculatenormal(P) = Du(P) x Dv(P) at every point (unnormalised).
void calculateNormals(const ShadingGrid& g, const std::vector<ShadeVec>& p,
                      std::vector<ShadeVec>& n);

}  // namespace reyes
