// The Blobby field (RISpec 3.2 §5.7): its blobs, their values and gradients, and the
// bounds of its values over boxes that the polygonizer prunes its lattice by.
#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include "reyes/geometry/blobby.h"
#include "reyes/geometry/geometry.h"
#include "reyes/geometry/polygons.h"
#include "reyes/primvars.h"

namespace reyes {

namespace {

constexpr float T = BlobbyField::kThreshold;

// The primitive field of ellipsoids and segments, of the squared distance r2 in blob units:
// (1 - r2)^3, zero with zero slope and curvature at r = 1, scaled so that its 0.5 level lies at
// r = 1/2: a lone blob is the unit sphere of its matrix at half size. Aqsis polygonises
// (1 - r2)^3 at 27/64, the same surfaces; with 0.5 at r = 0.454 instead, the blobs of
// PRMan's example scenes blend less than in Aqsis's images (rmse8 0.098 against 0.008 for
// first.rib).
constexpr float kScale = 32.0f / 27.0f;
inline float falloff(float r2) {
    if (!(r2 < 1.0f)) return 0.0f;
    float q = 1.0f - r2;
    return kScale * q * q * q;
}
inline float falloffSlope(float r2) {  // d falloff / d r2
    if (!(r2 < 1.0f)) return 0.0f;
    float q = 1.0f - r2;
    return -3.0f * kScale * q * q;
}

// The repelling plane's profile of the height z above the plane (PRMan's repeller: a bump of
// height D out to 2C, a B/z wall at the plane, fading out by A).
float bump(float r) {
    if (r <= 0.0f || r >= 2.0f) return 0.0f;
    return (((6.0f - r) * r - 12.0f) * r + 8.0f) * r * r * r;
}
float ease(float r) {
    if (r <= 0.0f) return 0.0f;
    if (r >= 1.0f) return 1.0f;
    return r * r * (3.0f - 2.0f * r);
}
float repulsion(float z, float A, float B, float C, float D) {
    if (z >= A) return 0.0f;
    z = std::max(z, 1e-6f);
    return (D * bump(z / C) - B / z) * (1.0f - ease(z / A));
}

BlobbyField::Interval hull(BlobbyField::Interval a, float v) {
    return {std::min(a.lo, v), std::max(a.hi, v)};
}

Vec3 nearestOnSegment(const Vec3& q, const Vec3& a, const Vec3& b) {
    Vec3 ab = b - a;
    float len2 = glm::dot(ab, ab);
    if (len2 <= 0.0f) return a;
    float t = std::clamp(glm::dot(q - a, ab) / len2, 0.0f, 1.0f);
    return a + ab * t;
}

float frobenius(const glm::mat3& m) {
    float s = 0;
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) s += m[c][r] * m[c][r];
    return std::sqrt(s);
}

Mat4 matrixAt(const std::vector<float>& f, size_t at) {
    std::array<float, 16> m{};
    std::copy_n(f.begin() + std::ptrdiff_t(at), 16, m.begin());
    return fromRib(m);
}

}  // namespace

