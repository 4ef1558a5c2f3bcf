#include "reyes/geometry/curves.h"

#include <algorithm>
#include <cmath>

#include "reyes/geometry/geometry.h"
#include "reyes/geometry/meshpatch.h"
#include "reyes/primvars.h"

namespace reyes {

namespace {

void weights4(const std::array<float, 16>& m, float t, float w[4], float dw[4]) {
    float T[4] = {t * t * t, t * t, t, 1}, dT[4] = {3 * t * t, 2 * t, 1, 0};
    for (int j = 0; j < 4; ++j) {
        w[j] = dw[j] = 0;
        for (int k = 0; k < 4; ++k) {
            w[j] += T[k] * m[size_t(4 * k + j)];
            dw[j] += dT[k] * m[size_t(4 * k + j)];
        }
    }
}

Vec3 perpendicular(const Vec3& t) {
    Vec3 a = std::fabs(t.x) < 0.9f ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    Vec3 c = glm::cross(t, a);
    float l = glm::length(c);
    return l > 0 ? c / l : Vec3(0, 0, 1);
}

struct Segment {
    int curve;
    int index;     // within its curve
    int segments;  // of its curve
    int cp[4];     // control point indices (2 used when linear)
    int var[2];    // varying indices at its ends
};

class CurveMesh : public FaceMesh {
  public:
    CurveMesh(std::shared_ptr<const CurvesInput> in, const EmitContext& ctx) : in_(std::move(in)) {
        keyTimes = in_->keyTimes;
        primvars = in_->primvars;
        Mat4 toObject = glm::inverse(ctx.objectToCamera);
        perspective_ = ctx.perspective;
        eye_ = transformPoint(toObject, Vec3(0.0f));
        viewDir_ = glm::normalize(transformVector(toObject, Vec3(0, 0, 1)));
        std::vector<Face> faces;
        int vertexBase = 0, varyingBase = 0, boundaryBase = 0;
        for (size_t c = 0; c < in_->nvertices.size(); ++c) {
            int n = in_->nvertices[c];
            int step = in_->cubic ? in_->vstep : 1;
            int segs = in_->cubic ? (in_->periodic ? n / step : (n - 4) / step + 1)
                                  : (in_->periodic ? n : n - 1);
            int nvary = in_->cubic ? segs + (in_->periodic ? 0 : 1) : n;
            int boundaries = in_->periodic ? segs : segs + 1;
            for (int s = 0; s < segs; ++s) {
                Segment g{int(c), s, segs, {}, {}};
                for (int k = 0; k < (in_->cubic ? 4 : 2); ++k)
                    g.cp[k] = vertexBase + (s * step + k) % n;
                g.var[0] = varyingBase + s % nvary;
                g.var[1] = varyingBase + (s + 1) % nvary;
                segments_.push_back(g);
                int b0 = boundaryBase + s, b1 = boundaryBase + (s + 1) % boundaries;
                faces.push_back(Face{{2 * b0, 2 * b0 + 1, 2 * b1, 2 * b1 + 1}});
            }
            vertexBase += n;
            varyingBase += nvary;
            boundaryBase += boundaries;
        }
        buildTopology(std::move(faces));
    }

    void centre(const Segment& g, float v, size_t key, Vec3& C, Vec3& T) const {
        const std::vector<Vec3>& X = in_->P[key];
        if (in_->cubic) {
            float w[4], dw[4];
            weights4(in_->vbasis, v, w, dw);
            C = T = Vec3(0.0f);
            for (int k = 0; k < 4; ++k) {
                C += w[k] * X[size_t(g.cp[k])];
                T += dw[k] * X[size_t(g.cp[k])];
            }
        } else {
            C = X[size_t(g.cp[0])] * (1 - v) + X[size_t(g.cp[1])] * v;
            T = X[size_t(g.cp[1])] - X[size_t(g.cp[0])];
        }
    }
    float width(const Segment& g, float v) const {
        if (in_->width.empty()) return in_->constantWidth;
        return in_->width[size_t(g.var[0])] * (1 - v) + in_->width[size_t(g.var[1])] * v;
    }

