#include "reyes/geometry/patches.h"

#include "reyes/geometry/geometry.h"
#include "reyes/primvars.h"

namespace reyes {

namespace {

using Basis = std::array<float, 16>;

// Weights of the four control values at t: [t^3 t^2 t 1] * M, and their t-derivative.
void weights(const Basis& m, float t, float w[4], float dw[4]) {
    float T[4] = {t * t * t, t * t, t, 1};
    float dT[4] = {3 * t * t, 2 * t, 1, 0};
    for (int j = 0; j < 4; ++j) {
        w[j] = 0;
        dw[j] = 0;
        for (int k = 0; k < 4; ++k) {
            w[j] += T[k] * m[size_t(4 * k + j)];
            dw[j] += dT[k] * m[size_t(4 * k + j)];
        }
    }
}

// The Bezier control values of one cubic (given in basis M) over [t0, t1]: B = Z^-1 S M G,
// where S re-expresses [t^3 t^2 t 1] over the sub-interval and Z is the Bezier basis.
void bezierOver(const Basis& m, float t0, float t1, float out[4][4]) {
    // Row-vector algebra: t = t0 + (t1 - t0) s, [t^3 t^2 t 1] = [s^3 s^2 s 1] S.
    double d = double(t1) - t0, a = t0;
    double S[4][4] = {{d * d * d, 0, 0, 0},
                      {3 * a * d * d, d * d, 0, 0},
                      {3 * a * a * d, 2 * a * d, d, 0},
                      {a * a * a, a * a, a, 1}};
    // Inverse of the Bezier basis matrix.
    const double Zi[4][4] = {
        {0, 0, 0, 1}, {0, 0, 1.0 / 3, 1}, {0, 1.0 / 3, 2.0 / 3, 1}, {1, 1, 1, 1}};
    double SM[4][4];
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            SM[i][j] = 0;
            for (int k = 0; k < 4; ++k) SM[i][j] += S[i][k] * m[size_t(4 * k + j)];
        }
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            double v = 0;
            for (int k = 0; k < 4; ++k) v += Zi[i][k] * SM[k][j];
            out[i][j] = float(v);
        }
}

const Basis kLinear = {0, 0, 0, 0, 0, 0, 0, 0, -1, 1, 0, 0, 1, 0, 0, 0};  // weights (1-t, t)

class PatchMesh : public FaceMesh {
  public:
    explicit PatchMesh(PatchMeshInput in) : in_(std::move(in)) {
        keyTimes = in_.keyTimes;
        primvars = in_.primvars;
        const int order = in_.bicubic ? 4 : 2;
        const int ustep = in_.bicubic ? in_.ustep : 1, vstep = in_.bicubic ? in_.vstep : 1;
        nup_ = in_.uperiodic ? in_.nu / ustep : (in_.nu - order) / ustep + 1;
        nvp_ = in_.vperiodic ? in_.nv / vstep : (in_.nv - order) / vstep + 1;
        std::vector<Face> faces;
        // Corner labels on the (nup+1) x (nvp+1) grid of patch corners, wrapping when periodic.
        auto label = [&](int i, int j) {
            if (in_.uperiodic) i %= nup_;
            if (in_.vperiodic) j %= nvp_;
            return j * (nup_ + 1) + i;
        };
        for (int pv = 0; pv < nvp_; ++pv)
            for (int pu = 0; pu < nup_; ++pu)
                faces.push_back(Face{
                    {label(pu, pv), label(pu + 1, pv), label(pu, pv + 1), label(pu + 1, pv + 1)}});
        buildTopology(std::move(faces));
    }