BlobbyField::BlobbyField(const std::vector<int>& code, const std::vector<float>& floats,
                         const std::vector<std::string>& strings,
                         std::vector<std::string>* warnings) {
    auto warn = [&](const std::string& w) {
        if (warnings && std::find(warnings->begin(), warnings->end(), w) == warnings->end())
            warnings->push_back(w);
    };
    auto floatAt = [&](int64_t i) {
        return i >= 0 && size_t(i) < floats.size() ? floats[size_t(i)] : 0.0f;
    };
    auto haveFloats = [&](int64_t at, size_t n) {
        return at >= 0 && size_t(at) + n <= floats.size();
    };
    size_t i = 0;
    auto addLeaf = [&](Leaf l) {
        Node n;
        n.leaf = int(leaves_.size());
        leaves_.push_back(std::move(l));
        nodes_.push_back(n);
    };
    auto result = [&](int64_t r) { return r >= 0 && size_t(r) < nodes_.size(); };
    while (i < code.size()) {
        const int op = code[i];
        auto operand = [&](size_t k) -> int64_t { return i + k < code.size() ? code[i + k] : -1; };
        size_t length = 1;
        if (op >= 1000) {
            Leaf l;
            const int64_t at = operand(1);
            length = op == 1003   ? 3
                     : op == 1004 ? 6
                     : op == 9000 ? size_t(2 + std::max<int64_t>(at, 0))
                                  : 2;
            if (op == 1000) {
                l.kind = LeafKind::Constant;
                l.c = floatAt(at);
            } else if (op == 1001 && haveFloats(at, 16)) {
                Mat4 m = matrixAt(floats, size_t(at));
                l.kind = LeafKind::Ellipsoid;
                l.fromBlob = m;
                l.toBlob = glm::inverse(m);
                l.support = Bound3(Vec3(-1.0f), Vec3(1.0f)).transformed(m);
                // The 0.5 level of a lone blob: radius 1/2 along its shortest axis.
                glm::mat3 lin(m);
                float shortest =
                    std::min({glm::length(lin[0]), glm::length(lin[1]), glm::length(lin[2])});
                smallest_ = std::min(smallest_, 0.5f * shortest);
            } else if (op == 1002 && haveFloats(at, 23)) {
                const size_t f = size_t(at);
                l.kind = LeafKind::Segment;
                l.a = Vec3(floats[f], floats[f + 1], floats[f + 2]);
                l.b = Vec3(floats[f + 3], floats[f + 4], floats[f + 5]);
                float radius = std::fabs(floats[f + 6]);
                if (radius <= 0.0f) radius = 1e-6f;
                l.invRadius = 1.0f / radius;
                l.invRadius2 = l.invRadius * l.invRadius;
                Mat4 m = matrixAt(floats, f + 7);
                l.fromBlob = m;
                l.toBlob = glm::inverse(m);
                Bound3 capsule(glm::min(l.a, l.b) - Vec3(radius),
                               glm::max(l.a, l.b) + Vec3(radius));
                l.support = capsule.transformed(m);
                glm::mat3 lin(m);
                float shortest =
                    std::min({glm::length(lin[0]), glm::length(lin[1]), glm::length(lin[2])});
                smallest_ = std::min(smallest_, 0.5f * radius * shortest);
            } else if (op == 1003 && haveFloats(operand(2), 4)) {
                const size_t f = size_t(operand(2));
                l.kind = LeafKind::Plane;
                l.A = floats[f];
                l.B = floats[f + 1];
                l.C = floats[f + 2] != 0.0f ? floats[f + 2] : 1e-6f;
                l.D = floats[f + 3];
                const int64_t s = operand(1);
                const std::string map =
                    s >= 0 && size_t(s) < strings.size() ? strings[size_t(s)] : "";
                warn("Blobby: the repelling plane's depth map \"" + map +
                     "\" is not read; the plane z = 0 of the Blobby's object space repels (as "
                     "Aqsis does without the map)");
            } else {
                if (op == 1004)
                    warn(
                        "Blobby: user blob plug-ins (opcode 1004) are not supported; the blob is "
                        "left out");
                if (op == 9000)
                    warn(
                        "Blobby: AIR's dynamic blob ops (opcode 9000) are not supported; the blob "
                        "is left out");
                l.kind = op == 9000 ? LeafKind::Plugin : LeafKind::Absent;
            }
            if (l.kind == LeafKind::Ellipsoid || l.kind == LeafKind::Segment) {
                glm::mat3 lin(l.toBlob);
                l.gradToObject = glm::transpose(lin);
                l.stretch = frobenius(lin);
                bound_.extend(l.support);
            }
            addLeaf(std::move(l));
        } else {
            Node n;
            std::vector<uint32_t> ops;
            switch (op) {
                case 0:
                case 1:
                case 2:
                case 3: {
                    int64_t count = operand(1);
                    n.op = op == 0 ? Op::Add : op == 1 ? Op::Mul : op == 2 ? Op::Max : Op::Min;
                    for (int64_t k = 0; k < count; ++k) {
                        int64_t r = operand(size_t(2 + k));
                        if (result(r)) ops.push_back(uint32_t(r));
                    }
                    length = size_t(2 + std::max<int64_t>(count, 0));
                    break;
                }
                case 4:
                case 5:
                    n.op = op == 4 ? Op::Sub : Op::Div;
                    if (result(operand(1)) && result(operand(2)))
                        ops = {uint32_t(operand(1)), uint32_t(operand(2))};
                    length = 3;
                    break;
                case 6:
                case 7:
                    n.op = op == 6 ? Op::Neg : Op::Id;
                    if (result(operand(1))) ops = {uint32_t(operand(1))};
                    length = 2;
                    break;
                default:
                    length = code.size();  // the parser refuses unknown opcodes
                    break;
            }
            if (ops.empty() || ((n.op == Op::Sub || n.op == Op::Div) && ops.size() != 2)) {
                // Malformed (the parser refuses it): a zero field keeps the results' numbering.
                nodes_.push_back(Node{Op::Id, -1, 0, 0});
            } else {
                n.first = uint32_t(operands_.size());
                n.count = uint32_t(ops.size());
                operands_.insert(operands_.end(), ops.begin(), ops.end());
                nodes_.push_back(n);
            }
        }
        i += length;
    }
    if (smallest_ == kInfinity) smallest_ = 0;
    for (size_t k = 0; k < nodes_.size(); ++k) {
        if (nodes_[k].leaf >= 0)
            leafNodes_.push_back(uint32_t(k));
        else
            opNodes_.push_back(uint32_t(k));
    }
    // Sums whose leaf operands feed nothing else take their leaves' values directly.
    std::vector<int> uses(nodes_.size(), 0);
    for (uint32_t o : operands_) ++uses[o];
    sumOfLeaf_.assign(leaves_.size(), -1);
    for (uint32_t k : opNodes_) {
        Node& n = nodes_[k];
        if (n.op != Op::Add) continue;
        std::vector<uint32_t> other;
        std::vector<uint32_t> mine;
        for (uint32_t j = 0; j < n.count; ++j) {
            uint32_t o = operands_[n.first + j];
            if (nodes_[o].leaf >= 0 && uses[o] == 1)
                mine.push_back(o);
            else
                other.push_back(o);
        }
        if (mine.size() < 2) continue;
        n.sparse = true;
        n.otherFirst = uint32_t(operands_.size());
        n.otherCount = uint32_t(other.size());
        operands_.insert(operands_.end(), other.begin(), other.end());
        for (uint32_t o : mine) sumOfLeaf_[size_t(nodes_[o].leaf)] = int32_t(k);
        sparseSums_.push_back(k);
    }
    for (size_t l = 0; l < leaves_.size(); ++l) {
        allLeaves_.push_back(uint32_t(l));
        if (sumOfLeaf_[l] < 0) denseLeafNodes_.push_back(leafNodes_[l]);
    }
    buildLeafGrid();
}

