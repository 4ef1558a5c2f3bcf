#include "icache/octree.h"

#include <cmath>

namespace icache {

namespace {
// Deep enough for records a millionth of the scene's size; runaway radii stop here.
constexpr int kMaxDepth = 24;
}  // namespace

Octree::Octree(float halfSize) {
    const float half = std::isfinite(halfSize) && halfSize > 0 ? std::exp2(std::ceil(std::log2(halfSize))) : 1.0f;
    root_.store(makeNode(glm::vec3(0.0f), half), std::memory_order_release);
}

Octree::Node* Octree::makeNode(const glm::vec3& centre, float half) {
    Node& n = nodes_.emplace_back();
    n.centre = centre;
    n.half = half;
    return &n;
}

void Octree::add(Node& n, uint32_t id, const glm::vec3& c, float r) {
    const uint32_t count = n.count.load(std::memory_order_relaxed);
    const uint32_t slot = count % kBlock;
    if (slot == 0) {
        Block* b = &blocks_.emplace_back();
        if (n.tail) n.tail->next.store(b, std::memory_order_release);
        else n.head.store(b, std::memory_order_release);
        n.tail = b;
    }
    Block& b = *n.tail;
    b.ids[slot] = id;
    b.x[slot] = c.x;
    b.y[slot] = c.y;
    b.z[slot] = c.z;
    b.radius2[slot] = r * r;
    n.count.store(count + 1, std::memory_order_release);  // publishes the id
    ++references_;
}

void Octree::insertInto(Node& n, uint32_t id, const glm::vec3& c, float r, int depth) {
    // Stop where the node is about the sphere's size (its half side within the radius).
    if (n.half <= r || depth >= kMaxDepth) {
        add(n, id, c, r);
        return;
    }
    const float h = 0.5f * n.half;
    for (int o = 0; o < 8; ++o) {
        const glm::vec3 cc = childCentre(n.centre, h, o);
        if (!sphereBoxOverlap(cc - glm::vec3(h), cc + glm::vec3(h), c, r)) continue;
        Node* child = n.child[o].load(std::memory_order_relaxed);
        if (!child) {
            child = makeNode(cc, h);
            n.child[o].store(child, std::memory_order_release);
        }
        insertInto(*child, id, c, r, depth + 1);
    }
}

void Octree::insert(uint32_t id, const glm::vec3& centre, float radius) {
    if (!std::isfinite(centre.x) || !std::isfinite(centre.y) || !std::isfinite(centre.z) ||
        !std::isfinite(radius))
        return;
    Node* root = root_.load(std::memory_order_relaxed);
    // Grow until the whole sphere is inside: a root twice the size, the old one a child.
    auto inside = [&](const Node& n) {
        for (int i = 0; i < 3; ++i)
            if (centre[i] - radius < n.centre[i] - n.half || centre[i] + radius > n.centre[i] + n.half)
                return false;
        return true;
    };
    while (!inside(*root) && root->half < 1e30f) {
        glm::vec3 dir(centre.x >= root->centre.x ? 1.0f : -1.0f, centre.y >= root->centre.y ? 1.0f : -1.0f,
                      centre.z >= root->centre.z ? 1.0f : -1.0f);
        Node* bigger = makeNode(root->centre + dir * root->half, 2 * root->half);
        bigger->child[octant(bigger->centre, root->centre)].store(root, std::memory_order_relaxed);
        root = bigger;
        root_.store(root, std::memory_order_release);
    }
    insertInto(*root, id, centre, std::max(radius, 0.0f), 0);
}

}  // namespace icache
