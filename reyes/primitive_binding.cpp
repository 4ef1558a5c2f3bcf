#include <cmath>

#include "reyes/frame_renderer.h"

namespace reyes {

// A primitive whose surfaces are made only when a bucket reaches its bound.
class DeferredSurface : public Surface {
  public:
    DeferredSurface(std::shared_ptr<const PrimitiveFactory> factory, const EmitContext& ectx,
                    const Bound3& b)
        : factory_(std::move(factory)), ectx_(ectx), bound_(b) {}
    Bound3 bound() const override { return bound_; }
    void tessellate(TessellationContext& ctx) const override {
        std::vector<std::unique_ptr<Surface>> surfaces;
        factory_->emit(surfaces, ectx_);
        for (auto& s : surfaces) ctx.push(std::move(s));
    }

  private:
    std::shared_ptr<const PrimitiveFactory> factory_;
    EmitContext ectx_;
    Bound3 bound_;
};

// Level of detail (RISpec §4.4): the detail is the raster area of the Detail box (times
// RelativeDetail); a representation is drawn where its DetailRange holds it. The transitions
// (offLow to onLow, onHigh to offHigh) switch at their middles, so of two ranges that
// overlap there exactly one is drawn (PRMan dissolves across them instead).
bool FrameRenderer::inDetailRange(const Attributes& a) const {
    if (!a.hasDetailRange || a.detailCorners.empty()) return true;
    const Mat4 toCamera = frame_.worldToCamera.at(camera_.shutterOpen());
    float x0 = kInfinity, y0 = kInfinity, x1 = -kInfinity, y1 = -kInfinity;
    float detail = kInfinity;  // a box reaching behind the eye: as near as can be
    bool behind = false;
    for (const Vec3& c : a.detailCorners) {
        Vec3 p = transformPoint(toCamera, c);
        if (camera_.perspective() && p.z <= camera_.hither()) behind = true;
        Vec3 r = camera_.toRaster(p);
        x0 = std::min(x0, r.x);
        x1 = std::max(x1, r.x);
        y0 = std::min(y0, r.y);
        y1 = std::max(y1, r.y);
    }
    if (!behind) detail = (x1 - x0) * (y1 - y0) * frame_.options.relativeDetail;
    const float* d = a.detailRange;
    const float lo = 0.5f * (d[0] + d[1]), hi = 0.5f * (d[2] + d[3]);
    return detail >= lo && (detail < hi || (d[2] >= 1e37f && d[3] >= 1e37f));
}

void FrameRenderer::addPrimitive(const FramePrimitive& fp, uint64_t key, const Bucket* current) {
    if (!fp.context->attrs->visibleToCamera) return;
    // Hair takes no part in making the irradiance cache (book §3.2.4): the surfaces it hides
    // get their records as if it were not there, and its own lookups read them at its roots.
    if (!pass_.dicesHair && fp.context->attrs->hair) return;
    if (!inDetailRange(*fp.context->attrs)) return;
    auto p = std::make_unique<PrimState>();
    std::unique_lock lock(primsMutex_);
    bindPrimitive(*p, fp);
    PrimState* state = p.get();
    prims_.push_back(std::move(p));
    lock.unlock();
    std::vector<std::unique_ptr<Surface>> surfaces;
    EmitContext ectx;
    ectx.objectToCamera = state->open;
    ectx.perspective = camera_.perspective();
    Bound3 known;
    if (fp.factory->bound(known))
        surfaces.push_back(std::make_unique<DeferredSurface>(fp.factory, ectx, known));
    else
        fp.factory->emit(surfaces, ectx);
    uint64_t k = 0;
    for (auto& s : surfaces) {
        Item item{std::move(s), state, mixKey(key, ++k)};
        place(std::move(item), current);
    }
}

void FrameRenderer::bindPrimitive(PrimState& prim, const FramePrimitive& fp) {
    float open = camera_.shutterOpen();
    PrimState* p = &prim;
    p->ctx = fp.context;
    p->attrs = fp.context->attrs.get();
    p->objectToCamera = fp.context->objectToWorld.then(frame_.worldToCamera);
    p->open = p->objectToCamera.at(open);
    p->openInverse = glm::inverse(p->open);
    p->flip = p->attrs->flipNormals();
    p->flipCalculatedNormals = p->attrs->flipCameraCrossProducts(p->open);
    const ShaderBinding* sb = p->attrs->surface.get();
    auto it = surfaces_.find(sb);
    if (it == surfaces_.end()) {
        ShaderBinding override;
        override.name = settings_.surfaceOverride;
        auto shader = !settings_.surfaceOverride.empty()
                          ? shaders_->shader(override, "surface", Mat4(1.0f))
                      : sb ? shaders_->shader(*sb, "surface", sb->shaderToCamera.at(open))
                           : shaders_->defaultSurface();
        it = surfaces_.emplace(sb, shader).first;
    }
    p->surface = it->second;
    // Each binding is compiled and bound once per frame, then shared by its primitives.
    auto boundShader = [&](std::map<const ShaderBinding*, std::shared_ptr<const Shader>>& cache,
                           const ShaderBinding* b, const char* type) {
        auto found = cache.find(b);
        if (found == cache.end())
            found = cache.emplace(b, shaders_->shader(*b, type, b->shaderToCamera.at(open))).first;
        return found->second;
    };
    if (const ShaderBinding* db = p->attrs->displacement.get())
        p->displacement = boundShader(displacements_, db, "displacement");
    if (const ShaderBinding* ab = p->attrs->atmosphere.get())
        p->atmosphere = boundShader(atmospheres_, ab, "volume");
    if (const ShaderBinding* ib = p->attrs->interior.get())
        p->interior = boundShader(atmospheres_, ib, "volume");
    if (const ShaderBinding* eb = p->attrs->exterior.get())
        p->exterior = boundShader(atmospheres_, eb, "volume");
    if (p->attrs->trims && !p->attrs->trims->empty()) {
        auto& region = trims_[p->attrs->trims.get()];
        if (!region)
            region =
                std::make_shared<TrimRegion>(*p->attrs->trims, p->attrs->trimSense != "outside");
        p->trim = region;
    }
    for (int l : p->attrs->lights)
        if (size_t(l) < lights_.size() && lights_[size_t(l)])
            p->lights.push_back(lights_[size_t(l)].get());
    if (p->attrs->displacementBound > 0) {
        float bound = p->attrs->displacementBound;
        if (p->attrs->displacementSpace != "object") {
            // Convert to object space by the transformation's smallest axis scale.
            float scale = kInfinity;
            for (int c = 0; c < 3; ++c) scale = std::min(scale, glm::length(Vec3(p->open[c])));
            if (p->attrs->displacementSpace == "world") {
                scale = kInfinity;
                Mat4 w = fp.context->objectToWorld.at(open);
                for (int c = 0; c < 3; ++c) scale = std::min(scale, glm::length(Vec3(w[c])));
            }
            if (scale > 0 && scale < kInfinity) bound /= scale;
        }
        p->displacementPad = bound;
    }
}

}  // namespace reyes