std::vector<size_t> BlobbyField::valuedLeaves(int nleaf) const {
    std::vector<size_t> all(leaves_.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = i;
    for (LeafKind drop : {LeafKind::Constant, LeafKind::Plugin}) {
        if (all.size() <= size_t(std::max(nleaf, 0))) break;
        all.erase(std::remove_if(all.begin(), all.end(),
                                 [&](size_t i) { return leaves_[i].kind == drop; }),
                  all.end());
    }
    return all;
}

float BlobbyField::leafValue(const Leaf& l, const Vec3& p, Vec3* gradient) const {
    switch (l.kind) {
        case LeafKind::Constant:
            if (gradient) *gradient = Vec3(0.0f);
            return l.c;
        case LeafKind::Ellipsoid: {
            Vec3 q = transformPoint(l.toBlob, p);
            float r2 = glm::dot(q, q);
            if (gradient) *gradient = l.gradToObject * (2.0f * falloffSlope(r2) * q);
            return falloff(r2);
        }
        case LeafKind::Segment: {
            Vec3 q = transformPoint(l.toBlob, p);
            Vec3 d = q - nearestOnSegment(q, l.a, l.b);
            float r2 = glm::dot(d, d) * l.invRadius2;
            if (gradient) *gradient = l.gradToObject * (2.0f * falloffSlope(r2) * l.invRadius2 * d);
            return falloff(r2);
        }
        case LeafKind::Plane: {
            float z = -p.z;
            if (gradient) {
                float e = 1e-4f * std::max(l.A, 1e-3f);
                float slope =
                    (repulsion(z + e, l.A, l.B, l.C, l.D) - repulsion(z - e, l.A, l.B, l.C, l.D)) /
                    (2 * e);
                *gradient = Vec3(0, 0, -slope);
            }
            return repulsion(z, l.A, l.B, l.C, l.D);
        }
        case LeafKind::Absent:
        case LeafKind::Plugin:
            break;
    }
    if (gradient) *gradient = Vec3(0.0f);
    return 0.0f;
}

BlobbyField::Interval BlobbyField::leafRange(const Leaf& l, const Bound3& box) const {
    switch (l.kind) {
        case LeafKind::Constant:
            return {l.c, l.c};
        case LeafKind::Ellipsoid:
        case LeafKind::Segment: {
            // Distance bounds from the box's bounding sphere mapped to blob space.
            Vec3 c = (box.min + box.max) * 0.5f;
            float rho = glm::length(box.max - box.min) * 0.5f * l.stretch;
            Vec3 q = transformPoint(l.toBlob, c);
            float d = l.kind == LeafKind::Ellipsoid
                          ? glm::length(q)
                          : glm::length(q - nearestOnSegment(q, l.a, l.b));
            float scale = l.kind == LeafKind::Ellipsoid ? 1.0f : l.invRadius;
            float dmin = std::max(0.0f, d - rho) * scale, dmax = (d + rho) * scale;
            return {falloff(dmax * dmax), falloff(dmin * dmin)};
        }
        case LeafKind::Plane: {
            // The profile is one-dimensional: sample it densely over the box's heights and
            // widen by the largest step between samples.
            float z0 = -box.max.z, z1 = -box.min.z;
            Interval r{kInfinity, -kInfinity};
            constexpr int kSamples = 64;
            float prev = 0, widest = 0;
            for (int k = 0; k <= kSamples; ++k) {
                float v = repulsion(z0 + (z1 - z0) * float(k) / kSamples, l.A, l.B, l.C, l.D);
                r = hull(r, v);
                if (k > 0) widest = std::max(widest, std::fabs(v - prev));
                prev = v;
            }
            if (z0 <= 1e-6f) r.lo = -kInfinity;  // the wall at the plane
            return {r.lo - widest, r.hi + widest};
        }
        case LeafKind::Absent:
        case LeafKind::Plugin:
            break;
    }
    return {0, 0};
}

template <bool kGradient>
float BlobbyField::evaluate(const Vec3& p, const uint32_t* list, size_t count,
                            Vec3* gradient) const {
    thread_local std::vector<float> v;
    thread_local std::vector<Vec3> g;
    v.resize(nodes_.size());
    if (kGradient) g.resize(nodes_.size());
    if (!list) {
        list = allLeaves_.data();
        count = allLeaves_.size();
    }
    // Leaves not listed are zero here (outside their support). Leaves that only feed one sum
    // add straight into it, so a sum over thousands of blobs costs what the listed ones cost.
    for (uint32_t k : denseLeafNodes_) {
        v[k] = 0.0f;
        if (kGradient) g[k] = Vec3(0.0f);
    }
    for (uint32_t k : sparseSums_) {
        v[k] = 0.0f;
        if (kGradient) g[k] = Vec3(0.0f);
    }
    for (size_t i = 0; i < count; ++i) {
        const uint32_t l = list[i];
        Vec3 lg;
        float lv = leafValue(leaves_[l], p, kGradient ? &lg : nullptr);
        const int32_t sum = sumOfLeaf_[l];
        uint32_t k = sum >= 0 ? uint32_t(sum) : leafNodes_[l];
        if (sum >= 0) {
            v[k] += lv;
            if (kGradient) g[k] += lg;
        } else {
            v[k] = lv;
            if (kGradient) g[k] = lg;
        }
    }
    for (uint32_t k : opNodes_) {
        const Node& n = nodes_[k];
        const uint32_t* o = operands_.data() + n.first;
        float r = n.count ? v[o[0]] : 0.0f;
        Vec3 d = kGradient && n.count ? g[o[0]] : Vec3(0.0f);
        if (n.sparse) {
            // Its leaves are already in; add the rest.
            r = v[k];
            if (kGradient) d = g[k];
            const uint32_t* other = operands_.data() + n.otherFirst;
            for (uint32_t j = 0; j < n.otherCount; ++j) {
                r += v[other[j]];
                if (kGradient) d += g[other[j]];
            }
            v[k] = r;
            if (kGradient) g[k] = d;
            continue;
        }
        switch (n.op) {
            case Op::Add:
                for (uint32_t j = 1; j < n.count; ++j) {
                    r += v[o[j]];
                    if (kGradient) d += g[o[j]];
                }
                break;
            case Op::Mul:
                for (uint32_t j = 1; j < n.count; ++j) {
                    if (kGradient) d = d * v[o[j]] + g[o[j]] * r;
                    r *= v[o[j]];
                }
                break;
            case Op::Max:
                for (uint32_t j = 1; j < n.count; ++j)
                    if (v[o[j]] > r) {
                        r = v[o[j]];
                        if (kGradient) d = g[o[j]];
                    }
                break;
            case Op::Min:
                for (uint32_t j = 1; j < n.count; ++j)
                    if (v[o[j]] < r) {
                        r = v[o[j]];
                        if (kGradient) d = g[o[j]];
                    }
                break;
            case Op::Sub:
                r = v[o[0]] - v[o[1]];
                if (kGradient) d = g[o[0]] - g[o[1]];
                break;
            case Op::Div: {
                // A zero divisor gives a zero field there (as Aqsis does).
                float b = v[o[1]];
                if (b != 0.0f) {
                    r = v[o[0]] / b;
                    if (kGradient) d = (g[o[0]] * b - g[o[1]] * v[o[0]]) / (b * b);
                } else {
                    r = 0.0f;
                    d = Vec3(0.0f);
                }
                break;
            }
            case Op::Neg:
                r = -r;
                d = -d;
                break;
            default:
                break;
        }
        v[k] = r;
        if (kGradient) g[k] = d;
    }
    if (gradient) *gradient = kGradient && !g.empty() ? g.back() : Vec3(0.0f);
    return v.empty() ? 0.0f : v.back();
}

const std::vector<uint32_t>* BlobbyField::nearby(const Vec3& p) const {
    if (gridN_ == 0) return nullptr;
    int c[3];
    for (int a = 0; a < 3; ++a) {
        float x = (p[a] - gridBox_.min[a]) * gridScale_[a];
        if (!(x >= 0.0f && x < float(gridN_))) return &unbounded_;
        c[a] = int(x);
    }
    return &cells_[(size_t(c[2]) * size_t(gridN_) + size_t(c[1])) * size_t(gridN_) + size_t(c[0])];
}

float BlobbyField::value(const Vec3& p) const {
    const std::vector<uint32_t>* l = nearby(p);
    return l ? evaluate<false>(p, l->data(), l->size(), nullptr)
             : evaluate<false>(p, nullptr, 0, nullptr);
}

float BlobbyField::value(const Vec3& p, Vec3& gradient) const {
    const std::vector<uint32_t>* l = nearby(p);
    return l ? evaluate<true>(p, l->data(), l->size(), &gradient)
             : evaluate<true>(p, nullptr, 0, &gradient);
}

float BlobbyField::value(const Vec3& p, const std::vector<uint32_t>& active) const {
    return evaluate<false>(p, active.data(), active.size(), nullptr);
}

BlobbyField::Interval BlobbyField::range(const Bound3& box) const {
    std::vector<Interval> v(nodes_.size());
    for (size_t k = 0; k < nodes_.size(); ++k) {
        const Node& n = nodes_[k];
        if (n.leaf >= 0) {
            v[k] = leafRange(leaves_[size_t(n.leaf)], box);
            continue;
        }
        const uint32_t* o = operands_.data() + n.first;
        Interval r = n.count ? v[o[0]] : Interval{};
        switch (n.op) {
            case Op::Add:
                for (uint32_t j = 1; j < n.count; ++j) {
                    r.lo += v[o[j]].lo;
                    r.hi += v[o[j]].hi;
                }
                break;
            case Op::Mul:
                for (uint32_t j = 1; j < n.count; ++j) {
                    const Interval b = v[o[j]];
                    float c[4] = {r.lo * b.lo, r.lo * b.hi, r.hi * b.lo, r.hi * b.hi};
                    for (float& x : c)
                        if (std::isnan(x)) x = 0.0f;  // 0 x inf
                    r = {std::min({c[0], c[1], c[2], c[3]}), std::max({c[0], c[1], c[2], c[3]})};
                }
                break;
            case Op::Max:
                for (uint32_t j = 1; j < n.count; ++j)
                    r = {std::max(r.lo, v[o[j]].lo), std::max(r.hi, v[o[j]].hi)};
                break;
            case Op::Min:
                for (uint32_t j = 1; j < n.count; ++j)
                    r = {std::min(r.lo, v[o[j]].lo), std::min(r.hi, v[o[j]].hi)};
                break;
            case Op::Sub:
                r = {v[o[0]].lo - v[o[1]].hi, v[o[0]].hi - v[o[1]].lo};
                break;
            case Op::Div: {
                const Interval a = v[o[0]], b = v[o[1]];
                if (b.lo > 0.0f || b.hi < 0.0f) {
                    float c[4] = {a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi};
                    for (float& x : c)
                        if (std::isnan(x)) x = 0.0f;
                    r = {std::min({c[0], c[1], c[2], c[3]}), std::max({c[0], c[1], c[2], c[3]})};
                } else {
                    r = {-kInfinity, kInfinity};  // the divisor may vanish (0 there)
                }
                break;
            }
            case Op::Neg:
                r = {-r.hi, -r.lo};
                break;
            default:
                break;
        }
        v[k] = r;
    }
    if (v.empty()) return {};
    // Round-off in the evaluation itself.
    Interval r = v.back();
    const float pad = 1e-5f * (1.0f + std::max(std::fabs(r.lo), std::fabs(r.hi)));
    return {r.lo - pad, r.hi + pad};
}

bool BlobbyField::meets(const Leaf& l, const Bound3& box) const {
    if (l.kind != LeafKind::Ellipsoid && l.kind != LeafKind::Segment) return true;
    const Bound3& s = l.support;
    bool overlap = s.min.x <= box.max.x && s.max.x >= box.min.x && s.min.y <= box.max.y &&
                   s.max.y >= box.min.y && s.min.z <= box.max.z && s.max.z >= box.min.z;
    // Sharper: the blob-space distance of the box from the blob.
    return overlap && leafRange(l, box).hi > 0.0f;
}

void BlobbyField::activeLeaves(const Bound3& box, std::vector<uint32_t>& active) const {
    active.clear();
    for (size_t i = 0; i < leaves_.size(); ++i)
        if (meets(leaves_[i], box)) active.push_back(uint32_t(i));
}

void BlobbyField::buildLeafGrid() {
    // Only worth it with many leaves: each evaluation then visits the few near it.
    if (leaves_.size() < 16 || bound_.empty()) return;
    gridN_ = std::clamp(int(std::cbrt(double(leaves_.size())) * 2.0), 2, 32);
    gridBox_ = bound_;
    Vec3 size = gridBox_.max - gridBox_.min;
    for (int a = 0; a < 3; ++a) {
        if (!(size[a] > 0.0f)) {
            gridBox_.min[a] -= 1e-3f;
            gridBox_.max[a] += 1e-3f;
            size[a] = 2e-3f;
        }
        gridScale_[a] = float(gridN_) / size[a];
    }
    for (size_t i = 0; i < leaves_.size(); ++i)
        if (leaves_[i].kind != LeafKind::Ellipsoid && leaves_[i].kind != LeafKind::Segment)
            unbounded_.push_back(uint32_t(i));
    cells_.assign(size_t(gridN_) * size_t(gridN_) * size_t(gridN_), unbounded_);
    for (size_t i = 0; i < leaves_.size(); ++i) {
        const Leaf& l = leaves_[i];
        if (l.kind != LeafKind::Ellipsoid && l.kind != LeafKind::Segment) continue;
        int lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::clamp(int((l.support.min[a] - gridBox_.min[a]) * gridScale_[a]), 0,
                               gridN_ - 1);
            hi[a] = std::clamp(int((l.support.max[a] - gridBox_.min[a]) * gridScale_[a]), 0,
                               gridN_ - 1);
        }
        for (int z = lo[2]; z <= hi[2]; ++z)
            for (int y = lo[1]; y <= hi[1]; ++y)
                for (int x = lo[0]; x <= hi[0]; ++x)
                    cells_[(size_t(z) * size_t(gridN_) + size_t(y)) * size_t(gridN_) + size_t(x)]
                        .push_back(uint32_t(i));
    }
    for (auto& c : cells_) std::sort(c.begin(), c.end());
}

