#include "reyes/geometry/subdiv.h"

#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/ptexIndices.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/far/topologyDescriptor.h>

#include <map>

#include "reyes/geometry/geometry.h"
#include "reyes/primvars.h"

namespace reyes {

namespace Far = OpenSubdiv::Far;
namespace Sdc = OpenSubdiv::Sdc;

namespace {

// A value OpenSubdiv's stencils can combine: `n` floats.
struct Values {
    float* v;
    int n;
    void Clear(void* = nullptr) {
        for (int i = 0; i < n; ++i) v[i] = 0;
    }
    void AddWithWeight(const Values& src, float w) {
        for (int i = 0; i < n; ++i) v[i] += w * src.v[i];
    }
};

// Every control value the patches read: the base values, then the refined and local points
// from `stencils` (factorised onto the base values).
std::vector<float> withRefinedPoints(const Far::StencilTable* stencils,
                                     const std::vector<float>& control, int n, size_t controls) {
    size_t extra = stencils ? size_t(stencils->GetNumStencils()) : 0;
    std::vector<float> all(control);
    all.resize((controls + extra) * size_t(n), 0.0f);
    if (extra == 0) return all;
    std::vector<Values> src(controls), dst(extra);
    for (size_t i = 0; i < controls; ++i) src[i] = Values{&all[i * size_t(n)], n};
    for (size_t i = 0; i < extra; ++i) dst[i] = Values{&all[(controls + i) * size_t(n)], n};
    stencils->UpdateValues(src.data(), dst.data());
    return all;
}

const char* const kSubdivTags[] = {"crease",
                                   "corner",
                                   "hole",
                                   "interpolateboundary",
                                   "facevaryinginterpolateboundary",
                                   "creasemethod",
                                   "facevaryingpropagatecorners"};

std::vector<std::string> unsupportedTags(const SubdivInput& in) {
    std::vector<std::string> out;
    for (const std::string& tag : in.tags) {
        bool known = false;
        for (const char* k : kSubdivTags) known = known || tag == k;
        if (!known) out.push_back("SubdivisionMesh: tag \"" + tag + "\" is not supported; ignored");
    }
    return out;
}

class SubdivMesh : public FaceMesh {
  public:
    bool build(const SubdivInput& in, std::string& error, std::vector<std::string>& warnings) {
        in_ = in;
        keyTimes = in_.keyTimes;
        loop_ = in_.scheme == "loop";
        Sdc::SchemeType type = loop_                      ? Sdc::SCHEME_LOOP
                               : in_.scheme == "bilinear" ? Sdc::SCHEME_BILINEAR
                                                          : Sdc::SCHEME_CATMARK;
        Sdc::Options options;
        // RISpec/PRMan: without "interpolateboundary" the boundary faces are not rendered.
        options.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_NONE);
        options.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_ALL);
        std::vector<int> creasePairs, corners, holes;
        std::vector<float> creaseWeights, cornerWeights;
        size_t ia = 0, fa = 0, sa = 0;
        size_t per = in_.hierarchical ? 3 : 2;
        for (size_t t = 0; t < in_.tags.size(); ++t) {
            int ni = in_.nargs[per * t], nf = in_.nargs[per * t + 1];
            int ns = in_.hierarchical ? in_.nargs[per * t + 2] : 0;
            const std::string& tag = in_.tags[t];
            const int* ints = in_.intargs.data() + ia;
            const float* floats = in_.floatargs.data() + fa;
            if (tag == "crease") {
                for (int k = 0; k + 1 < ni; ++k) {
                    creasePairs.push_back(ints[k]);
                    creasePairs.push_back(ints[k + 1]);
                    creaseWeights.push_back(nf == 1 ? floats[0] : floats[k]);
                }
            } else if (tag == "corner") {
                for (int k = 0; k < ni; ++k) {
                    corners.push_back(ints[k]);
                    cornerWeights.push_back(nf == 1 ? floats[0] : floats[k]);
                }
            } else if (tag == "hole") {
                holes.insert(holes.end(), ints, ints + ni);
            } else if (tag == "interpolateboundary") {
                int mode = ni > 0 ? ints[0] : 1;
                options.SetVtxBoundaryInterpolation(
                    mode == 2   ? Sdc::Options::VTX_BOUNDARY_EDGE_ONLY
                    : mode == 0 ? Sdc::Options::VTX_BOUNDARY_NONE
                                : Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
            } else if (tag == "facevaryinginterpolateboundary") {
                int mode = ni > 0 ? ints[0] : 1;
                options.SetFVarLinearInterpolation(mode == 0
                                                       ? Sdc::Options::FVAR_LINEAR_ALL
                                                       : Sdc::Options::FVAR_LINEAR_CORNERS_ONLY);
            } else if (tag == "creasemethod" && ns > 0) {
                if (in_.stringargs[sa] == "chaikin")
                    options.SetCreasingMethod(Sdc::Options::CREASE_CHAIKIN);
            } else if (tag == "facevaryingpropagatecorners") {
                // Legacy PRMan tag: the linear facevarying interpolation covers it.
            } else {
                (void)warnings;  // reported when the mesh was read (unsupportedTags)
            }
            ia += size_t(ni);
            fa += size_t(nf);
            sa += size_t(ns);
        }
        Far::TopologyDescriptor desc;
        nverts_ = int(in_.P[0].size());
        desc.numVertices = nverts_;
        desc.numFaces = int(in_.nverts.size());
        desc.numVertsPerFace = in_.nverts.data();
        desc.vertIndicesPerFace = in_.verts.data();
        desc.numCreases = int(creaseWeights.size());
        desc.creaseVertexIndexPairs = creasePairs.data();
        desc.creaseWeights = creaseWeights.data();
        desc.numCorners = int(corners.size());
        desc.cornerVertexIndices = corners.data();
        desc.cornerWeights = cornerWeights.data();
        desc.numHoles = int(holes.size());
        desc.holeIndices = holes.data();
        using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
        refiner_.reset(Factory::Create(desc, Factory::Options(type, options)));
        if (!refiner_) {
            error = "OpenSubdiv rejects this mesh (non-manifold or invalid topology)";
            return false;
        }
        Far::PatchTableFactory::Options po(4);
        po.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
        po.useInfSharpPatch = true;
        refiner_->RefineAdaptive(po.GetRefineAdaptiveOptions());
        table_.reset(Far::PatchTableFactory::Create(*refiner_, po));
        map_ = std::make_unique<Far::PatchMap>(*table_);
        // Patch control points are base vertices, refined vertices and end-cap local points:
        // stencils for the last two, in terms of the base vertices.
        Far::StencilTableFactory::Options so;
        so.generateIntermediateLevels = true;
        so.factorizeIntermediateLevels = true;
        so.generateOffsets = true;
        std::unique_ptr<const Far::StencilTable> refined(
            Far::StencilTableFactory::Create(*refiner_, so));
        if (const Far::StencilTable* local = table_->GetLocalPointStencilTable()) {
            stencils_.reset(Far::StencilTableFactory::AppendLocalPointStencilTable(
                *refiner_, refined.get(), local));
        } else {
            stencils_ = std::move(refined);
        }
        // Control points and local points, per key.
        for (const auto& P : in_.P) {
            std::vector<float> flat(P.size() * 3);
            for (size_t i = 0; i < P.size(); ++i)
                for (int c = 0; c < 3; ++c) flat[i * 3 + size_t(c)] = P[i][c];
            std::vector<float> all = withRefinedPoints(stencils_.get(), flat, 3, P.size());
            std::vector<Vec3> pts(all.size() / 3);
            for (size_t i = 0; i < pts.size(); ++i)
                pts[i] = Vec3(all[3 * i], all[3 * i + 1], all[3 * i + 2]);
            points_.push_back(std::move(pts));
        }
        buildFaces();
        buildPrimvars();
        // Evaluation needs only the patch table, its map and the points: the refiner and the
        // stencils go now (they are most of the memory).
        refiner_.reset();
        stencils_.reset();
        in_.P.clear();
        in_.P.shrink_to_fit();
        in_.primvars.reset();
        return true;
    }

