#include "reyes/geometry/nurbs.h"

#include <algorithm>

#include "reyes/geometry/geometry.h"
#include "reyes/geometry/patches.h"
#include "reyes/primvars.h"

namespace reyes {

namespace {

// The knot span holding t (NURBS Book A2.1), for basis functions of `order` over `knots` with
// n control points.
int findSpan(int n, int order, const std::vector<float>& knots, float t) {
    int p = order - 1;
    if (t >= knots[size_t(n)]) return n - 1;
    if (t <= knots[size_t(p)]) return p;
    int lo = p, hi = n;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (t < knots[size_t(mid)])
            hi = mid;
        else
            lo = mid;
    }
    return lo;
}

// The non-zero basis functions N_{span-p..span}(t) and their derivatives (NURBS Book A2.3,
// first derivatives only).
void basis(int span, int order, const std::vector<float>& U, float t, float* N, float* dN) {
    const int p = order - 1;
    float ndu[16][16];
    float left[16], right[16];
    ndu[0][0] = 1;
    for (int j = 1; j <= p; ++j) {
        left[j] = t - U[size_t(span + 1 - j)];
        right[j] = U[size_t(span + j)] - t;
        float saved = 0;
        for (int r = 0; r < j; ++r) {
            ndu[j][r] = right[r + 1] + left[j - r];
            float temp = ndu[j][r] != 0 ? ndu[r][j - 1] / ndu[j][r] : 0.0f;
            ndu[r][j] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    for (int j = 0; j <= p; ++j) N[j] = ndu[j][p];
    for (int r = 0; r <= p; ++r) {
        float d = 0;
        if (p > 0) {
            if (r > 0 && ndu[p][r - 1] != 0) d += ndu[r - 1][p - 1] / ndu[p][r - 1];
            if (r < p && ndu[p][r] != 0) d -= ndu[r][p - 1] / ndu[p][r];
            d *= float(p);
        }
        dN[r] = d;
    }
}

class NuPatchSource : public PatchSource {
  public:
    explicit NuPatchSource(NuPatchInput in) : in_(std::move(in)) {
        keyTimes_ = in_.keyTimes;
        primvars = in_.primvars;
    }

    // Parameters: the patch domain is [0,1]^2, mapped onto [umin, umax] x [vmin, vmax].
    Vec2 param(const Vec2& uv) const {
        return Vec2(in_.umin + (in_.umax - in_.umin) * uv.x,
                    in_.vmin + (in_.vmax - in_.vmin) * uv.y);
    }

    void evaluate(const PatchPoint* pts, size_t n, size_t key, Vec3* P, Vec3* dPdu, Vec3* dPdv,
                  Vec3* Ng) const override {
        const std::vector<Vec4>& C = in_.points[key];
        float Nu[16], dNu[16], Nv[16], dNv[16];
        for (size_t i = 0; i < n; ++i) {
            Vec2 t = param(pts[i].uv);
            int su = findSpan(in_.nu, in_.uorder, in_.uknot, t.x);
            int sv = findSpan(in_.nv, in_.vorder, in_.vknot, t.y);
            basis(su, in_.uorder, in_.uknot, t.x, Nu, dNu);
            basis(sv, in_.vorder, in_.vknot, t.y, Nv, dNv);
            Vec4 X(0.0f), Xu(0.0f), Xv(0.0f);
            for (int b = 0; b < in_.vorder; ++b) {
                int row = sv - (in_.vorder - 1) + b;
                for (int a = 0; a < in_.uorder; ++a) {
                    const Vec4& c = C[size_t(row * in_.nu + su - (in_.uorder - 1) + a)];
                    X += (Nu[a] * Nv[b]) * c;
                    Xu += (dNu[a] * Nv[b]) * c;
                    Xv += (Nu[a] * dNv[b]) * c;
                }
            }
            float w = X.w != 0 ? X.w : 1.0f;
            P[i] = Vec3(X) / w;
            // Chain rule: d/d(patch u) = (umax - umin) d/du.
            Vec3 du = (Vec3(Xu) * w - Vec3(X) * Xu.w) / (w * w) * (in_.umax - in_.umin);
            Vec3 dv = (Vec3(Xv) * w - Vec3(X) * Xv.w) / (w * w) * (in_.vmax - in_.vmin);
            if (dPdu) dPdu[i] = du;
            if (dPdv) dPdv[i] = dv;
            if (Ng) Ng[i] = glm::cross(du, dv);
        }
    }

    Bound3 bound(const Vec2& lo, const Vec2& hi, size_t key) const override {
        // The control points of the spans the rectangle touches (convex hull property).
        Vec2 a = param(lo), b = param(hi);
        int u0 = findSpan(in_.nu, in_.uorder, in_.uknot, a.x) - (in_.uorder - 1);
        int u1 = findSpan(in_.nu, in_.uorder, in_.uknot, b.x);
        int v0 = findSpan(in_.nv, in_.vorder, in_.vknot, a.y) - (in_.vorder - 1);
        int v1 = findSpan(in_.nv, in_.vorder, in_.vknot, b.y);
        const std::vector<Vec4>& C = in_.points[key];
        Bound3 box;
        bool positive = true;
        for (int j = std::max(0, v0); j <= std::min(in_.nv - 1, v1); ++j)
            for (int i = std::max(0, u0); i <= std::min(in_.nu - 1, u1); ++i) {
                const Vec4& c = C[size_t(j * in_.nu + i)];
                if (!(c.w > 0)) positive = false;
                box.extend(Vec3(c) / (c.w != 0 ? c.w : 1.0f));
            }
        if (!positive) {
            // Non-positive weights void the hull property: all control points, generously.
            box = Bound3();
            for (const Vec4& c : C) box.extend(Vec3(c) / (c.w != 0 ? c.w : 1.0f));
            box.pad(0.1f * box.diagonal());
        }
        box.pad(1e-6f * (1 + box.diagonal()));
        return box;
    }

    void stencil(const PatchPoint& q, Stencil& s) const override {
        Vec2 t = param(q.uv);
        int su = findSpan(in_.nu, in_.uorder, in_.uknot, t.x);
        int sv = findSpan(in_.nv, in_.vorder, in_.vknot, t.y);
        int spanU = su - (in_.uorder - 1), spanV = sv - (in_.vorder - 1);
        int spansU = in_.nu - in_.uorder + 1;
        s.uniform = spanV * spansU + spanU;
        // Varying: bilinear over the span's corners on the (spans + 1) grid.
        float fu = (t.x - in_.uknot[size_t(su)]) /
                   std::max(1e-30f, in_.uknot[size_t(su + 1)] - in_.uknot[size_t(su)]);
        float fv = (t.y - in_.vknot[size_t(sv)]) /
                   std::max(1e-30f, in_.vknot[size_t(sv + 1)] - in_.vknot[size_t(sv)]);
        int gw = spansU + 1;
        int c[4] = {spanV * gw + spanU, spanV * gw + spanU + 1, (spanV + 1) * gw + spanU,
                    (spanV + 1) * gw + spanU + 1};
        float w[4] = {(1 - fu) * (1 - fv), fu * (1 - fv), (1 - fu) * fv, fu * fv};
        s.nVarying = s.nFaceVarying = 4;
        for (int k = 0; k < 4; ++k) {
            s.varying[k] = s.faceVarying[k] = c[k];
            s.varyingW[k] = s.faceVaryingW[k] = w[k];
        }
        // Vertex: the rational basis, when it fits the stencil.
        s.nVertex = 0;
        if (in_.uorder * in_.vorder > 20) return;
        float Nu[16], dNu[16], Nv[16], dNv[16];
        basis(su, in_.uorder, in_.uknot, t.x, Nu, dNu);
        basis(sv, in_.vorder, in_.vknot, t.y, Nv, dNv);
        const std::vector<Vec4>& C = in_.points[0];
        float W = 0;
        for (int b = 0; b < in_.vorder; ++b)
            for (int a = 0; a < in_.uorder; ++a) {
                int idx = (spanV + b) * in_.nu + spanU + a;
                float wgt = Nu[a] * Nv[b] * C[size_t(idx)].w;
                s.vertex[s.nVertex] = idx;
                s.vertexW[s.nVertex++] = wgt;
                W += wgt;
            }
        if (W != 0)
            for (int k = 0; k < s.nVertex; ++k) s.vertexW[k] /= W;
    }

    Vec2 surfaceUV(const Vec2& uv) const override { return param(uv); }
    bool trimmable() const override { return true; }

  private:
    NuPatchInput in_;
};

class NuPatchFactory : public PrimitiveFactory {
  public:
    explicit NuPatchFactory(std::shared_ptr<const PatchSource> s, std::vector<float> ucuts,
                            std::vector<float> vcuts)
        : source_(std::move(s)), u_(std::move(ucuts)), v_(std::move(vcuts)) {}
    void emit(std::vector<std::unique_ptr<Surface>>& out, const EmitContext&) const override {
        for (size_t j = 0; j + 1 < v_.size(); ++j)
            for (size_t i = 0; i + 1 < u_.size(); ++i)
                out.push_back(std::make_unique<Patch>(
                    source_, PatchDomain::rectangle(u_[i], u_[i + 1], v_[j], v_[j + 1])));
    }

  private:
    std::shared_ptr<const PatchSource> source_;
    std::vector<float> u_, v_;
};

// Patch cuts at the distinct knots inside [tmin, tmax], normalised to [0, 1], so that every
// patch is one polynomial span (closed NURBS then never dice into a degenerate strip).
std::vector<float> spanCuts(const std::vector<float>& knots, float tmin, float tmax) {
    std::vector<float> cuts{0.0f};
    for (float k : knots)
        if (k > tmin && k < tmax) {
            float c = (k - tmin) / (tmax - tmin);
            if (c > cuts.back()) cuts.push_back(c);
        }
    cuts.push_back(1.0f);
    return cuts;
}

}  // namespace

std::shared_ptr<PrimitiveFactory> makeNuPatch(NuPatchInput in) {
    std::vector<float> ucuts = spanCuts(in.uknot, in.umin, in.umax);
    std::vector<float> vcuts = spanCuts(in.vknot, in.vmin, in.vmax);
    auto source = std::make_shared<NuPatchSource>(std::move(in));
    return std::make_shared<NuPatchFactory>(std::move(source), std::move(ucuts), std::move(vcuts));
}

TrimRegion::TrimRegion(const TrimLoops& t, bool keepInside) : keepInside_(keepInside) {
    // Each loop: a sequence of NURBS curves in homogeneous (u, v, w), flattened finely.
    size_t curve = 0, knotAt = 0, pointAt = 0;
    for (int loopCurves : t.ncurves) {
        std::vector<Vec2> poly;
        for (int c = 0; c < loopCurves; ++c, ++curve) {
            int order = t.order[curve], n = t.n[curve];
            std::vector<float> knots(t.knot.begin() + long(knotAt),
                                     t.knot.begin() + long(knotAt) + n + order);
            float tmin = t.min[curve], tmax = t.max[curve];
            const int steps = 16 * std::max(1, n - order + 1);
            float N[16], dN[16];
            for (int k = 0; k <= steps; ++k) {
                float s = tmin + (tmax - tmin) * float(k) / float(steps);
                int span = findSpan(n, order, knots, s);
                basis(span, order, knots, s, N, dN);
                float x = 0, y = 0, w = 0;
                for (int a = 0; a < order; ++a) {
                    size_t i = pointAt + size_t(span - (order - 1) + a);
                    x += N[a] * t.u[i];
                    y += N[a] * t.v[i];
                    w += N[a] * t.w[i];
                }
                if (w != 0) poly.emplace_back(x / w, y / w);
            }
            knotAt += size_t(n + order);
            pointAt += size_t(n);
        }
        if (poly.size() >= 3) polygons_.push_back(std::move(poly));
    }
}

bool TrimRegion::trimmed(float u, float v) const {
    if (polygons_.empty()) return false;  // no loop to keep the inside of
    // Even-odd rule over all loops.
    bool in = false;
    for (const auto& poly : polygons_) {
        for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
            const Vec2 &a = poly[i], &b = poly[j];
            if ((a.y > v) != (b.y > v) && u < (b.x - a.x) * (v - a.y) / (b.y - a.y) + a.x) in = !in;
        }
    }
    return keepInside_ ? !in : in;
}

// ---- The RIB request's builder (the geometry table's row, table.cpp).
// NuPatch (RISpec 3.2 §5.2): a non-uniform rational B-spline patch, trimmed by the current
// TrimCurve.

void buildNuPatch(GeometrySink& sink, const GeometrySamples& samples) {
    const Request& first = samples.first();
    NuPatchInput in;
    in.nu = samples.arg("nu").i;
    in.uorder = samples.arg("uorder").i;
    in.uknot = samples.arg("uknot").floats;
    in.umin = samples.arg("umin").f;
    in.umax = samples.arg("umax").f;
    in.nv = samples.arg("nv").i;
    in.vorder = samples.arg("vorder").i;
    in.vknot = samples.arg("vknot").floats;
    in.vmin = samples.arg("vmin").f;
    in.vmax = samples.arg("vmax").f;
    if (in.uorder > 16 || in.vorder > 16) {
        sink.diagnostics().report(ErrorCode::Limit, Severity::Error, first.loc,
                                  "NuPatch: orders above 16 are not supported");
        return;
    }
    for (const Request& r : samples.all()) in.points.push_back(patchPoints(r.params, in.nu, in.nv));
    in.keyTimes = samples.times();
    in.primvars = std::make_shared<Primvars>(first.params, sink.colorSamples());
    sink.setLocation(first.loc);
    sink.add(makeNuPatch(std::move(in)));
}

}  // namespace reyes
