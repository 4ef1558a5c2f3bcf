// Surfaces made of many parametric faces that share edges and corners: patch meshes,
// subdivision surfaces (one face per ptex face), curve ribbons. Every shared corner and edge
// is evaluated by one owner face, whatever face asks, so neighbours agree to the bit and never
// crack.
#pragma once

#include <memory>
#include <vector>

#include "reyes/frame.h"
#include "reyes/geometry/patch.h"

namespace reyes {

class FaceMesh : public std::enable_shared_from_this<FaceMesh> {
  public:
    virtual ~FaceMesh() = default;

    /// A face: four corner labels (shared corners have equal labels) in patch corner order
    /// (u0v0, u1v0, u0v1, u1v1), each at local (u, v) (0,0), (1,0), (0,1), (1,1).
    struct Face {
        int corner[4];
    };

    /// Position (object space, at `key`) and derivatives of face `f` at local (u, v).
    virtual void evalFace(int f, const Vec2& uv, size_t key, Vec3& P, Vec3* dPdu,
                          Vec3* dPdv) const = 0;
    /// A conservative bound of face `f` over a local (u, v) rectangle, at `key`.
    virtual Bound3 boundFace(int f, const Vec2& lo, const Vec2& hi, size_t key) const = 0;
    /// Primitive-variable stencil of face `f` at local (u, v).
    virtual void stencilFace(int f, const Vec2& uv, Stencil& s) const = 0;
    virtual bool hasDefaultST() const { return true; }
    /// The (u, v) shading sees at local (u, v) of face `f`.
    virtual Vec2 surfaceUV(int f, const Vec2& uv) const { return uv; }

    /// Builds shared corners and edges from `faces`; call once after the faces are known.
    void buildTopology(std::vector<Face> faces);
    size_t faceCount() const { return faces_.size(); }

    /// The patches of every face, for a PrimitiveFactory to emit.
    void emit(std::vector<std::unique_ptr<Surface>>& out) const;

    std::shared_ptr<const Primvars> primvars;
    std::vector<float> keyTimes{0.0f};

  private:
    friend class FaceSource;
    struct Owner {
        int face;
        Vec2 uv0, uv1;  // edges: local endpoints at t = 0 and 1; corners: uv0
    };
    std::vector<Face> faces_;
    std::vector<Owner> cornerOwner_;  // by corner label
    std::vector<Owner> edgeOwner_;    // by edge id
    std::vector<PatchDomain> domains_;
};

/// Emits a FaceMesh's patches.
class FaceMeshFactory : public PrimitiveFactory {
  public:
    explicit FaceMeshFactory(std::shared_ptr<FaceMesh> mesh) : mesh_(std::move(mesh)) {}
    void emit(std::vector<std::unique_ptr<Surface>>& out, const EmitContext&) const override {
        mesh_->emit(out);
    }

  private:
    std::shared_ptr<FaceMesh> mesh_;
};

}  // namespace reyes