    void evalFace(int f, const Vec2& uv, size_t key, Vec3& P, Vec3* dPdu,
                  Vec3* dPdv) const override {
        const PtexFace& pf = faces_[size_t(f)];
        float u = uv.x, v = uv.y;
        if (pf.triangle) u = uv.x * (1 - uv.y);  // the quad (s, t) folded onto the triangle
        const Far::PatchTable::PatchHandle* h = map_->FindPatch(pf.ptex, double(u), double(v));
        if (!h) {
            P = Vec3(0.0f);
            if (dPdu) *dPdu = Vec3(0.0f);
            if (dPdv) *dPdv = Vec3(0.0f);
            return;
        }
        float w[20], wu[20], wv[20];
        table_->EvaluateBasis(*h, u, v, w, wu, wv);
        Far::ConstIndexArray cvs = table_->GetPatchVertices(*h);
        const std::vector<Vec3>& X = points_[key];
        Vec3 p(0.0f), du(0.0f), dv(0.0f);
        for (int i = 0; i < cvs.size(); ++i) {
            const Vec3& x = X[size_t(cvs[i])];
            p += w[i] * x;
            du += wu[i] * x;
            dv += wv[i] * x;
        }
        P = p;
        if (pf.triangle) {
            // d/ds = (1-t) d/du, d/dt = -s d/du + d/dv
            Vec3 ds = du * (1 - uv.y), dt = -uv.x * du + dv;
            du = ds;
            dv = dt;
        }
        if (dPdu) *dPdu = du;
        if (dPdv) *dPdv = dv;
    }