    void evalFace(int f, const Vec2& uv, size_t key, Vec3& P, Vec3* dPdu,
                  Vec3* dPdv) const override {
        int idx[16];
        int n = controls(f, idx);
        float wu[4], dwu[4], wv[4], dwv[4];
        weights(in_.bicubic ? in_.ubasis : kLinear, uv.x, wu, dwu);
        weights(in_.bicubic ? in_.vbasis : kLinear, uv.y, wv, dwv);
        const std::vector<Vec4>& C = in_.points[key];
        Vec4 X(0.0f), Xu(0.0f), Xv(0.0f);
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const Vec4& c = C[size_t(idx[j * n + i])];
                X += (wu[i] * wv[j]) * c;
                Xu += (dwu[i] * wv[j]) * c;
                Xv += (wu[i] * dwv[j]) * c;
            }
        float w = X.w != 0 ? X.w : 1.0f;
        P = Vec3(X) / w;
        // d(X/w) = (dX w - X dw) / w^2
        if (dPdu) *dPdu = (Vec3(Xu) * w - Vec3(X) * Xu.w) / (w * w);
        if (dPdv) *dPdv = (Vec3(Xv) * w - Vec3(X) * Xv.w) / (w * w);
    }

    Bound3 boundFace(int f, const Vec2& lo, const Vec2& hi, size_t key) const override {
        int idx[16];
        int n = controls(f, idx);
        const std::vector<Vec4>& C = in_.points[key];
        Bound3 b;
        if (n == 2) {
            // Bilinear: the sub-rectangle's corners.
            for (float v : {lo.y, hi.y})
                for (float u : {lo.x, hi.x}) {
                    Vec4 x = (1 - v) * ((1 - u) * C[size_t(idx[0])] + u * C[size_t(idx[1])]) +
                             v * ((1 - u) * C[size_t(idx[2])] + u * C[size_t(idx[3])]);
                    b.extend(Vec3(x) / (x.w != 0 ? x.w : 1.0f));
                }
        } else {
            // Bicubic: the Bezier control points of the sub-patch (convex hull property).
            float Bu[4][4], Bv[4][4];
            bezierOver(in_.ubasis, lo.x, hi.x, Bu);
            bezierOver(in_.vbasis, lo.y, hi.y, Bv);
            bool positive = true;
            for (int a = 0; a < 4; ++a)
                for (int c = 0; c < 4; ++c) {
                    Vec4 x(0.0f);
                    for (int j = 0; j < 4; ++j)
                        for (int i = 0; i < 4; ++i)
                            x += (Bu[c][i] * Bv[a][j]) * C[size_t(idx[j * 4 + i])];
                    if (!(x.w > 0)) positive = false;
                    b.extend(Vec3(x) / (x.w != 0 ? x.w : 1.0f));
                }
            if (!positive) {
                // Weights that are not all positive void the hull property: sample densely.
                b = Bound3();
                for (int j = 0; j <= 16; ++j)
                    for (int i = 0; i <= 16; ++i) {
                        Vec3 P;
                        evalFace(f,
                                 Vec2(lo.x + (hi.x - lo.x) * i / 16.0f,
                                      lo.y + (hi.y - lo.y) * j / 16.0f),
                                 key, P, nullptr, nullptr);
                        b.extend(P);
                    }
                b.pad(0.05f * b.diagonal());
            }
        }
        b.pad(1e-6f * (1 + b.diagonal()));
        return b;
    }

    void stencilFace(int f, const Vec2& uv, Stencil& s) const override {
        int pu = f % nup_, pv = f / nup_;
        s.uniform = f;
        // Varying (and facevarying): the patch corners on the varying grid.
        int vu = in_.bicubic ? nup_ + (in_.uperiodic ? 0 : 1) : in_.nu;
        int vv = in_.bicubic ? nvp_ + (in_.vperiodic ? 0 : 1) : in_.nv;
        auto vidx = [&](int i, int j) { return (j % vv) * vu + (i % vu); };
        float u = uv.x, v = uv.y;
        int corners[4] = {vidx(pu, pv), vidx(pu + 1, pv), vidx(pu, pv + 1), vidx(pu + 1, pv + 1)};
        float w[4] = {(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v};
        s.nVarying = s.nFaceVarying = 4;
        for (int k = 0; k < 4; ++k) {
            s.varying[k] = s.faceVarying[k] = corners[k];
            s.varyingW[k] = s.faceVaryingW[k] = w[k];
        }
        // Vertex: the control points with the surface's own weights.
        int idx[16];
        int n = controls(f, idx);
        float wu[4], dwu[4], wv[4], dwv[4];
        weights(in_.bicubic ? in_.ubasis : kLinear, u, wu, dwu);
        weights(in_.bicubic ? in_.vbasis : kLinear, v, wv, dwv);
        s.nVertex = n * n;
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                s.vertex[j * n + i] = idx[j * n + i];
                s.vertexW[j * n + i] = wu[i] * wv[j];
            }
    }

    Vec2 surfaceUV(int f, const Vec2& uv) const override {
        int pu = f % nup_, pv = f / nup_;
        return Vec2((float(pu) + uv.x) / float(nup_), (float(pv) + uv.y) / float(nvp_));
    }

  private:
    // Control point indices of face f, row by row (v outer); returns the order (2 or 4).
    int controls(int f, int idx[16]) const {
        int pu = f % nup_, pv = f / nup_;
        int n = in_.bicubic ? 4 : 2;
        int u0 = pu * (in_.bicubic ? in_.ustep : 1), v0 = pv * (in_.bicubic ? in_.vstep : 1);
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                int cu = (u0 + i) % in_.nu, cv = (v0 + j) % in_.nv;
                idx[j * n + i] = cv * in_.nu + cu;
            }
        return n;
    }

    PatchMeshInput in_;
    int nup_ = 0, nvp_ = 0;
};

}  // namespace

