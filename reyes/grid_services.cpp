#include "reyes/grid_services.h"

#include "shading/stratified.h"

namespace reyes {

const RayServices* GridServices::rays() const {
    if (!provider_) return nullptr;
    if (!rays_) {
        const TraceScene* ts = provider_->traceScene();
        if (!ts || ts->rays().empty()) return nullptr;
        rays_ = std::make_unique<TraceServices>(*ts, ts->sourceFor(rayPrim_), ts->rayTime(open_),
                                                depth_, provider_->hitShader(),
                                                provider_->maxTraceDepth(), irradiance_);
        rays_->setVolumes(interior_, exterior_);
    }
    return rays_.get();
}

bool GridServices::attribute(const std::string& name, ShaderValue& out) const {
    if (name == "ShadingRate")
        out.floats = {attrs_.shadingRate};
    else if (name == "Sides")
        out.floats = {float(attrs_.sides)};
    else if (name == "Matte")
        out.floats = {attrs_.matte ? 1.0f : 0.0f};
    else if (name == "identifier:name")
        out.strings = {attrs_.name};
    else if (name == "displacementbound:sphere")
        out.floats = {attrs_.displacementBound};
    // What the renderer does with the visibility attributes, set or not (PRMan's names).
    else if (name == "visibility:camera")
        out.floats = {attrs_.visibleToCamera ? 1.0f : 0.0f};
    else if (name == "visibility:trace" || name == "visibility:diffuse" ||
             name == "visibility:specular")
        out.floats = {attrs_.visibleToTrace ? 1.0f : 0.0f};
    else if (name == "visibility:transmission" && !attrs_.values.count(name))
        out.floats = {attrs_.visibleToTransmission ? 1.0f : 0.0f};
    else if (name == "visibility:photon")
        out.floats = {0.0f};
    else
        return fromParams(attrs_.values, name, out);
    return true;
}

bool GridServices::option(const std::string& name, ShaderValue& out) const {
    const RenderOptions& o = frame_.options;
    if (name == "Format")
        out.floats = {float(o.xres), float(o.yres), o.pixelAspect};
    else if (name == "Shutter")
        out.floats = {o.shutterOpen, o.shutterClose};
    else if (name == "Clipping")
        out.floats = {o.hither, o.yon};
    else
        return fromParams(o.values, name, out);
    return true;
}

void GridServices::planLights() const {
    if (planned_) return;
    planned_ = true;
    for (size_t l = 0; l < lights_.size(); ++l) {
        auto it = areas_ ? areas_->find(lights_[l]) : AreaLightTable::const_iterator();
        if (!areas_ || it == areas_->end()) {
            plan_.push_back({l, nullptr, 0, 1});
            continue;
        }
        const TraceScene* ts = provider_ ? provider_->traceScene() : nullptr;
        const LightShape* shape = ts ? ts->lightShape(it->second.binding) : nullptr;
        if (!shape) continue;  // no geometry: no light
        for (int k = 0; k < it->second.samples; ++k)
            plan_.push_back({l, shape, k, it->second.samples});
    }
}

void GridServices::illuminateArea(const LightPlan& p, const ShadingGrid& g,
                                  LightSample& out) const {
    const size_t n = g.count();
    const TraceScene& ts = *provider_->traceScene();
    ShadingGrid& lg = lightGrid_;
    lg.nu = g.nu;
    lg.nv = g.nv;
    lg.du = g.du;
    lg.dv = g.dv;
    lg.P = g.P;
    lg.Ng = g.Ng;
    lg.I = g.I;
    lg.areaP.resize(n);
    lg.areaN.resize(n);
    const Mat4& toCamera = ts.worldToCamera();
    const Mat4 normalMatrix = glm::transpose(ts.cameraToWorld());
    for (size_t i = 0; i < n; ++i) {
        float u1, u2;
        stratified2D(pointSeed(g.P[i], uint32_t(p.light) * 7919u + 1u), p.sample, p.samples, u1,
                     u2);
        Vec3 wp, wn;
        p.shape->sample(u1, u2, wp, wn);
        lg.areaP[i] = transformPoint(toCamera, wp);
        lg.areaN[i] = glm::normalize(Vec3(normalMatrix * Vec4(wn, 0.0f)));
    }
    lights_[p.light]->illuminate(lg, out, this);
    // Shadow rays only where the light gives something.
    std::vector<size_t> lit;
    for (size_t i = 0; i < n && i < out.Cl.size(); ++i)
        if (out.Cl[i] != ShadeVec(0.0f)) lit.push_back(i);
    const float weight = 1.0f / float(p.samples);
    std::vector<ShadeVec> from(lit.size()), to(lit.size()), through(lit.size(), ShadeVec(1.0f));
    for (size_t k = 0; k < lit.size(); ++k) {
        from[k] = g.P[lit[k]];
        to[k] = lg.areaP[lit[k]];
    }
    if (const RayServices* r = rays())
        r->transmission(from.data(), to.data(), lit.size(), through.data());
    if (keepUnshadowed_) {
        unshadowedCl_.resize(out.Cl.size());
        for (size_t i = 0; i < out.Cl.size(); ++i) unshadowedCl_[i] = out.Cl[i] * weight;
    }
    for (size_t k = 0; k < lit.size(); ++k) out.Cl[lit[k]] *= through[k] * weight;
}

bool GridServices::toCamera(const std::string& name, Mat4& m) const {
    if (name == "current" || name == "camera") {
        m = Mat4(1.0f);
        return true;
    }
    if (name == "world") {
        m = frame_.worldToCamera.at(open_);
        return true;
    }
    if (name == "object") {
        m = objectToCamera_;
        return true;
    }
    // The projection's spaces: camera -> screen -> raster -> NDC (raster / resolution).
    if (name == "screen" || name == "raster" || name == "NDC") {
        Mat4 toSpace = camera_.cameraToScreen();
        if (name != "screen") toSpace = camera_.screenToRaster() * toSpace;
        if (name == "NDC") {
            Mat4 ndc(1.0f);
            ndc[0][0] = 1.0f / float(camera_.xres());
            ndc[1][1] = 1.0f / float(camera_.yres());
            toSpace = ndc * toSpace;
        }
        m = glm::inverse(toSpace);
        return true;
    }
    auto it = frame_.spaces.find(name);
    if (it != frame_.spaces.end()) {
        m = it->second.at(open_);  // (kept as object to camera where it was declared)
        return true;
    }
    return false;
}

bool GridServices::fromParams(const std::map<std::string, Param>& values, const std::string& name,
                              ShaderValue& out) {
    auto it = values.find(name);
    if (it == values.end()) return false;
    out.floats = it->second.floats;
    for (int i : it->second.ints) out.floats.push_back(float(i));
    out.strings = it->second.strings;
    return true;
}

}  // namespace reyes