    Bound3 boundFace(int f, const Vec2& lo, const Vec2& hi, size_t key) const override {
        const PtexFace& pf = faces_[size_t(f)];
        Vec2 l = lo, h = hi;
        if (pf.triangle) {
            // The quad rectangle folds into the triangle's [0,1] x [v0, v1] at most.
            l = Vec2(0, lo.y);
            h = Vec2(hi.x, hi.y);
        }
        Bound3 b;
        const std::vector<Vec3>& X = points_[key];
        // Every patch overlapping the rectangle: the convex hull of its control points.
        for (const PatchRef& p : pf.patches) {
            if (p.hi.x < l.x || p.lo.x > h.x || p.hi.y < l.y || p.lo.y > h.y) continue;
            Far::ConstIndexArray cvs = table_->GetPatchVertices(p.array, p.index);
            for (int i = 0; i < cvs.size(); ++i) b.extend(X[size_t(cvs[i])]);
        }
        b.pad(1e-6f * (1 + b.diagonal()));
        return b;
    }

    void stencilFace(int f, const Vec2& uv, Stencil& s) const override {
        const PtexFace& pf = faces_[size_t(f)];
        s.uniform = pf.baseFace;
        float u = uv.x, v = uv.y;
        float w[4] = {(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v};
        s.nVarying = s.nFaceVarying = 4;
        for (int k = 0; k < 4; ++k) {
            s.varying[k] = pf.varying[k];
            s.varyingW[k] = w[k];
            s.faceVarying[k] = pf.faceVarying[k];
            s.faceVaryingW[k] = w[k];
        }
        float pu = pf.triangle ? uv.x * (1 - uv.y) : u;
        const Far::PatchTable::PatchHandle* h = map_->FindPatch(pf.ptex, double(pu), double(v));
        s.nVertex = 0;
        if (!h) return;
        float wp[20], wu[20], wv[20];
        table_->EvaluateBasis(*h, pu, v, wp, wu, wv);
        Far::ConstIndexArray cvs = table_->GetPatchVertices(*h);
        s.nVertex = std::min(cvs.size(), 20);
        for (int i = 0; i < s.nVertex; ++i) {
            s.vertex[i] = cvs[i];
            s.vertexW[i] = wp[i];
        }
    }

    bool hasDefaultST() const override { return false; }

  private:
    struct PatchRef {
        int array, index;
        Vec2 lo, hi;
    };
    struct PtexFace {
        int ptex, baseFace;
        bool triangle;
        int varying[4], faceVarying[4];  // into the extended varying/facevarying arrays
        std::vector<PatchRef> patches;
    };

    void buildFaces() {
        const Far::TopologyLevel& base = refiner_->GetLevel(0);
        Far::PtexIndices ptex(*refiner_);
        int nedges = base.GetNumEdges();
        std::vector<Face> faces;
        int fvBase = 0;
        int extraFv = int(in_.verts.size());  // facevarying: edge midpoints and centres appended
        for (int f = 0; f < base.GetNumFaces(); ++f) {
            Far::ConstIndexArray fv = base.GetFaceVertices(f);
            Far::ConstIndexArray fe = base.GetFaceEdges(f);
            int n = fv.size();
            int first = ptex.GetFaceId(f);
            bool hole = base.IsFaceHole(f);
            if (loop_ || n == 4 || (in_.scheme == "bilinear" && n == 4)) {
                // One ptex face: its corners are the face's vertices.
                PtexFace p{first, f, loop_, {}, {}, {}};
                int c[4];
                if (loop_) {
                    c[0] = fv[0];
                    c[1] = fv[1];
                    c[2] = c[3] = fv[2];
                    int fvc[4] = {fvBase, fvBase + 1, fvBase + 2, fvBase + 2};
                    std::copy(fvc, fvc + 4, p.faceVarying);
                } else {
                    c[0] = fv[0];
                    c[1] = fv[1];
                    c[2] = fv[3];
                    c[3] = fv[2];
                    int fvc[4] = {fvBase, fvBase + 1, fvBase + 3, fvBase + 2};
                    std::copy(fvc, fvc + 4, p.faceVarying);
                }
                std::copy(c, c + 4, p.varying);
                if (!hole) {
                    faces_.push_back(std::move(p));
                    faces.push_back(Face{{c[0], c[1], c[2], c[3]}});
                }
            } else {
                // n ptex faces, one per corner: vertex k, the midpoint of edge (k, k+1), the
                // centre, the midpoint of edge (k-1, k).
                int centre = nverts_ + nedges + f;
                int fvCentre = extraFv + int(fvExtras_.size());
                fvExtras_.push_back({});
                for (int k = 0; k < n; ++k) fvExtras_.back().push_back(fvBase + k);
                for (int k = 0; k < n; ++k) {
                    int next = nverts_ + fe[k];
                    int prev = nverts_ + fe[(k + n - 1) % n];
                    PtexFace p{first + k, f, false, {}, {}, {}};
                    int c[4] = {fv[k], next, prev, centre};
                    std::copy(c, c + 4, p.varying);
                    // facevarying midpoints of this face's edges, appended
                    int fvNext = extraFv + int(fvExtras_.size());
                    fvExtras_.push_back({fvBase + k, fvBase + (k + 1) % n});
                    int fvPrev = extraFv + int(fvExtras_.size());
                    fvExtras_.push_back({fvBase + (k + n - 1) % n, fvBase + k});
                    int fvc[4] = {fvBase + k, fvNext, fvPrev, fvCentre};
                    std::copy(fvc, fvc + 4, p.faceVarying);
                    if (!hole) {
                        faces_.push_back(std::move(p));
                        faces.push_back(Face{{c[0], c[1], c[2], c[3]}});
                    }
                }
            }
            fvBase += n;
        }
        // Edge midpoints and centres as varying values: averages of the base vertices.
        varyingExtras_.resize(size_t(nedges) + size_t(base.GetNumFaces()));
        for (int e = 0; e < nedges; ++e) {
            Far::ConstIndexArray ev = base.GetEdgeVertices(e);
            varyingExtras_[size_t(e)] = {ev[0], ev[1]};
        }
        for (int f = 0; f < base.GetNumFaces(); ++f) {
            Far::ConstIndexArray fv = base.GetFaceVertices(f);
            varyingExtras_[size_t(nedges + f)].assign(fv.begin(), fv.end());
        }
        // Which patches cover each ptex face, and where.
        std::map<int, size_t> byPtex;
        for (size_t i = 0; i < faces_.size(); ++i) byPtex[faces_[i].ptex] = i;
        for (int a = 0; a < table_->GetNumPatchArrays(); ++a) {
            for (int p = 0; p < table_->GetNumPatches(a); ++p) {
                Far::PatchParam param = table_->GetPatchParam(a, p);
                auto it = byPtex.find(param.GetFaceId());
                if (it == byPtex.end()) continue;
                Vec2 lo{kInfinity}, hi{-kInfinity};
                const float corners[3][2] = {{0, 0}, {1, 0}, {0, 1}};
                const float quad[4][2] = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
                int count = faces_[it->second].triangle ? 3 : 4;
                for (int k = 0; k < count; ++k) {
                    float u = faces_[it->second].triangle ? corners[k][0] : quad[k][0];
                    float v = faces_[it->second].triangle ? corners[k][1] : quad[k][1];
                    if (faces_[it->second].triangle)
                        param.UnnormalizeTriangle(u, v);
                    else
                        param.Unnormalize(u, v);
                    lo = glm::min(lo, Vec2(u, v));
                    hi = glm::max(hi, Vec2(u, v));
                }
                faces_[it->second].patches.push_back(PatchRef{a, p, lo, hi});
            }
        }
        buildTopology(std::move(faces));
    }

    // Primitive variables with the values the faces' stencils reach: vertex values with the
    // local points, varying values with edge midpoints and face centres, facevarying values
    // with the midpoints and centres of n-sided faces.
    void buildPrimvars() {
        if (!in_.primvars) return;
        auto pv = std::make_shared<Primvars>(*in_.primvars);
        for (Primvars::Var& v : pv->vars) {
            if (!v.strings.empty()) continue;
            int n = v.size;
            auto average = [&](const std::vector<std::vector<int>>& extras) {
                size_t base = v.values.size() / size_t(n);
                v.values.resize((base + extras.size()) * size_t(n), 0.0f);
                for (size_t e = 0; e < extras.size(); ++e)
                    for (int idx : extras[e])
                        for (int c = 0; c < n; ++c)
                            v.values[(base + e) * size_t(n) + size_t(c)] +=
                                v.values[size_t(idx) * size_t(n) + size_t(c)] /
                                float(extras[e].size());
            };
            if (v.decl.storage == StorageClass::Vertex) {
                v.values = withRefinedPoints(stencils_.get(), v.values, n, size_t(nverts_));
            } else if (v.decl.storage == StorageClass::Varying) {
                average(varyingExtras_);
            } else if (v.decl.storage == StorageClass::FaceVarying ||
                       v.decl.storage == StorageClass::FaceVertex) {
                average(fvExtras_);
            }
        }
        primvars = pv;
    }

    SubdivInput in_;
    bool loop_ = false;
    int nverts_ = 0;
    std::unique_ptr<Far::TopologyRefiner> refiner_;
    std::unique_ptr<Far::PatchTable> table_;
    std::unique_ptr<Far::PatchMap> map_;
    std::unique_ptr<const Far::StencilTable> stencils_;
    std::vector<std::vector<Vec3>> points_;
    std::vector<PtexFace> faces_;
    std::vector<std::vector<int>> varyingExtras_, fvExtras_;
};

}  // namespace

namespace {

// Builds the OpenSubdiv tables only when a bucket first reaches the mesh's bound, in parallel
// with the other buckets, and lets them go once its last piece is diced (instances share one
// build while any of them is in flight).
class LazySubdivFactory : public PrimitiveFactory {
  public:
    LazySubdivFactory(SubdivInput input, Diagnostics* diag, SourceLoc loc)
        : input_(std::make_shared<const SubdivInput>(std::move(input))),
          diag_(diag),
          loc_(std::move(loc)) {
        // The limit surface lies in the hull of the control points (the weights are positive);
        // Gregory end caps may bulge a little, hence the margin.
        for (const auto& key : input_->P)
            for (const Vec3& p : key) bound_.extend(p);
        if (!bound_.empty()) bound_.pad(0.05f * glm::length(bound_.max - bound_.min));
    }
    bool bound(Bound3& out) const override {
        out = bound_;
        return true;
    }
    void emit(std::vector<std::unique_ptr<Surface>>& out, const EmitContext&) const override {
        std::shared_ptr<SubdivMesh> mesh;
        {
            std::lock_guard lock(mutex_);
            if (failed_) return;
            mesh = built_.lock();
            if (!mesh) {
                mesh = std::make_shared<SubdivMesh>();
                std::string error;
                std::vector<std::string> warnings;
                if (!mesh->build(*input_, error, warnings)) {
                    failed_ = true;
                    if (diag_)
                        diag_->report(ErrorCode::Consistency, Severity::Error, loc_,
                                      "SubdivisionMesh: " + error);
                    return;
                }
                built_ = mesh;
            }
        }
        mesh->emit(out);
    }