    void evalFace(int f, const Vec2& uv, size_t key, Vec3& P, Vec3* dPdu,
                  Vec3* dPdv) const override {
        const Segment& g = segments_[size_t(f)];
        Vec3 C, T;
        centre(g, uv.y, key, C, T);
        float w = width(g, uv.y);
        // The ribbon's width direction: across the curve, in the plane that faces the camera
        // (or that is normal to N).
        Vec3 facing;
        if (!in_->N.empty())
            facing = in_->N[size_t(g.var[0])] * (1 - uv.y) + in_->N[size_t(g.var[1])] * uv.y;
        else
            facing = perspective_ ? eye_ - C : -viewDir_;
        Vec3 side = glm::cross(T, facing);
        float l = glm::length(side);
        side = l > 0 ? side / l : perpendicular(T);
        P = C + (uv.x - 0.5f) * w * side;
        if (dPdu) *dPdu = w * side;
        if (dPdv) *dPdv = T;
    }

    Bound3 boundFace(int f, const Vec2& lo, const Vec2& hi, size_t key) const override {
        const Segment& g = segments_[size_t(f)];
        const std::vector<Vec3>& X = in_->P[key];
        Bound3 b;
        if (in_->cubic) {
            // Sample densely and pad: catmull-rom and other bases leave the control hull.
            Vec3 prev(0.0f);
            float pad = 0;
            for (int k = 0; k <= 16; ++k) {
                Vec3 C, T;
                centre(g, lo.y + (hi.y - lo.y) * float(k) / 16.0f, key, C, T);
                b.extend(C);
                if (k) pad = std::max(pad, glm::length(C - prev));
                prev = C;
            }
            b.pad(pad);
        } else {
            b.extend(X[size_t(g.cp[0])] * (1 - lo.y) + X[size_t(g.cp[1])] * lo.y);
            b.extend(X[size_t(g.cp[0])] * (1 - hi.y) + X[size_t(g.cp[1])] * hi.y);
        }
        b.pad(0.5f * std::max(width(g, lo.y), width(g, hi.y)) + 1e-6f * (1 + b.diagonal()));
        return b;
    }

    void stencilFace(int f, const Vec2& uv, Stencil& s) const override {
        const Segment& g = segments_[size_t(f)];
        s.uniform = g.curve;
        s.nVarying = s.nFaceVarying = 2;
        for (int k = 0; k < 2; ++k) {
            s.varying[k] = s.faceVarying[k] = g.var[k];
            s.varyingW[k] = s.faceVaryingW[k] = k == 0 ? 1 - uv.y : uv.y;
        }
        if (in_->cubic) {
            float w[4], dw[4];
            weights4(in_->vbasis, uv.y, w, dw);
            s.nVertex = 4;
            for (int k = 0; k < 4; ++k) {
                s.vertex[k] = g.cp[k];
                s.vertexW[k] = w[k];
            }
        } else {
            s.nVertex = 2;
            s.vertex[0] = g.cp[0];
            s.vertexW[0] = 1 - uv.y;
            s.vertex[1] = g.cp[1];
            s.vertexW[1] = uv.y;
        }
    }

    Vec2 surfaceUV(int f, const Vec2& uv) const override {
        // u across the width, v from 0 to 1 along the whole curve.
        const Segment& g = segments_[size_t(f)];
        return Vec2(uv.x, (float(g.index) + uv.y) / float(g.segments));
    }

  private:
    std::shared_ptr<const CurvesInput> in_;
    std::vector<Segment> segments_;
    bool perspective_ = true;
    Vec3 eye_{0.0f}, viewDir_{0, 0, 1};
};

class CurvesFactory : public PrimitiveFactory {
  public:
    explicit CurvesFactory(std::shared_ptr<const CurvesInput> in) : in_(std::move(in)) {}
    void emit(std::vector<std::unique_ptr<Surface>>& out, const EmitContext& ctx) const override {
        // The ribbons face this instance's camera, so the mesh is made per emit.
        std::make_shared<CurveMesh>(in_, ctx)->emit(out);
    }

  private:
    std::shared_ptr<const CurvesInput> in_;
};

// A run of points diced as one grid: each point a camera-facing quad between its own two
// columns (the micropolygon joining neighbours is skipped); the hider keeps the inscribed disk.
class PointsSurface : public Surface {
  public:
    PointsSurface(std::shared_ptr<const PointsInput> in, size_t first, size_t count, Vec3 right,
                  Vec3 up)
        : in_(std::move(in)), first_(first), count_(count), right_(right), up_(up) {}

    float radius(size_t i) const {
        return 0.5f * (in_->width.empty() ? in_->constantWidth : in_->width[i]);
    }

