// The multiple-reference octree of the irradiance cache (book §2.3.2, Algorithms 9-10): a
// record is referenced by every node its validity sphere overlaps at the depth where the
// nodes are about the sphere's size, so a lookup only walks from the root to the leaf that
// holds the query point. It grows (a larger root) as records arrive outside it.
//
// One writer at a time (the cache serialises insertions); any number of readers at the same
// time without a lock: nodes and reference blocks are never moved or freed while the tree
// lives, and each node publishes its reference count after the references (release/acquire).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <deque>
#include <vector>

#include <glm/glm.hpp>

namespace icache {

class Octree {
  public:
    explicit Octree(const glm::vec3& centre = glm::vec3(0.0f), float halfSize = 1.0f);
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

    /// Calls f(id) (maybe more than once per id) for the records of every node a sphere
    /// overlaps: a superset of the records whose spheres overlap it. Writer side only.
    template <class F>
    void overlapping(const glm::vec3& centre, float radius, F&& f) const;

    size_t nodeCount() const { return nodes_.size(); }
    size_t referenceCount() const { return references_; }

  private:
    static constexpr int kBlock = 14;
    struct Block {
        uint32_t ids[kBlock];
        glm::vec4 spheres[kBlock];  // centre, radius squared
        std::atomic<Block*> next{nullptr};
    };
    struct Node {
        glm::vec3 centre{0.0f};
        float half = 1;
        std::atomic<Node*> child[8] = {};
        std::atomic<uint32_t> count{0};
        std::atomic<Block*> head{nullptr};
        Block* tail = nullptr;  // writer only
    };

    Node* makeNode(const glm::vec3& centre, float half);
    void add(Node& n, uint32_t id, const glm::vec3& c, float r);
    void insertInto(Node& n, uint32_t id, const glm::vec3& c, float r, int depth);
    static int octant(const Node& n, const glm::vec3& p) {
        return (p.x >= n.centre.x ? 1 : 0) | (p.y >= n.centre.y ? 2 : 0) | (p.z >= n.centre.z ? 4 : 0);
    }
    template <class F>
    static void visit(const Node& n, F& f);
    template <class F>
    static void visitHolding(const Node& n, const glm::vec3& p, float scale2, F& f);
    template <class F>
    void overlapsInto(const Node& n, const glm::vec3& c, float r, F& f) const;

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

template <class F>
void Octree::visit(const Node& n, F& f) {
    const uint32_t count = n.count.load(std::memory_order_acquire);
    const Block* b = n.head.load(std::memory_order_acquire);
    for (uint32_t i = 0; i < count && b; ++i) {
        f(b->ids[i % kBlock]);
        if (i % kBlock == kBlock - 1) b = b->next.load(std::memory_order_acquire);
    }
}

template <class F>
void Octree::visitHolding(const Node& n, const glm::vec3& p, float scale2, F& f) {
    const uint32_t count = n.count.load(std::memory_order_acquire);
    const Block* b = n.head.load(std::memory_order_acquire);
    for (uint32_t i = 0; i < count && b; ++i) {
        const uint32_t slot = i % kBlock;
        const glm::vec4& s = b->spheres[slot];
        const glm::vec3 d = p - glm::vec3(s);
        if (glm::dot(d, d) <= s.w * scale2) f(b->ids[slot]);
        if (slot == kBlock - 1) b = b->next.load(std::memory_order_acquire);
    }
}

template <class F>
void Octree::lookup(const glm::vec3& p, F&& f, float scale) const {
    const float scale2 = std::min(scale, 1.0f) * std::min(scale, 1.0f);
    const Node* n = root_.load(std::memory_order_acquire);
    while (n) {
        visitHolding(*n, p, scale2, f);
        if (std::abs(p.x - n->centre.x) > n->half || std::abs(p.y - n->centre.y) > n->half ||
            std::abs(p.z - n->centre.z) > n->half)
            return;
        n = n->child[octant(*n, p)].load(std::memory_order_acquire);
    }
}

template <class F>
bool Octree::lookupAny(const glm::vec3& p, F&& f, float scale) const {
    const float scale2 = std::min(scale, 1.0f) * std::min(scale, 1.0f);
    for (const Node* n = root_.load(std::memory_order_acquire); n;) {
        const uint32_t count = n->count.load(std::memory_order_acquire);
        const Block* b = n->head.load(std::memory_order_acquire);
        for (uint32_t i = 0; i < count && b; ++i) {
            const uint32_t slot = i % kBlock;
            const glm::vec4& s = b->spheres[slot];
            const glm::vec3 d = p - glm::vec3(s);
            if (glm::dot(d, d) <= s.w * scale2 && f(b->ids[slot])) return true;
            if (slot == kBlock - 1) b = b->next.load(std::memory_order_acquire);
        }
        if (std::abs(p.x - n->centre.x) > n->half || std::abs(p.y - n->centre.y) > n->half ||
            std::abs(p.z - n->centre.z) > n->half)
            return false;
        n = n->child[octant(*n, p)].load(std::memory_order_acquire);
    }
    return false;
}

template <class F>
void Octree::overlapsInto(const Node& n, const glm::vec3& c, float r, F& f) const {
    if (!sphereBoxOverlap(n.centre - glm::vec3(n.half), n.centre + glm::vec3(n.half), c, r)) return;
    visit(n, f);
    for (const auto& child : n.child)
        if (const Node* k = child.load(std::memory_order_acquire)) overlapsInto(*k, c, r, f);
}

template <class F>
void Octree::overlapping(const glm::vec3& centre, float radius, F&& f) const {
    if (const Node* root = root_.load(std::memory_order_acquire)) overlapsInto(*root, centre, radius, f);
}

}  // namespace icache
