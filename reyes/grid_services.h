// What the shaders of one grid may ask of the renderer (ShadingServices): its lights (area
// lights sampled over their shapes), the frame's spaces, attributes and options, the volume
// shaders around it, and rays through the frame's trace scene with the irradiance cache's
// view that the grid gets.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "reyes/camera.h"
#include "reyes/frame.h"
#include "reyes/ray_services.h"
#include "reyes/trace_scene.h"
#include "shading/shading.h"

namespace reyes {

// Where grids get their ray services: the frame's trace scene (built at the first ray) and
// the shading of what trace() hits.
class RayProvider {
  public:
    virtual ~RayProvider() = default;
    virtual const TraceScene* traceScene() const = 0;
    virtual const HitShader* hitShader() const = 0;
    virtual int maxTraceDepth() const = 0;
};

// The area lights of a frame: what each one's shape is, and how many points of it each lit
// point samples.
struct AreaLight {
    const ShaderBinding* binding = nullptr;
    int samples = 16;
};
using AreaLightTable = std::map<const LightShader*, AreaLight>;

// What shaders of one primitive may ask: its lights, and the spaces of the frame ("current"
// is camera space; "object" the primitive's at shutter open).
class GridServices : public ShadingServices {
  public:
    GridServices(const std::vector<const LightShader*>& lights, const FrameScene& frame,
                 const Mat4& objectToCamera, float open, const Attributes& attrs,
                 TextureCache* textures, const Camera& camera)
        : lights_(lights),
          frame_(frame),
          objectToCamera_(objectToCamera),
          open_(open),
          attrs_(attrs),
          textures_(textures),
          camera_(camera) {}
    TextureCache* textures() const override { return textures_; }
    /// Rays leave this grid's primitive `ctx`, `depth` trace() calls deep.
    void enableRays(const RayProvider* provider, const PrimitiveContext* ctx, int depth) {
        provider_ = provider;
        rayPrim_ = ctx;
        depth_ = depth;
    }
    /// indirectdiffuse() goes through this view of the frame's irradiance cache.
    void setIrradiance(const IrradianceContext* ic) { irradiance_ = ic; }
    /// The volume shaders around this grid: what atmosphere(), incident() and opposite()
    /// read, and the Interior and Exterior that trace() rays leaving it cross.
    void setVolumes(const Shader* atmosphere, const Shader* incident, const Shader* opposite,
                    const Shader* interior, const Shader* exterior) {
        atmosphere_ = atmosphere;
        incident_ = incident;
        opposite_ = opposite;
        interior_ = interior;
        exterior_ = exterior;
    }
    const Shader* volume(VolumeRole role) const override {
        return role == VolumeRole::Atmosphere ? atmosphere_
               : role == VolumeRole::Incident ? incident_
                                              : opposite_;
    }
    const RayServices* rays() const override;
    bool attribute(const std::string& name, ShaderValue& out) const override;
    bool option(const std::string& name, ShaderValue& out) const override;
    void setAreaLights(const AreaLightTable* table) { areas_ = table; }
    /// Whether light `i` (of lightCount()) is a sample of an area light's shape.
    bool areaSample(size_t i) const {
        planLights();
        return plan_[i].shape != nullptr;
    }
    /// After illuminate() of an area sample, where keepUnshadowed() asked: its Cl before its
    /// shadow rays (weighted alike).
    void keepUnshadowed() { keepUnshadowed_ = true; }
    const std::vector<ShadeVec>& unshadowedCl() const { return unshadowedCl_; }
    // Each area light counts as one light per sample of its shape, so that illuminance,
    // diffuse() and specular() see every sampled direction.
    size_t lightCount() const override {
        planLights();
        return plan_.size();
    }
    void illuminate(size_t i, const ShadingGrid& g, LightSample& out) const override {
        planLights();
        const LightPlan& p = plan_[i];
        if (!p.shape) {
            lights_[p.light]->illuminate(g, out, this);
            return;
        }
        illuminateArea(p, g, out);
    }
    bool transformMatrix(const std::string& from, const std::string& to,
                         glm::mat4& m) const override {
        Mat4 a, b;
        if (!toCamera(from, a) || !toCamera(to, b)) return false;
        m = glm::inverse(b) * a;
        return true;
    }

  private:
    struct LightPlan {
        size_t light = 0;
        const LightShape* shape = nullptr;  // area lights
        int sample = 0, samples = 1;
    };
    void planLights() const;
    // Sample p.sample of an area light at every point: a point of its shape per lit point
    // (stratified over the samples), the light's shader run there, a shadow ray to it, and
    // the weight 1 / samples. The samples are averaged, as BMRT's are: the arealight's
    // "intensity" is the whole light's, as a pointlight's is (its shape glows with intensity
    // over area), and the same light spread over a larger shape is no brighter.
    void illuminateArea(const LightPlan& p, const ShadingGrid& g, LightSample& out) const;

    // The matrix from space `name` to camera space.
    bool toCamera(const std::string& name, Mat4& m) const;

    // Attribute and Option values by "name:token".
    static bool fromParams(const std::map<std::string, Param>& values, const std::string& name,
                           ShaderValue& out);

    const std::vector<const LightShader*>& lights_;
    const FrameScene& frame_;
    const AreaLightTable* areas_ = nullptr;
    bool keepUnshadowed_ = false;
    mutable std::vector<ShadeVec> unshadowedCl_;
    mutable bool planned_ = false;
    mutable std::vector<LightPlan> plan_;
    mutable ShadingGrid lightGrid_;
    const RayProvider* provider_ = nullptr;
    const IrradianceContext* irradiance_ = nullptr;
    const PrimitiveContext* rayPrim_ = nullptr;
    int depth_ = 0;
    mutable std::unique_ptr<TraceServices> rays_;
    const Shader *atmosphere_ = nullptr, *incident_ = nullptr, *opposite_ = nullptr;
    const Shader *interior_ = nullptr, *exterior_ = nullptr;
    Mat4 objectToCamera_;
    float open_;
    const Attributes& attrs_;
    TextureCache* textures_;
    const Camera& camera_;
};

}  // namespace reyes