    Bound3 bound() const override {
        Bound3 b;
        for (const auto& P : in_->P)
            for (size_t i = first_; i < first_ + count_; ++i) {
                Bound3 p(P[i], P[i]);
                p.pad(radius(i));
                b.extend(p);
            }
        return b;
    }

    void tessellate(TessellationContext& ctx) const override {
        size_t maxPoints = size_t(std::max(1, (ctx.gridSize() + 1) / 2));
        if (count_ > maxPoints) {
            size_t half = count_ / 2;
            auto a = std::make_unique<PointsSurface>(in_, first_, half, right_, up_);
            auto b =
                std::make_unique<PointsSurface>(in_, first_ + half, count_ - half, right_, up_);
            a->depth = b->depth = depth + 1;
            ctx.push(std::move(a));
            ctx.push(std::move(b));
            return;
        }
        auto g = std::make_unique<DicedGrid>();
        g->nu = int(2 * count_ - 1);
        g->nv = 1;
        size_t n = g->count();
        g->keyTimes = in_->keyTimes;
        g->P.assign(in_->P.size(), std::vector<Vec3>(n));
        g->dPdu.resize(n);
        g->dPdv.resize(n);
        g->Ng.resize(n);
        g->u.resize(n);
        g->v.resize(n);
        g->disk.resize(n);
        g->skip.assign(size_t(g->nu), 0);
        for (size_t k = 0; k < in_->P.size(); ++k)
            for (size_t i = 0; i < count_; ++i) {
                size_t p = first_ + i;
                float r = radius(p);
                const Vec3& c = in_->P[k][p];
                for (int row = 0; row < 2; ++row)
                    for (int col = 0; col < 2; ++col) {
                        size_t idx = g->index(int(2 * i) + col, row);
                        g->P[k][idx] = c + (col ? r : -r) * right_ + (row ? r : -r) * up_;
                        if (k == 0) {
                            g->dPdu[idx] = 2 * r * right_;
                            g->dPdv[idx] = 2 * r * up_;
                            g->Ng[idx] = glm::cross(right_, up_);
                            g->u[idx] = float(col);
                            g->v[idx] = float(row);
                            g->disk[idx] = Vec2(col ? 1.0f : -1.0f, row ? 1.0f : -1.0f);
                        }
                    }
                if (i + 1 < count_) g->skip[2 * i + 1] = 1;
            }
        g->du = g->dv = 1;
        if (in_->primvars && !in_->primvars->empty()) {
            // Every corner of a point's quad takes the point's values.
            std::vector<Stencil> stencils(n);
            for (size_t i = 0; i < count_; ++i)
                for (int row = 0; row < 2; ++row)
                    for (int col = 0; col < 2; ++col) {
                        Stencil& s = stencils[g->index(int(2 * i) + col, row)];
                        s.uniform = 0;
                        s.nVarying = s.nFaceVarying = s.nVertex = 1;
                        s.varying[0] = s.faceVarying[0] = s.vertex[0] = int(first_ + i);
                        s.varyingW[0] = s.faceVaryingW[0] = s.vertexW[0] = 1;
                    }
            in_->primvars->apply(stencils, *g);
        }
        ctx.push(std::move(g));
    }

  private:
    std::shared_ptr<const PointsInput> in_;
    size_t first_, count_;
    Vec3 right_, up_;
};

class PointsFactory : public PrimitiveFactory {
  public:
    explicit PointsFactory(std::shared_ptr<const PointsInput> in) : in_(std::move(in)) {}
    void emit(std::vector<std::unique_ptr<Surface>>& out, const EmitContext& ctx) const override {
        // Camera axes in object space (unit length there: widths are object-space lengths).
        Mat4 toObject = glm::inverse(ctx.objectToCamera);
        Vec3 right = glm::normalize(transformVector(toObject, Vec3(1, 0, 0)));
        Vec3 up = glm::normalize(transformVector(toObject, Vec3(0, 1, 0)));
        if (!in_->P.empty() && !in_->P[0].empty())
            out.push_back(std::make_unique<PointsSurface>(in_, 0, in_->P[0].size(), right, up));
    }

