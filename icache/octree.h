// The multiple-reference octree of the irradiance cache (book §2.3.2, Algorithms 9-10): a
// record is referenced by every node its validity sphere overlaps at the depth where the
// nodes are about the sphere's size, so a lookup only walks from the root to the leaf that
// holds the query point. It grows (a larger root) as records arrive outside it.
//
// One writer at a time (the cache serialises insertions); any number of readers at the same
// time without a lock: nodes and reference blocks are never moved or freed while the tree
// lives, and each node publishes its reference count after the references (release/acquire).
//
// Speed: a lookup's cost is the walk and the sphere tests of the references on it (about 9
// nodes, 33 references for 2.4 records holding the point on the benchmark's floor). The
// walk carries each node's centre down in registers instead of loading it (one dependent
// load per level, not two), and a node's references are tested four at a time.
#pragma once

#include <algorithm>
#include <atomic>
#include <bit>
#include <cstdint>
#include <deque>
#include <type_traits>
#include <vector>

#include <glm/glm.hpp>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

namespace icache {

class Octree {
  public:
    /// A root cube centred on the origin, its half side `halfSize` rounded up to a power of
    /// two: every node's centre and size are then sums of powers of two, so a lookup that
    /// works out a child's centre from its parent's gets the very number stored in the child
    /// (also for a root that grew), and need not read it.
    explicit Octree(float halfSize = 1.0f);
    Octree(const Octree&) = delete;
    Octree& operator=(const Octree&) = delete;

    /// References record `id` from the nodes its sphere (centre, radius) overlaps.
    void insert(uint32_t id, const glm::vec3& centre, float radius);

    /// Calls f(id) for each record referenced on the way from the root to the leaf holding p
    /// (Algorithm 9) whose sphere, scaled by `scale` (at most 1: a query at a smaller radius
    /// than the one indexed), holds p. The spheres are kept beside the ids in the nodes, so
    /// records that do not reach p are never touched.
    template <class F>
    void lookup(const glm::vec3& p, F&& f, float scale = 1.0f) const;

    /// lookup() until f(id) returns true; true when one did.
    template <class F>
    bool lookupAny(const glm::vec3& p, F&& f, float scale = 1.0f) const;

    /// Calls f(id) (maybe more than once per id) for every record whose sphere, scaled by
    /// `scale` (at most 1), overlaps the sphere (centre, radius). Writer side only.
    template <class F>
    void overlapping(const glm::vec3& centre, float radius, F&& f, float scale = 1.0f) const;

    size_t nodeCount() const { return nodes_.size(); }
    size_t referenceCount() const { return references_; }

  private:
    // References in blocks of 16, coordinates apart (structure of arrays) so that a lookup
    // tests four spheres with one instruction.
    static constexpr uint32_t kBlock = 16;
    struct alignas(64) Block {
        float x[kBlock] = {}, y[kBlock] = {}, z[kBlock] = {}, radius2[kBlock] = {};
        uint32_t ids[kBlock] = {};
        std::atomic<Block*> next{nullptr};
    };
    /// Bit i set when the sphere in slot i (< count) holds p, its radius squared times scale2.
    static uint32_t holding(const Block& b, uint32_t count, const glm::vec3& p, float scale2);
    /// Bit i set when the sphere in slot i (< count), its radius squared times scale2,
    /// overlaps the sphere (c, r).
    static uint32_t overlappingIn(const Block& b, uint32_t count, const glm::vec3& c, float r,
                                  float scale2);
    // A lookup reads child, count and head; it carries the centre and size down itself.
    struct alignas(64) Node {
        std::atomic<Node*> child[8] = {};
        std::atomic<uint32_t> count{0};
        std::atomic<Block*> head{nullptr};
        glm::vec3 centre{0.0f};
        float half = 1;
        Block* tail = nullptr;  // writer only
    };

