// Parametric patches and their crack-free split/dice (after DiagSplit, Fisher et al. 2009).
//
// A PatchSource is a surface with parameters (u, v): a quadric, a bicubic patch, a NURBS patch,
// a mesh face. A Patch is a quadrilateral region of its parameter space. Splitting decisions
// are made per edge, from the edge alone, and each edge's final tessellation is fixed once and
// inherited by the pieces of a split, so two patches that share an edge always put the same
// vertices on it: no T-junctions and no cracks. Shared vertices are evaluated from the same
// inputs by the same code (meshes route their shared edges and vertices through canonical
// evaluators), so they agree to the bit.
#pragma once

#include <memory>
#include <vector>

#include "reyes/primvars.h"
#include "reyes/surface.h"

namespace reyes {

/// A point of parameter space that may be shared with other patches: a mesh vertex, a point
/// on a mesh edge, or a plain (u, v).
struct PatchPoint {
    Vec2 uv{0.0f};
    int meshVertex = -1;  ///< >= 0: a vertex of the source mesh (canonical evaluation)
    int meshEdge = -1;    ///< >= 0: on this mesh edge at canonical parameter t
    float t = 0;
};

/// One side of a patch. It lies on a line: a mesh edge (canonical, shared across faces) or a
/// straight line in (u, v) from `a` (t = 0) to `b` (t = 1). The side runs from t = ta (at its
/// first corner) to t = tb. Once its tessellation is final it has vertices at
/// t(g) = fa + (fb - fa) * g / factor, for g from ga (first corner) to gb (second corner).
struct PatchEdge {
    Vec2 a{0.0f}, b{0.0f};
    int meshEdge = -1;
    float ta = 0, tb = 1;
    int factor = 0;  ///< 0: not final yet
    float fa = 0, fb = 1;
    int ga = 0, gb = 0;

    int segments() const { return ga < gb ? gb - ga : ga - gb; }
    /// The point at line parameter t (uv on the line; mesh edge and t kept for evaluation).
    PatchPoint pointAt(float t) const;
    /// Vertex g (a global index along a final edge).
    float paramOf(int g) const { return fa + (fb - fa) * (float(g) / float(factor)); }
};

/// Corners 0..3 are (u0,v0), (u1,v0), (u0,v1), (u1,v1) of the patch's own parameterisation;
/// edges 0..3 are top (0->1), bottom (2->3), left (0->2), right (1->3).
struct PatchDomain {
    PatchPoint corner[4];
    PatchEdge edge[4];
    /// The whole [u0,u1] x [v0,v1] rectangle as one patch.
    static PatchDomain rectangle(float u0, float u1, float v0, float v1);
};

/// A parametric surface that patches can be cut from.
class PatchSource {
  public:
    virtual ~PatchSource() = default;
    /// Deformation keys: their times (one key when the surface does not deform).
    const std::vector<float>& keyTimes() const { return keyTimes_; }
    size_t keys() const { return keyTimes_.size(); }

    /// Positions at `key`; at key 0 also the derivatives and the geometric normal (unnormalised,
    /// the direction of dPdu x dPdv; zero where degenerate). dPdu/dPdv/Ng may be null.
    virtual void evaluate(const PatchPoint* points, size_t n, size_t key, Vec3* P, Vec3* dPdu,
                          Vec3* dPdv, Vec3* Ng) const = 0;
    /// A conservative bound of the surface over the parameter rectangle, at `key`.
    virtual Bound3 bound(const Vec2& uvMin, const Vec2& uvMax, size_t key) const = 0;
    /// The primitive-variable stencil of a point of this surface.
    virtual void stencil(const PatchPoint& point, Stencil& out) const = 0;
    /// Texture coordinates used when the RIB gives none: true if the surface has defaults.
    virtual bool hasDefaultST() const { return true; }
    /// The (u, v) that shading sees at a point of the patch parameter space (patch meshes:
    /// the whole mesh's parameters).
    virtual Vec2 surfaceUV(const Vec2& uv) const { return uv; }
    /// Trim curves apply (NuPatch only).
    virtual bool trimmable() const { return false; }

    std::shared_ptr<const Primvars> primvars;

  protected:
    std::vector<float> keyTimes_{0.0f};
};

/// A region of a PatchSource, split and diced as the header comment says.
class Patch : public Surface {
  public:
    Patch(std::shared_ptr<const PatchSource> source, const PatchDomain& domain);
    Bound3 bound() const override;
    void tessellate(TessellationContext& ctx) const override;

    const PatchDomain& domain() const { return domain_; }

  private:
    void dice(TessellationContext& ctx, const int factors[4]) const;
    void split(TessellationContext& ctx, bool acrossU, const int factors[4]) const;

    std::shared_ptr<const PatchSource> source_;
    PatchDomain domain_;
};

/// The tessellation factor of an edge: raster length over the micropolygon length, at least 1;
/// `kNotFinal` when the edge crosses the eye plane or needs more than `maxFactor` segments.
constexpr int kNotFinal = 0x7fffffff;
int edgeFactor(const PatchSource& source, const PatchEdge& edge, const TessellationContext& ctx,
               int maxFactor);

}  // namespace reyes
