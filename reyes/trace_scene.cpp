#include "reyes/trace_scene.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <tuple>

#include "reyes/geometry/nurbs.h"
#include "util/parallel.h"
#include "util/stats.h"

namespace reyes {

namespace {

using Clock = std::chrono::steady_clock;

// Rays from a surface that lies exactly on its coarse version (flat pieces) still need a hair
// of offset against float rounding: this fraction of the primitive's size.
constexpr float kRelativeFloor = 2e-5f;

// The deviation of the true surface from the chord between two grid vertices, from the angle
// between their normals: for an arc of angle theta over chord h the sagitta is
// (h / 2) tan(theta / 4).
float sagitta(const Vec3& a, const Vec3& b, const Vec3& na, const Vec3& nb) {
    float la = glm::length(na), lb = glm::length(nb);
    if (!(la > 0) || !(lb > 0)) return 0;
    float c = std::clamp(glm::dot(na, nb) / (la * lb), -1.0f, 1.0f);
    float theta = std::min(std::acos(c), 3.0f);
    return 0.5f * glm::length(b - a) * std::tan(0.25f * theta);
}

// One primitive's coarse triangles in object space, as its grids arrive.
struct CoarseMesh {
    std::vector<float> keyTimes;
    std::vector<std::vector<Vec3>> P;  // per deformation key
    std::vector<Vec3> N;
    std::vector<Vec2> uv;
    std::vector<raytrace::MeshVar> vars;
    std::vector<uint32_t> triangles;
    std::vector<Vec3> outward;  // unit geometric normal per vertex, as shading orients it
    float error = 0;    // object space
    float concave = 0;  // the largest sagitta of an edge that curves towards the outside
    size_t vertices() const { return P.empty() ? 0 : P[0].size(); }
};

class CoarseTessellation : public TessellationContext {
  public:
    CoarseTessellation(const PrimitiveContext& prim, const Camera& camera, const Mat4& toCamera,
                       float target, const TrimRegion* trim, bool flip)
        : prim_(prim), camera_(camera), toCamera_(toCamera), target_(target), trim_(trim),
          flip_(flip ? -1.0f : 1.0f),
          mpLength_(std::sqrt(std::max(prim.attrs->shadingRate, 1e-4f))) {}

    Vec3 toRaster(const Vec3& p) const override {
        Vec3 c = transformPoint(toCamera_, p);
        if (c.z < camera_.hither()) return Vec3(0, 0, c.z);
        return camera_.toRaster(c);
    }
    float hither() const override { return camera_.hither(); }
    float micropolygonLength() const override { return target_ > 0 ? target_ : mpLength_; }
    float measure(const Vec3* p, size_t n) const override {
        float length = 0;
        for (size_t i = 1; i < n; ++i) length += glm::length(p[i] - p[i - 1]);
        if (target_ > 0) return length;
        // The camera's rate where the camera sees it; elsewhere (behind the eye) the default
        // fraction of the primitive's size.
        float raster = TessellationContext::measure(p, n);
        return raster >= 0 ? raster : length / fallbackTarget * mpLength_;
    }
    int gridSize() const override { return 1024; }
    const Attributes& attributes() const override { return *prim_.attrs; }
    const PrimitiveContext& primitive() const override { return prim_; }
    void push(std::unique_ptr<Surface> s) override { stack_.push_back(std::move(s)); }
    void push(std::unique_ptr<DicedGrid> g) override { add(*g); }
    void push(std::vector<FramePrimitive> p) override {
        for (auto& f : p) expanded.push_back(std::move(f));
    }

    void run(std::vector<std::unique_ptr<Surface>> surfaces) {
        for (auto& s : surfaces) stack_.push_back(std::move(s));
        while (!stack_.empty()) {
            std::unique_ptr<Surface> s = std::move(stack_.back());
            stack_.pop_back();
            s->tessellate(*this);
        }
    }

    float fallbackTarget = 1;
    CoarseMesh mesh;
    std::vector<FramePrimitive> expanded;