  private:
    std::shared_ptr<const PointsInput> in_;
};

}  // namespace

std::shared_ptr<PrimitiveFactory> makeCurves(CurvesInput input) {
    return std::make_shared<CurvesFactory>(std::make_shared<const CurvesInput>(std::move(input)));
}

std::shared_ptr<PrimitiveFactory> makePoints(PointsInput input) {
    return std::make_shared<PointsFactory>(std::make_shared<const PointsInput>(std::move(input)));
}

// ---- The RIB request's builder (the geometry table's row, table.cpp).
// Curves (RISpec 3.2 §5.6): linear and cubic curves in the current vertical Basis. Curves are
// hair unless their indirect visibility is set (book §3.2.4): unseen by indirectdiffuse()'s
// rays, reading the cache at their roots.

namespace {

// Each hair's root and base normal for indirectdiffuse()'s "hairroot": given as "uniform point
// Proot" and "uniform normal Nroot", or the first vertex and the curve's N there (else its
// first segment's direction).
std::shared_ptr<Primvars> withRoots(std::shared_ptr<Primvars> primvars, const CurvesInput& in) {
    if (primvars->has("Proot") && primvars->has("Nroot")) return primvars;
    Primvars::Var proot, nroot;
    proot.name = "Proot";
    proot.decl.storage = StorageClass::Uniform;
    proot.decl.type = ParamType::Point;
    proot.size = 3;
    nroot = proot;
    nroot.name = "Nroot";
    nroot.decl.type = ParamType::Normal;
    const std::vector<Vec3>& P0 = in.P[0];
    size_t first = 0;
    for (int count : in.nvertices) {
        if (count <= 0 || first + size_t(count) > P0.size()) break;
        const Vec3 root = P0[first];
        Vec3 dir = first < in.N.size() ? in.N[first] : Vec3(0.0f);
        if (!(glm::dot(dir, dir) > 0) && count > 1) dir = P0[first + 1] - root;
        dir = glm::dot(dir, dir) > 0 ? glm::normalize(dir) : Vec3(0, 0, 1);
        proot.values.insert(proot.values.end(), {root.x, root.y, root.z});
        nroot.values.insert(nroot.values.end(), {dir.x, dir.y, dir.z});
        first += size_t(count);
    }
    auto out = std::make_shared<Primvars>(*primvars);
    if (!primvars->has("Proot")) out->vars.push_back(proot);
    if (!primvars->has("Nroot")) out->vars.push_back(nroot);
    return out;
}

}  // namespace

void buildCurves(GeometrySink& sink, const GeometrySamples& samples) {
    const ParamList& params = samples.first().params;
    auto floats = [&](const char* n) {
        const Param* p = params.find(n);
        return p && p->isFloat() ? p->floats : std::vector<float>();
    };
    sink.setLocation(samples.first().loc);
    const Attributes& attrs = sink.attributes();
    CurvesInput in;
    in.cubic = samples.arg("type").s == "cubic";
    in.nvertices = samples.arg("nvertices").ints;
    in.periodic = samples.arg("wrap").s == "periodic";
    in.vbasis = attrs.vbasis;
    in.vstep = attrs.vstep;
    in.P = samples.positions();
    in.keyTimes = samples.times();
    in.width = floats("width");
    in.constantWidth = params.getFloat("constantwidth", 1.0f);
    std::vector<float> n = floats("N");
    for (size_t i = 0; i + 2 < n.size(); i += 3) in.N.emplace_back(n[i], n[i + 1], n[i + 2]);
    in.primvars = withRoots(std::make_shared<Primvars>(params, sink.colorSamples()), in);
    // Hair unless the indirect visibility says otherwise.
    std::shared_ptr<Attributes> own;
    if (!attrs.indirectSet || !attrs.visibleToIndirect) {
        own = std::make_shared<Attributes>(attrs);
        if (!own->indirectSet) own->visibleToIndirect = false;
        if (!own->visibleToIndirect) own->hair = true;
    }
    sink.add(makeCurves(std::move(in)), own);
}

// ---- The RIB request's builder (the geometry table's row, table.cpp).
// Points (RISpec 3.2 §5.6): discs facing the camera, "width" or "constantwidth" across.

void buildPoints(GeometrySink& sink, const GeometrySamples& samples) {
    const ParamList& params = samples.first().params;
    PointsInput in;
    in.P = samples.positions();
    in.keyTimes = samples.times();
    const Param* width = params.find("width");
    if (width && width->isFloat()) in.width = width->floats;
    in.constantWidth = params.getFloat("constantwidth", 1.0f);
    in.primvars = std::make_shared<Primvars>(params, sink.colorSamples());
    sink.setLocation(samples.first().loc);
    sink.add(makePoints(std::move(in)));
}

}  // namespace reyes