    Node* makeNode(const glm::vec3& centre, float half);
    void add(Node& n, uint32_t id, const glm::vec3& c, float r);
    void insertInto(Node& n, uint32_t id, const glm::vec3& c, float r, int depth);
    static int octant(const glm::vec3& centre, const glm::vec3& p) {
        return (p.x >= centre.x ? 1 : 0) | (p.y >= centre.y ? 2 : 0) | (p.z >= centre.z ? 4 : 0);
    }
    /// The octant of p, with (centre, half) moved to that child: the same arithmetic that
    /// made the child's centre (childCentre), so the walk need not read it from the node.
    static int descend(glm::vec3& centre, float& half, const glm::vec3& p) {
        const int o = octant(centre, p);
        half *= 0.5f;
        centre = childCentre(centre, half, o);
        return o;
    }
    static glm::vec3 childCentre(const glm::vec3& centre, float childHalf, int o) {
        return centre + glm::vec3(o & 1 ? childHalf : -childHalf, o & 2 ? childHalf : -childHalf,
                                  o & 4 ? childHalf : -childHalf);
    }
    /// Calls f(id) for the references of n whose bits test(block, slots) sets; when f returns
    /// bool, stops at the first true and returns true.
    template <class Test, class F>
    static bool forReferences(const Node& n, const Test& test, F& f);
    template <class F>
    void overlapsInto(const Node& n, const glm::vec3& c, float r, float scale2, F& f) const;

    std::atomic<Node*> root_{nullptr};
    std::deque<Node> nodes_;
    std::deque<Block> blocks_;
    size_t references_ = 0;
};

// Algorithm 10: does the sphere (c, r) overlap the box [lo, hi]?
inline bool sphereBoxOverlap(const glm::vec3& lo, const glm::vec3& hi, const glm::vec3& c, float r) {
    float d = 0;
    for (int i = 0; i < 3; ++i) {
        if (c[i] < lo[i]) d += (c[i] - lo[i]) * (c[i] - lo[i]);
        else if (c[i] > hi[i]) d += (c[i] - hi[i]) * (c[i] - hi[i]);
    }
    return d <= r * r;
}

inline uint32_t Octree::holding(const Block& b, uint32_t count, const glm::vec3& p, float scale2) {
    uint32_t mask = 0, i = 0;
#if defined(__SSE2__)
    // Only whole groups of four below count: the slots beyond it may be being written.
    const __m128 px = _mm_set1_ps(p.x), py = _mm_set1_ps(p.y), pz = _mm_set1_ps(p.z), s2 = _mm_set1_ps(scale2);
    for (; i + 4 <= count; i += 4) {
        const __m128 dx = _mm_sub_ps(px, _mm_load_ps(b.x + i)), dy = _mm_sub_ps(py, _mm_load_ps(b.y + i)),
                     dz = _mm_sub_ps(pz, _mm_load_ps(b.z + i));
        const __m128 d2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
        mask |= uint32_t(_mm_movemask_ps(_mm_cmple_ps(d2, _mm_mul_ps(_mm_load_ps(b.radius2 + i), s2)))) << i;
    }
#endif
    for (; i < count; ++i) {
        const float dx = p.x - b.x[i], dy = p.y - b.y[i], dz = p.z - b.z[i];
        if (dx * dx + dy * dy + dz * dz <= b.radius2[i] * scale2) mask |= 1u << i;
    }
    return mask;
}

inline uint32_t Octree::overlappingIn(const Block& b, uint32_t count, const glm::vec3& c, float r,
                                      float scale2) {
    // Two spheres overlap when their centres are within the sum of their radii: with the
    // slots' radii squared, d^2 <= r^2 + 2 r r_i + r_i^2, compared as d^2 - r^2 - r_i^2 <= 2 r r_i.
    uint32_t mask = 0, i = 0;
#if defined(__SSE2__)
    const __m128 cx = _mm_set1_ps(c.x), cy = _mm_set1_ps(c.y), cz = _mm_set1_ps(c.z),
                 rr = _mm_set1_ps(r), r2 = _mm_set1_ps(r * r), s2 = _mm_set1_ps(scale2);
    for (; i + 4 <= count; i += 4) {
        const __m128 dx = _mm_sub_ps(cx, _mm_load_ps(b.x + i)), dy = _mm_sub_ps(cy, _mm_load_ps(b.y + i)),
                     dz = _mm_sub_ps(cz, _mm_load_ps(b.z + i));
        const __m128 d2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
        const __m128 ri2 = _mm_mul_ps(_mm_load_ps(b.radius2 + i), s2);
        const __m128 lhs = _mm_sub_ps(_mm_sub_ps(d2, r2), ri2);
        const __m128 rhs = _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(2.0f), rr), _mm_sqrt_ps(ri2));
        mask |= uint32_t(_mm_movemask_ps(_mm_cmple_ps(lhs, rhs))) << i;
    }