void BlobbyField::leafWeights(const Vec3& p, std::vector<std::pair<uint32_t, float>>& out) const {
    out.clear();
    const std::vector<uint32_t>* l = nearby(p);
    const std::vector<uint32_t>& list = l ? *l : allLeaves_;
    for (uint32_t i : list) {
        float x = leafValue(leaves_[i], p, nullptr);
        if (x > 0.0f) out.emplace_back(i, x);
    }
}

bool BlobbyField::leafToBlob(size_t leaf, Mat4& out) const {
    const Leaf& l = leaves_[leaf];
    if (l.kind != LeafKind::Ellipsoid && l.kind != LeafKind::Segment) return false;
    out = l.toBlob;
    return true;
}

Vec3 BlobbyField::follow(const BlobbyField& other, const Vec3& p) const {
    std::vector<std::pair<uint32_t, float>> w;
    leafWeights(p, w);
    Vec3 sum(0.0f);
    float total = 0;
    for (auto& [i, x] : w) {
        const Leaf& l = leaves_[i];
        if (i >= other.leaves_.size() ||
            (l.kind != LeafKind::Ellipsoid && l.kind != LeafKind::Segment))
            continue;
        const Leaf& to = other.leaves_[i];
        Vec3 moved = transformPoint(to.fromBlob, transformPoint(l.toBlob, p));
        if (l.kind == LeafKind::Segment) {
            // The segment's own ends may move too: carry the nearest point along.
            Vec3 q = transformPoint(l.toBlob, p);
            float len2 = glm::dot(l.b - l.a, l.b - l.a);
            float t = len2 > 0 ? std::clamp(glm::dot(q - l.a, l.b - l.a) / len2, 0.0f, 1.0f) : 0.0f;
            Vec3 shift = (to.a + (to.b - to.a) * t) - (l.a + (l.b - l.a) * t);
            moved = transformPoint(to.fromBlob, q + shift);
        }
        if (!(moved == moved)) continue;
        sum += moved * x;
        total += x;
    }
    return total > 0 ? sum / total : p;
}

Vec3 projectToBlobby(const BlobbyField& field, Vec3 p, float maxStep) {
    const Vec3 start = p;
    for (int it = 0; it < 8; ++it) {
        Vec3 g;
        float d = field.value(p, g) - T;
        float gg = glm::dot(g, g);
        if (!(gg > 1e-24f)) break;
        Vec3 step = g * (d / gg);
        float len = glm::length(step);
        if (!(len == len)) break;
        if (len > maxStep) step *= maxStep / len;
        p -= step;
        if (len < 1e-6f * maxStep) break;
    }
    // A point that wandered off (a saddle, a vanishing gradient) keeps its place.
    if (!(glm::length(p - start) <= 4.0f * maxStep)) return start;
    return p;
}

}  // namespace reyes