std::vector<Vec4> patchPoints(const ParamList& params, int nu, int nv) {
    std::vector<Vec4> pts;
    if (const Param* p = params.find("P")) {
        for (size_t i = 0; i + 2 < p->floats.size(); i += 3)
            pts.emplace_back(p->floats[i], p->floats[i + 1], p->floats[i + 2], 1.0f);
    } else if (const Param* pw = params.find("Pw")) {
        for (size_t i = 0; i + 3 < pw->floats.size(); i += 4)
            pts.emplace_back(pw->floats[i], pw->floats[i + 1], pw->floats[i + 2],
                             pw->floats[i + 3]);
    } else if (const Param* pz = params.find("Pz")) {
        // A height field over the unit square: x and y follow the control grid.
        for (int j = 0; j < nv; ++j)
            for (int i = 0; i < nu; ++i) {
                size_t k = size_t(j * nu + i);
                float z = k < pz->floats.size() ? pz->floats[k] : 0.0f;
                pts.emplace_back(nu > 1 ? float(i) / float(nu - 1) : 0.0f,
                                 nv > 1 ? float(j) / float(nv - 1) : 0.0f, z, 1.0f);
            }
    }
    return pts;
}

std::shared_ptr<PrimitiveFactory> makePatchMesh(PatchMeshInput input) {
    auto mesh = std::make_shared<PatchMesh>(std::move(input));
    return std::make_shared<FaceMeshFactory>(mesh);
}

// ---- The RIB request's builder (the geometry table's row, table.cpp).
// Patch and PatchMesh (RISpec 3.2 §5.2): bilinear and bicubic patch meshes in the current
// Basis, every sample's control points a key.

void buildPatchMesh(GeometrySink& sink, const GeometrySamples& samples) {
    const Request& first = samples.first();
    PatchMeshInput in;
    in.bicubic = samples.arg("type").s == "bicubic";
    if (samples.name() == "Patch") {
        in.nu = in.nv = in.bicubic ? 4 : 2;
    } else {
        in.nu = samples.arg("nu").i;
        in.uperiodic = samples.arg("uwrap").s == "periodic";
        in.nv = samples.arg("nv").i;
        in.vperiodic = samples.arg("vwrap").s == "periodic";
    }
    const Attributes& at = sink.attributes();
    in.ubasis = at.ubasis;
    in.vbasis = at.vbasis;
    in.ustep = at.ustep;
    in.vstep = at.vstep;
    for (const Request& r : samples.all()) in.points.push_back(patchPoints(r.params, in.nu, in.nv));
    in.keyTimes = samples.times();
    in.primvars = std::make_shared<Primvars>(first.params, sink.colorSamples());
    sink.setLocation(first.loc);
    sink.add(makePatchMesh(std::move(in)));
}

}  // namespace reyes