  private:
    std::shared_ptr<const SubdivInput> input_;
    Diagnostics* diag_;
    SourceLoc loc_;
    Bound3 bound_;
    mutable std::mutex mutex_;
    mutable std::weak_ptr<SubdivMesh> built_;
    mutable bool failed_ = false;
};

}  // namespace

std::shared_ptr<PrimitiveFactory> makeSubdivisionMesh(SubdivInput input, Diagnostics* diag,
                                                      SourceLoc loc,
                                                      std::vector<std::string>& warnings) {
    warnings = unsupportedTags(input);
    return std::make_shared<LazySubdivFactory>(std::move(input), diag, std::move(loc));
}

// ---- The RIB request's builder (the geometry table's row, table.cpp).
// SubdivisionMesh and HierarchicalSubdivisionMesh (RISpec 3.2 §5.5, PRMan's extension): the
// mesh and its tags, every sample's positions a key.

void buildSubdivisionMesh(GeometrySink& sink, const GeometrySamples& samples) {
    const Request& first = samples.first();
    SubdivInput in;
    in.scheme = samples.arg("scheme").s;
    in.nverts = samples.arg("nvertices").ints;
    in.verts = samples.arg("vertices").ints;
    in.tags = samples.arg("tags").strings;
    in.nargs = samples.arg("nargs").ints;
    in.intargs = samples.arg("intargs").ints;
    in.floatargs = samples.arg("floatargs").floats;
    in.hierarchical = samples.name() == "HierarchicalSubdivisionMesh";
    if (in.hierarchical) in.stringargs = samples.arg("stringargs").strings;
    in.P = samples.positions();
    in.keyTimes = samples.times();
    in.primvars = std::make_shared<Primvars>(first.params, sink.colorSamples());
    sink.setLocation(first.loc);
    std::vector<std::string> warnings;
    auto factory =
        makeSubdivisionMesh(std::move(in), &sink.diagnostics(), sink.location(), warnings);
    for (const std::string& w : warnings) sink.warnOnce(w);
    sink.add(std::move(factory));
}

}  // namespace reyes
