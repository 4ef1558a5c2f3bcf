#include "reyes/geometry/meshpatch.h"

#include <map>

namespace reyes {

// One face as a patch source: shared corners and edges are evaluated through their owners.
class FaceSource : public PatchSource {
  public:
    FaceSource(std::shared_ptr<const FaceMesh> mesh, int face)
        : mesh_(std::move(mesh)), face_(face) {
        keyTimes_ = mesh_->keyTimes;
        primvars = mesh_->primvars;
    }

    void evaluate(const PatchPoint* pts, size_t n, size_t key, Vec3* P, Vec3* dPdu, Vec3* dPdv,
                  Vec3* Ng) const override {
        for (size_t i = 0; i < n; ++i) {
            const PatchPoint& q = pts[i];
            // Derivatives always from this face (shading), positions from the owner.
            Vec3 du, dv;
            bool wantD = dPdu || dPdv || Ng;
            if (q.meshVertex >= 0 || q.meshEdge >= 0) {
                const FaceMesh::Owner& o = q.meshVertex >= 0
                                               ? mesh_->cornerOwner_[size_t(q.meshVertex)]
                                               : mesh_->edgeOwner_[size_t(q.meshEdge)];
                Vec2 uv = q.meshVertex >= 0 ? o.uv0 : o.uv0 + (o.uv1 - o.uv0) * q.t;
                mesh_->evalFace(o.face, uv, key, P[i], nullptr, nullptr);
                if (wantD) {
                    Vec3 unused;
                    mesh_->evalFace(face_, q.uv, key, unused, &du, &dv);
                }
            } else {
                mesh_->evalFace(face_, q.uv, key, P[i], wantD ? &du : nullptr,
                                wantD ? &dv : nullptr);
            }
            if (dPdu) dPdu[i] = du;
            if (dPdv) dPdv[i] = dv;
            if (Ng) Ng[i] = glm::cross(du, dv);
        }
    }
    Bound3 bound(const Vec2& lo, const Vec2& hi, size_t key) const override {
        return mesh_->boundFace(face_, lo, hi, key);
    }
    void stencil(const PatchPoint& q, Stencil& s) const override {
        mesh_->stencilFace(face_, q.uv, s);
    }
    bool hasDefaultST() const override { return mesh_->hasDefaultST(); }
    Vec2 surfaceUV(const Vec2& uv) const override { return mesh_->surfaceUV(face_, uv); }

  private:
    std::shared_ptr<const FaceMesh> mesh_;
    int face_;
};

void FaceMesh::buildTopology(std::vector<Face> faces) {
    faces_ = std::move(faces);
    static const Vec2 local[4] = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
    static const int sides[4][2] = {{0, 1}, {2, 3}, {0, 2}, {1, 3}};
    int maxLabel = -1;
    for (const Face& f : faces_)
        for (int c : f.corner) maxLabel = std::max(maxLabel, c);
    cornerOwner_.assign(size_t(maxLabel + 1), Owner{-1, {}, {}});
    std::map<std::pair<int, int>, int> edgeIds;
    std::vector<std::array<int, 4>> faceEdges(faces_.size());
    for (size_t f = 0; f < faces_.size(); ++f) {
        const Face& face = faces_[f];
        for (int c = 0; c < 4; ++c) {
            Owner& o = cornerOwner_[size_t(face.corner[c])];
            if (o.face < 0) o = Owner{int(f), local[c], local[c]};  // the first face owns it
        }
        for (int e = 0; e < 4; ++e) {
            int a = face.corner[sides[e][0]], b = face.corner[sides[e][1]];
            if (a == b) {
                faceEdges[f][size_t(e)] = -1;
                continue;
            }
            std::pair<int, int> key(std::min(a, b), std::max(a, b));
            auto it = edgeIds.find(key);
            if (it == edgeIds.end()) {
                int id = int(edgeOwner_.size());
                bool forward = a < b;
                Vec2 u0 = local[sides[e][forward ? 0 : 1]], u1 = local[sides[e][forward ? 1 : 0]];
                edgeOwner_.push_back(Owner{int(f), u0, u1});
                it = edgeIds.emplace(key, id).first;
            }
            faceEdges[f][size_t(e)] = it->second;
        }
    }
    // The patch domains: corners are shared labels, sides shared edges.
    for (size_t f = 0; f < faces_.size(); ++f) {
        const Face& face = faces_[f];
        PatchDomain d = PatchDomain::rectangle(0, 1, 0, 1);
        for (int c = 0; c < 4; ++c) d.corner[c].meshVertex = face.corner[c];
        for (int e = 0; e < 4; ++e) {
            int id = faceEdges[f][size_t(e)];
            if (id < 0) continue;  // a collapsed side (a point)
            int a = face.corner[sides[e][0]], b = face.corner[sides[e][1]];
            bool forward = a < b;
            PatchEdge& edge = d.edge[e];
            edge.meshEdge = id;
            edge.a = forward ? local[sides[e][0]] : local[sides[e][1]];
            edge.b = forward ? local[sides[e][1]] : local[sides[e][0]];
            edge.ta = forward ? 0.0f : 1.0f;
            edge.tb = forward ? 1.0f : 0.0f;
        }
        domains_.push_back(d);
    }
}

void FaceMesh::emit(std::vector<std::unique_ptr<Surface>>& out) const {
    // Sources are made here, not kept: a mesh holding its faces' sources would own itself.
    auto self = shared_from_this();
    for (size_t f = 0; f < domains_.size(); ++f)
        out.push_back(
            std::make_unique<Patch>(std::make_shared<FaceSource>(self, int(f)), domains_[f]));
}

}  // namespace reyes