#endif
    for (; i < count; ++i) {
        const float dx = c.x - b.x[i], dy = c.y - b.y[i], dz = c.z - b.z[i];
        const float d2 = dx * dx + dy * dy + dz * dz;
        const float ri2 = b.radius2[i] * scale2;
        if (d2 - r * r - ri2 <= 2.0f * r * std::sqrt(ri2)) mask |= 1u << i;
    }
    return mask;
}

template <class Test, class F>
bool Octree::forReferences(const Node& n, const Test& test, F& f) {
    uint32_t left = n.count.load(std::memory_order_acquire);
    for (const Block* b = n.head.load(std::memory_order_acquire); b && left;
         b = b->next.load(std::memory_order_acquire)) {
        const uint32_t here = std::min(left, kBlock);
        for (uint32_t m = test(*b, here); m; m &= m - 1) {
            if constexpr (std::is_same_v<decltype(f(0u)), bool>) {
                if (f(b->ids[std::countr_zero(m)])) return true;
            } else {
                f(b->ids[std::countr_zero(m)]);
            }
        }
        left -= here;
    }
    return false;
}

template <class F>
void Octree::lookup(const glm::vec3& p, F&& f, float scale) const {
    const float scale2 = std::min(scale, 1.0f) * std::min(scale, 1.0f);
    const Node* n = root_.load(std::memory_order_acquire);
    // Every sphere lies inside the root: outside it nothing holds p.
    glm::vec3 centre = n->centre;
    float half = n->half;
    if (std::abs(p.x - centre.x) > half || std::abs(p.y - centre.y) > half || std::abs(p.z - centre.z) > half)
        return;
    const auto holds = [&](const Block& b, uint32_t count) { return holding(b, count, p, scale2); };
    while (n) {
        forReferences(*n, holds, f);
        n = n->child[descend(centre, half, p)].load(std::memory_order_acquire);
    }
}

template <class F>
bool Octree::lookupAny(const glm::vec3& p, F&& f, float scale) const {
    const float scale2 = std::min(scale, 1.0f) * std::min(scale, 1.0f);
    const Node* n = root_.load(std::memory_order_acquire);
    glm::vec3 centre = n->centre;
    float half = n->half;
    if (std::abs(p.x - centre.x) > half || std::abs(p.y - centre.y) > half || std::abs(p.z - centre.z) > half)
        return false;
    const auto holds = [&](const Block& b, uint32_t count) { return holding(b, count, p, scale2); };
    while (n) {
        if (forReferences(*n, holds, f)) return true;
        n = n->child[descend(centre, half, p)].load(std::memory_order_acquire);
    }
    return false;
}

template <class F>
void Octree::overlapsInto(const Node& n, const glm::vec3& c, float r, float scale2, F& f) const {
    // A record referenced here overlaps the node, but the node may be much larger than the
    // sphere: its references' spheres are tested before f sees them.
    if (!sphereBoxOverlap(n.centre - glm::vec3(n.half), n.centre + glm::vec3(n.half), c, r)) return;
    forReferences(
        n, [&](const Block& b, uint32_t count) { return overlappingIn(b, count, c, r, scale2); },
        f);
    for (const auto& child : n.child)
        if (const Node* k = child.load(std::memory_order_acquire))
            overlapsInto(*k, c, r, scale2, f);
}

template <class F>
void Octree::overlapping(const glm::vec3& centre, float radius, F&& f, float scale) const {
    const float scale2 = std::min(scale, 1.0f) * std::min(scale, 1.0f);
    if (const Node* root = root_.load(std::memory_order_acquire))
        overlapsInto(*root, centre, radius, scale2, f);
}

}  // namespace icache