  private:
    void add(const DicedGrid& g);

    const PrimitiveContext& prim_;
    const Camera& camera_;
    Mat4 toCamera_;
    float target_;
    const TrimRegion* trim_;
    float flip_;
    float mpLength_;
    std::vector<std::unique_ptr<Surface>> stack_;
};

void CoarseTessellation::add(const DicedGrid& g) {
    const size_t n = g.count();
    if (n == 0 || g.P.empty()) return;
    CoarseMesh& m = mesh;
    if (m.P.empty()) {
        m.keyTimes = g.keyTimes.empty() ? std::vector<float>{0.0f} : g.keyTimes;
        m.P.resize(std::max<size_t>(1, g.P.size()));
        auto var = [&](const char* name, int comps) {
            raytrace::MeshVar v;
            v.name = name;
            v.components = comps;
            m.vars.push_back(v);
        };
        if (g.s.size() == n) var("s", 1);
        if (g.t.size() == n) var("t", 1);
        if (g.Cs.size() == n) var("Cs", 3);
        if (g.Os.size() == n) var("Os", 3);
        for (const GridVar& v : g.vars)
            if (v.strings.empty()) var(v.name.c_str(), v.components);
    }
    const size_t base = m.vertices();
    // Deformation keys of every grid of a primitive agree; a mismatch keeps the first key.
    for (size_t k = 0; k < m.P.size(); ++k) {
        const std::vector<Vec3>& src = g.P[g.P.size() == m.P.size() ? k : 0];
        m.P[k].insert(m.P[k].end(), src.begin(), src.begin() + std::ptrdiff_t(n));
    }
    const std::vector<Vec3>& P = g.P[0];
    for (size_t i = 0; i < n; ++i) {
        Vec3 nn = g.hasN && g.N.size() == n ? g.N[i] : g.Ng[i];
        m.N.push_back(flip_ * nn);
        float l = glm::length(g.Ng[i]);
        m.outward.push_back(l > 0 ? flip_ * g.Ng[i] / l : Vec3(0.0f));
        m.uv.emplace_back(g.u.size() == n ? g.u[i] : 0.0f, g.v.size() == n ? g.v[i] : 0.0f);
    }
    for (raytrace::MeshVar& v : m.vars) {
        const float* src = nullptr;
        bool uniform = false;
        if (v.name == "s" && g.s.size() == n) src = g.s.data();
        else if (v.name == "t" && g.t.size() == n) src = g.t.data();
        else if (v.name == "Cs" && g.Cs.size() == n) src = &g.Cs[0].x;
        else if (v.name == "Os" && g.Os.size() == n) src = &g.Os[0].x;
        else
            for (const GridVar& gv : g.vars)
                if (gv.name == v.name && gv.components == v.components && !gv.values.empty()) {
                    src = gv.values.data();
                    uniform = gv.uniform;
                }
        const size_t c = size_t(v.components);
        for (size_t i = 0; i < n; ++i)
            for (size_t k = 0; k < c; ++k)
                v.values.push_back(src ? src[(uniform ? 0 : i) * c + k] : 0.0f);
    }
    const bool trimmed = trim_ && g.trimmable;
    for (int j = 0; j < g.nv; ++j)
        for (int i = 0; i < g.nu; ++i) {
            const size_t q = size_t(j) * size_t(g.nu) + size_t(i);
            if (!g.skip.empty() && g.skip[q]) continue;
            const size_t a = g.index(i, j), b = g.index(i + 1, j), c = g.index(i, j + 1),
                         d = g.index(i + 1, j + 1);
            if (trimmed) {
                float u = 0.25f * (g.u[a] + g.u[b] + g.u[c] + g.u[d]);
                float v = 0.25f * (g.v[a] + g.v[b] + g.v[c] + g.v[d]);
                if (trim_->trimmed(u, v)) continue;
            }
            const Vec3 *na = &g.Ng[a], *nb = &g.Ng[b], *nc = &g.Ng[c], *nd = &g.Ng[d];
            float err = 0;
            // Each edge's sagitta; edges whose normals turn towards each other (seen from the
            // outside) bend the surface below their chord: the coarse surface stands out.
            auto edge = [&](size_t x, size_t y, const Vec3& nx, const Vec3& ny) {
                float s = sagitta(P[x], P[y], nx, ny);
                err = std::max(err, s);
                if (flip_ * glm::dot(ny - nx, P[y] - P[x]) < 0) m.concave = std::max(m.concave, s);
            };
            edge(a, b, *na, *nb);
            edge(c, d, *nc, *nd);
            edge(a, c, *na, *nc);
            edge(b, d, *nb, *nd);
            edge(a, d, *na, *nd);
            // A non-planar quad: the diagonal split leaves its centre by a quarter of the twist,
            // measured across the quad (along the cross product of its diagonals). Within its
            // plane the split moves nothing off the surface: a planar quad that is not a
            // parallelogram (a triangle diced as a quad with two corners at one point) has
            // error 0.
            const Vec3 across = glm::cross(P[d] - P[a], P[c] - P[b]);
            const float al = glm::length(across);
            if (al > 0) err += 0.25f * std::fabs(glm::dot(P[b] + P[c] - P[a] - P[d], across / al));
            m.error = std::max(m.error, err);
            auto tri = [&](size_t x, size_t y, size_t z) {
                if (m.P.size() == 1 && glm::dot(glm::cross(P[y] - P[x], P[z] - P[x]),
                                                glm::cross(P[y] - P[x], P[z] - P[x])) == 0)
                    return;  // degenerate (collapsed edges at poles and transitions)
                m.triangles.push_back(uint32_t(base + x));
                m.triangles.push_back(uint32_t(base + y));
                m.triangles.push_back(uint32_t(base + z));
            };
            tri(a, b, d);
            tri(a, d, c);
        }
}

// Motion keys for Embree: equally spaced over the part of the shutter the keys cover.
struct KeyPlan {
    std::vector<float> times;  // shutter times
    float begin = 0, end = 1;  // normalised
};

KeyPlan planKeys(const std::vector<float>& deform, const MotionTransform* xf, float open,
                 float close) {
    KeyPlan plan;
    std::vector<float> all;
    if (deform.size() > 1) all.insert(all.end(), deform.begin(), deform.end());
    if (xf && xf->moving()) all.insert(all.end(), xf->times().begin(), xf->times().end());
    if (all.empty() || !(close > open)) {
        plan.times = {open};
        return plan;
    }
    std::sort(all.begin(), all.end());
    all.erase(std::unique(all.begin(), all.end()), all.end());
    float t0 = std::max(open, all.front()), t1 = std::min(close, all.back());
    if (!(t1 > t0)) {
        plan.times = {std::clamp(open, all.front(), all.back())};
        return plan;
    }
    std::vector<float> inside{t0};
    for (float t : all)
        if (t > t0 && t < t1) inside.push_back(t);
    inside.push_back(t1);
    bool even = true;
    const float step = (t1 - t0) / float(inside.size() - 1);
    for (size_t i = 0; i < inside.size(); ++i)
        even = even && std::fabs(inside[i] - (t0 + step * float(i))) <= 1e-4f * (t1 - t0);
    if (even) {
        plan.times = inside;
    } else {
        size_t count = std::min<size_t>(17, 2 * inside.size() - 1);
        for (size_t i = 0; i < count; ++i)
            plan.times.push_back(t0 + (t1 - t0) * float(i) / float(count - 1));
    }
    plan.begin = (t0 - open) / (close - open);
    plan.end = (t1 - open) / (close - open);
    return plan;
}

// Object-space positions at time t, between deformation keys.
void positionsAt(const CoarseMesh& m, float t, std::vector<Vec3>& out) {
    const auto& kt = m.keyTimes;
    if (m.P.size() <= 1 || kt.size() != m.P.size() || t <= kt.front()) {
        out = m.P.front();
        return;
    }
    if (t >= kt.back()) {
        out = m.P.back();
        return;
    }
    size_t k = size_t(std::upper_bound(kt.begin(), kt.end(), t) - kt.begin()) - 1;
    float f = (t - kt[k]) / (kt[k + 1] - kt[k]);
    out.resize(m.vertices());
    for (size_t i = 0; i < out.size(); ++i) out[i] = m.P[k][i] + (m.P[k + 1][i] - m.P[k][i]) * f;
}

float largestScale(const Mat4& m) {
    float s = 0;
    for (int c = 0; c < 3; ++c) s = std::max(s, glm::length(Vec3(m[c])));
    return s;
}

uint32_t maskOf(const Attributes& a) {
    return (a.visibleToTrace ? raytrace::kTraceRays : 0u) |
           (a.visibleToTrace && a.visibleToIndirect ? raytrace::kIndirectRays : 0u) |
           (a.visibleToTransmission ? raytrace::kTransmissionRays : 0u) |
           // Hair shadows what the camera sees, not the light the cache's rays bring back.
           (a.visibleToTransmission && !a.hair ? raytrace::kHitShadowRays : 0u);
}

// What one unit of work (a primitive, or the first of a set of instances) leaves behind.
struct Diced {
    std::shared_ptr<const PrimitiveContext> ctx;
    CoarseMesh mesh;
    Bound3 bound;  // object space
    std::vector<Diced> children;  // procedural expansions
};

void dice(const FramePrimitive& fp, const Camera& camera, const MotionTransform& worldToCamera,
          bool objectSpaceRate, Diced& out, int depth, float fraction = -1) {
    out.ctx = fp.context;
    const Attributes& attrs = *fp.context->attrs;
    const float open = camera.shutterOpen();
    Mat4 toCamera = worldToCamera.at(open) * fp.context->objectToWorld.at(open);
    EmitContext ectx;
    ectx.objectToCamera = toCamera;
    ectx.perspective = camera.perspective();
    std::vector<std::unique_ptr<Surface>> surfaces;
    fp.factory->emit(surfaces, ectx);
    for (const auto& s : surfaces) out.bound.extend(s->bound());
    const float diagonal = out.bound.diagonal();
    float target = (fraction >= 0 ? fraction : attrs.traceTessellation) * diagonal;
    if (!objectSpaceRate) target = 0;
    std::unique_ptr<TrimRegion> trim;
    if (attrs.trims && !attrs.trims->empty())
        trim = std::make_unique<TrimRegion>(*attrs.trims, attrs.trimSense != "outside");
    CoarseTessellation ctx(*fp.context, camera, toCamera, target > 0 ? target : 0.0f, trim.get(),
                           attrs.flipNormals());
    ctx.fallbackTarget = std::max(0.05f * diagonal, 1e-6f);
    ctx.run(std::move(surfaces));
    out.mesh = std::move(ctx.mesh);
    // Where the surface is concave its coarse chords stand outside it, and rays leaving the
    // fine surface, or passing it closely, meet them. Moving every vertex inwards by the
    // largest concave sagitta keeps the coarse surface inside the fine one (the same shift
    // for every vertex of the primitive: vertices that grids share stay shared, no cracks).
    CoarseMesh& m = out.mesh;
    if (m.concave > 0) {
        for (auto& key : m.P)
            for (size_t v = 0; v < key.size() && v < m.outward.size(); ++v)
                key[v] -= m.concave * m.outward[v];
        m.error += m.concave;
    }
    std::vector<Vec3>().swap(m.outward);
    if (depth < 64)
        for (const FramePrimitive& child : ctx.expanded) {
            if (!child.context) continue;
            if (!maskOf(*child.context->attrs) && !child.context->attrs->areaLight) continue;
            Diced d;
            dice(child, camera, worldToCamera, child.context->attrs->traceTessellation > 0, d,
                 depth + 1);
            out.children.push_back(std::move(d));
        }
}

// The raytrace mesh of a diced primitive: world space (`xf` given) or object space.
raytrace::Mesh toMesh(CoarseMesh& m, const MotionTransform* xf, float open, float close,
                      uint32_t user, uint32_t mask, const Attributes& attrs) {
    raytrace::Mesh out;
    KeyPlan plan = planKeys(m.keyTimes, xf, open, close);
    out.timeBegin = plan.begin;
    out.timeEnd = plan.end;
    std::vector<Vec3> obj;
    for (float t : plan.times) {
        positionsAt(m, t, obj);
        if (xf) {
            Mat4 w = xf->at(t);
            for (Vec3& p : obj) p = transformPoint(w, p);
        }
        out.P.push_back(obj);
    }
    if (xf) {
        Mat4 normalMatrix = glm::transpose(glm::inverse(xf->at(open)));
        for (Vec3& n : m.N) n = Vec3(normalMatrix * Vec4(n, 0.0f));
    }
    for (Vec3& n : m.N) {
        float l = glm::length(n);
        n = l > 0 ? n / l : Vec3(0.0f);
    }
    out.N = std::move(m.N);
    out.uv = std::move(m.uv);
    out.vars = std::move(m.vars);
    out.triangles = std::move(m.triangles);
    out.user = user;
    out.mask = mask;
    if (attrs.transmissionOs) out.opacity = glm::clamp(attrs.opacity, 0.0f, 1.0f);
    std::vector<std::vector<Vec3>>().swap(m.P);
    return out;
}

std::vector<Mat4> instanceKeys(const MotionTransform& xf, float open, float close, float& begin,
                               float& end) {
    KeyPlan plan = planKeys({}, &xf, open, close);
    begin = plan.begin;
    end = plan.end;
    std::vector<Mat4> keys;
    for (float t : plan.times) keys.push_back(xf.at(t));
    return keys;
}

// The emitting triangles of a world-space mesh at shutter open, added to an area light.
void addLightShape(LightShape& shape, const raytrace::Mesh& m, float offset) {
    const std::vector<Vec3>& P = m.P.front();
    for (size_t t = 0; t + 2 < m.triangles.size(); t += 3) {
        const uint32_t a = m.triangles[t], b = m.triangles[t + 1], c = m.triangles[t + 2];
        Vec3 n = glm::cross(P[b] - P[a], P[c] - P[a]);
        float twice = glm::length(n);
        if (!(twice > 0)) continue;
        n /= twice;
        if (!m.N.empty() && glm::dot(n, m.N[a] + m.N[b] + m.N[c]) < 0) n = -n;
        shape.P.insert(shape.P.end(), {P[a], P[b], P[c]});
        shape.N.push_back(n);
        shape.area += 0.5f * twice;
        shape.cdf.push_back(shape.area);
    }
    shape.offset = std::max(shape.offset, offset);
}

}  // namespace

void LightShape::finish() {
    const size_t steps = cdf.size();
    guide.resize(steps);
    for (size_t k = 0; k < steps; ++k) {
        const float target = float(k) / float(steps) * area;
        guide[k] = uint32_t(std::upper_bound(cdf.begin(), cdf.end(), target) - cdf.begin());
    }
}

void LightShape::sample(float u1, float u2, Vec3& p, Vec3& n) const {
    // Pick a triangle by area with u1, then reuse what is left of u1 inside it, so that a
    // stratified (u1, u2) stays stratified over the whole shape.
    float target = u1 * area;
    // The first triangle whose running area passes the target (upper_bound), found from the
    // guide's start for u1's step: the same triangle, in a step or two.
    const size_t count = cdf.size();
    size_t t = 0;
    if (!guide.empty()) {
        const size_t k = std::min(count - 1, size_t(std::max(0.0f, u1) * float(count)));
        t = std::min<size_t>(guide[k], count);
        while (t > 0 && cdf[t - 1] > target) --t;
        while (t < count && !(cdf[t] > target)) ++t;
    } else {
        t = size_t(std::upper_bound(cdf.begin(), cdf.end(), target) - cdf.begin());
    }
    t = std::min(t, cdf.size() - 1);
    float lo = t ? cdf[t - 1] : 0.0f, width = cdf[t] - lo;
    float v1 = width > 0 ? std::clamp((target - lo) / width, 0.0f, 1.0f) : 0.5f;
    float r = std::sqrt(v1);
    const Vec3 &a = P[3 * t], &b = P[3 * t + 1], &c = P[3 * t + 2];
    p = (1 - r) * a + r * (1 - u2) * b + r * u2 * c;
    n = N[t];
}

TraceDicing diceForTrace(const FramePrimitive& fp, const Camera& camera,
                         const MotionTransform& worldToCamera, float fraction) {
    Diced d;
    dice(fp, camera, worldToCamera, fraction > 0, d, 64, fraction);
    TraceDicing out;
    if (!d.mesh.P.empty()) out.P = std::move(d.mesh.P[0]);
    out.N = std::move(d.mesh.N);
    for (Vec3& n : out.N) {
        float l = glm::length(n);
        n = l > 0 ? n / l : Vec3(0.0f);
    }
    out.triangles = std::move(d.mesh.triangles);
    out.errorBound = d.mesh.error;
    return out;
}

TraceScene::TraceScene(const FrameScene& frame, const Camera& camera) {
    auto t0 = Clock::now();
    open_ = camera.shutterOpen();
    close_ = camera.shutterClose();
    worldToCamera_ = frame.worldToCamera.at(open_);
    cameraToWorld_ = glm::inverse(worldToCamera_);
    // Units of work: a primitive, or every instance of one factory (diced once, in object
    // space, when its rate does not depend on the camera and its orientation agrees).
    struct Work {
        std::vector<size_t> prims;  // indices into frame.primitives; the first is diced
        bool instanced = false;
    };
    std::vector<Work> work;
    std::map<std::tuple<const PrimitiveFactory*, float, bool>, size_t> byFactory;
    for (size_t i = 0; i < frame.primitives.size(); ++i) {
        const FramePrimitive& fp = frame.primitives[i];
        const Attributes& a = *fp.context->attrs;
        // Area lights' shapes are diced even when rays do not see them: they are sampled.
        if (!maskOf(a) && !a.areaLight) continue;
        auto key = std::make_tuple(fp.factory.get(), a.traceTessellation, a.flipNormals());
        const bool instanceable = a.traceTessellation > 0 && !a.transmissionOs;
        auto found = instanceable ? byFactory.find(key) : byFactory.end();
        if (found != byFactory.end()) {
            work[found->second].prims.push_back(i);
            work[found->second].instanced = true;
            continue;
        }
        if (instanceable) byFactory[key] = work.size();
        work.push_back(Work{{i}, false});
    }
    std::vector<Diced> diced(work.size());
    parallel::forEach(0, work.size(), [&](size_t w) {
        dice(frame.primitives[work[w].prims[0]], camera, frame.worldToCamera,
             frame.primitives[work[w].prims[0]].context->attrs->traceTessellation > 0, diced[w],
             0);
    });
    counts_.diceSeconds = std::chrono::duration<double>(Clock::now() - t0).count();

    // Offsets: the error bound in world units (the largest scale of the transformation),
    // the displacement bound, and a floor against rounding.
    auto offsetOf = [&](const Diced& d, const PrimitiveContext& ctx) {
        const Attributes& a = *ctx.attrs;
        auto it = a.values.find("trace:offset");
        if (it == a.values.end()) it = a.values.find("trace:bias");
        if (it != a.values.end() && !it->second.floats.empty()) return it->second.floats[0];
        float scale = largestScale(ctx.objectToWorld.at(open_));
        float error = d.mesh.error * scale;
        counts_.maxError = std::max(counts_.maxError, error);
        float disp = a.displacementBound * (a.displacementSpace == "object" ? scale : 1.0f);
        // "Slightly greater than the maximum distance between the original and coarse
        // geometry" (book §3.2.1).
        return std::max(error * 1.25f, kRelativeFloor * d.bound.diagonal() * scale) + disp;
    };
    // Meshes in frame order, so that hits and ids do not depend on the scheduling.
    std::function<void(Diced&)> addOne = [&](Diced& d) {
        uint32_t user = uint32_t(prims_.size());
        prims_.push_back(d.ctx);
        ++counts_.primitives;
        float off = offsetOf(d, *d.ctx);
        sources_[d.ctx.get()] = RaySource{off, user};
        fallbackOffset_ = std::max(fallbackOffset_, off);
        if (!d.mesh.triangles.empty()) {
            raytrace::Mesh m = toMesh(d.mesh, &d.ctx->objectToWorld, open_, close_, user,
                                      maskOf(*d.ctx->attrs), *d.ctx->attrs);
            m.errorBound = d.mesh.error * largestScale(d.ctx->objectToWorld.at(open_));
            if (d.ctx->attrs->areaLight) addLightShape(lightShapes_[d.ctx->attrs->areaLight.get()], m, off);
            scene_.add(std::move(m));
        }
        for (Diced& c : d.children) addOne(c);
    };
    for (size_t w = 0; w < work.size(); ++w) {
        Diced& d = diced[w];
        if (!work[w].instanced) {
            addOne(d);
            continue;
        }
        // Object-space prototype, one instance per primitive drawing it.
        std::vector<uint32_t> users;
        for (size_t p : work[w].prims) {
            const FramePrimitive& fp = frame.primitives[p];
            users.push_back(uint32_t(prims_.size()));
            prims_.push_back(fp.context);
            ++counts_.primitives;
            float off = offsetOf(d, *fp.context);
            sources_[fp.context.get()] = RaySource{off, users.back()};
            fallbackOffset_ = std::max(fallbackOffset_, off);
        }
        if (d.mesh.triangles.empty()) continue;
        raytrace::Mesh proto = toMesh(d.mesh, nullptr, open_, close_, users[0], raytrace::kAllRays,
                                      *d.ctx->attrs);
        std::vector<raytrace::Mesh> meshes;
        meshes.push_back(std::move(proto));
        uint32_t id = scene_.addPrototype(std::move(meshes));
        for (size_t k = 0; k < work[w].prims.size(); ++k) {
            const FramePrimitive& fp = frame.primitives[work[w].prims[k]];
            float begin = 0, end = 1;
            std::vector<Mat4> keys =
                instanceKeys(fp.context->objectToWorld, open_, close_, begin, end);
            scene_.addInstance(id, keys, begin, end, maskOf(*fp.context->attrs), users[k]);
        }
    }
    for (auto& [light, shape] : lightShapes_) shape.finish();
    scene_.commit();
    counts_.triangles = scene_.stats().triangles;
    counts_.instancedTriangles = scene_.stats().instancedTriangles;
    counts_.instances = scene_.stats().instances;
    counts_.buildSeconds = scene_.stats().buildSeconds;
}

float TraceScene::offsetFor(const PrimitiveContext* ctx) const { return sourceFor(ctx).offset; }

RaySource TraceScene::sourceFor(const PrimitiveContext* ctx) const {
    auto it = sources_.find(ctx);
    return it != sources_.end() ? it->second : RaySource{fallbackOffset_, raytrace::kNone};
}

float TraceScene::rayTime(float t) const {
    return close_ > open_ ? std::clamp((t - open_) / (close_ - open_), 0.0f, 1.0f) : 0.0f;
}

void TraceScene::report(Stats& st) const {
    st.add("trace.primitives", int64_t(counts_.primitives));
    st.add("trace.triangles", int64_t(counts_.triangles));
    st.add("trace.instances", int64_t(counts_.instances));
    st.add("trace.instanced_triangles", int64_t(counts_.instancedTriangles));
    st.add("trace.shadow_rays", int64_t(shadowRays.load()));
    st.add("trace.occlusion_rays", int64_t(occlusionRays.load()));
    st.add("trace.trace_rays", int64_t(traceRays.load()));
    st.add("time.trace_dice_s", counts_.diceSeconds);
    st.add("time.trace_build_s", counts_.buildSeconds);
}

}  // namespace reyes
