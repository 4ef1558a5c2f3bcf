// Blobby implicit surfaces (RISpec 3.2 §5.6, PRMan application note 31): the 0.5 iso-surface
// of a field built by a small program of primitive fields (constants, ellipsoids, segment
// blobs, repelling planes) and operators (add, multiply, maximum, minimum, subtract, divide,
// negate, identity).
//
// REYES-style: the primitive bounds itself by its fields' supports; when a bucket reaches it,
// it measures itself on screen and polygonises the iso-surface there (surface nets over a
// sparse lattice whose empty blocks are pruned by interval bounds of the field) into a quad
// mesh. The mesh's faces dice as bilinear patches whose points are then projected onto the
// iso-surface along the field's gradient, so the diced surface lies on the true surface and its
// normals are the field's, whatever the lattice's size; shared edges project the same points
// the same way, so the mesh stays crack-free.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "reyes/frame.h"
#include "reyes/math.h"
#include "reyes/primvars.h"

namespace reyes {

/// The field of one Blobby at one deformation key, in object space.
class BlobbyField {
  public:
    static constexpr float kThreshold = 0.5f;
    struct Interval {
        float lo = 0, hi = 0;
    };

    /// `code`, `floats` and `strings` as RiBlobby takes them (the parser has checked every
    /// index). What is not supported (user blobs, depth maps) is said in `warnings`.
    BlobbyField(const std::vector<int>& code, const std::vector<float>& floats,
                const std::vector<std::string>& strings, std::vector<std::string>* warnings);

    float value(const Vec3& p) const;
    /// The field and its gradient.
    float value(const Vec3& p, Vec3& gradient) const;
    /// Bounds of the field over a box (conservative).
    Interval range(const Bound3& box) const;
    /// The field at p where only the leaves listed in `active` (from activeLeaves) can be
    /// non-zero.
    float value(const Vec3& p, const std::vector<uint32_t>& active) const;
    /// The leaves that can be non-zero in `box`.
    void activeLeaves(const Bound3& box, std::vector<uint32_t>& active) const;

    /// Where p moves when the blobs move as in `other` (the same code at another key): each
    /// bounded leaf carries p as its matrix does, weighted by its field at p.
    Vec3 follow(const BlobbyField& other, const Vec3& p) const;

    /// A bounded leaf's object-to-blob matrix (false for constants, planes and plug-ins).
    bool leafToBlob(size_t leaf, Mat4& out) const;

    /// The leaves with a positive field at p, and their fields.
    void leafWeights(const Vec3& p, std::vector<std::pair<uint32_t, float>>& out) const;
    size_t leaves() const { return leaves_.size(); }
    /// The leaves that carry a Blobby's vertex and varying values when it has `nleaf`:
    /// every leaf, or without constants (and then AIR's plug-in blobs) where nleaf is fewer.
    std::vector<size_t> valuedLeaves(int nleaf) const;

    /// Union of the supports of the leaves with bounded support (ellipsoids, segments): the
    /// surface lies inside it.
    Bound3 bound() const { return bound_; }
    /// The smallest radius of a bounded leaf's own 0.5 surface (lattice cells must be about
    /// as small for no blob to fall between the samples).
    float smallestFeature() const { return smallest_; }

  private:
    enum class Op : uint8_t { Leaf, Add, Mul, Max, Min, Sub, Div, Neg, Id };
    enum class LeafKind : uint8_t { Constant, Ellipsoid, Segment, Plane, Absent, Plugin };
    struct Leaf {
        LeafKind kind = LeafKind::Absent;
        float c = 0;        // constant
        Mat4 toBlob{1.0f};  // object -> blob space
        Mat4 fromBlob{1.0f};
        glm::mat3 gradToObject{1.0f};  // transpose of toBlob's linear part
        float stretch = 1;             // bound of toBlob's linear part's norm
        Vec3 a{0.0f}, b{0.0f};         // segment ends (blob space)
        float invRadius2 = 1, invRadius = 1;
        float A = 0, B = 0, C = 1, D = 0;  // repelling plane
        Bound3 support;
    };
    struct Node {
        Op op = Op::Leaf;
        int leaf = -1;
        uint32_t first = 0, count = 0;            // operands_[first .. first+count)
        bool sparse = false;                      // a sum its own leaves add into directly
        uint32_t otherFirst = 0, otherCount = 0;  // a sparse sum's other operands
    };

    float leafValue(const Leaf& l, const Vec3& p, Vec3* gradient) const;
    bool meets(const Leaf& l, const Bound3& box) const;
    template <bool kGradient>
    float evaluate(const Vec3& p, const uint32_t* list, size_t count, Vec3* gradient) const;
    /// The leaves that can be non-zero at p (null: all of them).
    const std::vector<uint32_t>* nearby(const Vec3& p) const;
    void buildLeafGrid();
    Interval leafRange(const Leaf& l, const Bound3& box) const;

    std::vector<Leaf> leaves_;
    std::vector<Node> nodes_;
    std::vector<uint32_t> operands_;
    std::vector<uint32_t> leafNodes_, opNodes_;  // node of each leaf; operator nodes in order
    std::vector<int32_t> sumOfLeaf_;             // the sparse sum a leaf feeds, or -1
    std::vector<uint32_t> sparseSums_, denseLeafNodes_, allLeaves_;
    // A coarse grid over the bound listing the leaves whose support meets each cell.
    int gridN_ = 0;
    Bound3 gridBox_;
    Vec3 gridScale_{0.0f};
    std::vector<std::vector<uint32_t>> cells_;
    std::vector<uint32_t> unbounded_;
    Bound3 bound_;
    float smallest_ = kInfinity;
};

/// A Blobby as the scene gives it: one field program per deformation key (same code, floats
/// per key) and its primitive variables (vertex and varying: one value per leaf).
struct BlobbyInput {
    int nleaf = 0;
    std::vector<int> code;
    std::vector<std::vector<float>> floats;  ///< per key
    std::vector<std::string> strings;
    std::vector<float> keyTimes;
    std::shared_ptr<const Primvars> primvars;
};

std::shared_ptr<PrimitiveFactory> makeBlobby(BlobbyInput input, std::vector<std::string>& warnings);

/// The polygonisation of an iso-surface, for tests and tools: quads (cyclic corner order,
/// counter-clockwise seen from outside, where the field is below the threshold) over a lattice
/// of cells of size `cell` within `box`.
struct BlobbyMesh {
    std::vector<Vec3> P;
    std::vector<std::array<int, 4>> quads;
    size_t evaluated = 0;  ///< lattice points where the field was evaluated
};
BlobbyMesh polygonizeBlobby(const BlobbyField& field, const Bound3& box, float cell);

/// Moves p onto the iso-surface along the gradient (Newton steps of at most `maxStep`).
Vec3 projectToBlobby(const BlobbyField& field, Vec3 p, float maxStep);

}  // namespace reyes
