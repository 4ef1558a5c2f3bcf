#include "reyes/geometry/patch.h"

#include <cmath>

namespace reyes {

namespace {

constexpr int kMaxDepth = 48;
constexpr int kEdgeSamples = 4;

// A corner of a child patch where an edge is cut, and the two halves of the edge.
struct EdgeCut {
    PatchPoint point;
    PatchEdge first, second;
    bool atStart = false;  // the cut fell on the edge's first corner (the first half is a point)
};

// Makes a just-measured edge final with `f` segments, in canonical (increasing t) order so that
// every patch sharing it computes its vertices identically.
PatchEdge makeFinal(const PatchEdge& e, int f) {
    PatchEdge r = e;
    r.factor = f;
    r.fa = std::min(e.ta, e.tb);
    r.fb = std::max(e.ta, e.tb);
    bool forward = e.ta <= e.tb;
    r.ga = forward ? 0 : f;
    r.gb = forward ? f : 0;
    return r;
}

EdgeCut cutEdge(const PatchEdge& e, int f, const PatchPoint& start, const PatchPoint& end) {
    EdgeCut c;
    if (e.factor != 0 || f != kNotFinal) {
        PatchEdge fin = e.factor != 0 ? e : makeFinal(e, f);
        int segs = fin.segments();
        int dir = fin.gb >= fin.ga ? 1 : -1;
        if (segs >= 2) {
            // Cut at a vertex of the final tessellation: both halves keep their vertices.
            int g = fin.ga + dir * (segs / 2);
            float t = fin.paramOf(g);
            c.point = fin.pointAt(t);
            c.first = fin;
            c.first.gb = g;
            c.first.tb = t;
            c.second = fin;
            c.second.ga = g;
            c.second.ta = t;
        } else {
            // One segment (or none): cut at the first corner; the first half is a point.
            c.point = start;
            c.atStart = true;
            c.first = fin;
            c.first.gb = fin.ga;
            c.first.tb = fin.ta;
            c.second = fin;
        }
        (void)end;
        return c;
    }
    // Not final: the midpoint, which every patch sharing the edge picks the same way.
    float t = 0.5f * (e.ta + e.tb);
    c.point = e.pointAt(t);
    c.first = e;
    c.first.tb = t;
    c.second = e;
    c.second.ta = t;
    return c;
}

// Vertex k (0..segments) of an edge running from corner `start` to corner `end`.
PatchPoint edgeVertex(const PatchEdge& e, int k, const PatchPoint& start, const PatchPoint& end) {
    int segs = e.segments();
    if (k <= 0) return start;
    if (k >= segs) return end;
    int g = e.ga + (e.gb >= e.ga ? k : -k);
    return e.pointAt(e.paramOf(g));
}

Vec2 bilinear(const PatchDomain& d, float s, float t) {
    Vec2 top = d.corner[0].uv * (1 - s) + d.corner[1].uv * s;
    Vec2 bottom = d.corner[2].uv * (1 - s) + d.corner[3].uv * s;
    return top * (1 - t) + bottom * t;
}

}  // namespace

PatchPoint PatchEdge::pointAt(float t) const {
    PatchPoint p;
    p.uv = a + (b - a) * t;
    p.meshEdge = meshEdge;
    p.t = t;
    return p;
}

PatchDomain PatchDomain::rectangle(float u0, float u1, float v0, float v1) {
    PatchDomain d;
    d.corner[0].uv = {u0, v0};
    d.corner[1].uv = {u1, v0};
    d.corner[2].uv = {u0, v1};
    d.corner[3].uv = {u1, v1};
    auto line = [](Vec2 a, Vec2 b) {
        PatchEdge e;
        e.a = a;
        e.b = b;
        e.ta = 0;
        e.tb = 1;
        return e;
    };
    d.edge[0] = line(d.corner[0].uv, d.corner[1].uv);
    d.edge[1] = line(d.corner[2].uv, d.corner[3].uv);
    d.edge[2] = line(d.corner[0].uv, d.corner[2].uv);
    d.edge[3] = line(d.corner[1].uv, d.corner[3].uv);
    return d;
}

float TessellationContext::measure(const Vec3* objectP, size_t n) const {
    float length = 0;
    Vec3 prev{0.0f};
    for (size_t i = 0; i < n; ++i) {
        Vec3 r = toRaster(objectP[i]);
        if (!(r.z >= hither())) return -1;
        if (i > 0) length += glm::length(Vec2(r) - Vec2(prev));
        prev = r;
    }
    return length;
}

int edgeFactor(const PatchSource& source, const PatchEdge& e, const TessellationContext& ctx,
               int maxFactor) {
    // Sample the edge in canonical order so that both patches sharing it get the same length.
    float lo = std::min(e.ta, e.tb), hi = std::max(e.ta, e.tb);
    PatchPoint pts[kEdgeSamples + 1];
    for (int i = 0; i <= kEdgeSamples; ++i)
        pts[i] = e.pointAt(lo + (hi - lo) * (float(i) / float(kEdgeSamples)));
    Vec3 P[kEdgeSamples + 1];
    source.evaluate(pts, kEdgeSamples + 1, 0, P, nullptr, nullptr, nullptr);
    float length = ctx.measure(P, kEdgeSamples + 1);
    if (!(length >= 0)) return kNotFinal;  // crosses the eye plane (or NaN)
    float f = std::ceil(length / ctx.micropolygonLength());
    if (!(f <= float(maxFactor))) return kNotFinal;
    return std::max(1, int(f));
}

Patch::Patch(std::shared_ptr<const PatchSource> source, const PatchDomain& domain)
    : source_(std::move(source)), domain_(domain) {}

Bound3 Patch::bound() const {
    Vec2 lo{kInfinity}, hi{-kInfinity};
    for (const PatchPoint& c : domain_.corner) {
        lo = glm::min(lo, c.uv);
        hi = glm::max(hi, c.uv);
    }
    Bound3 b;
    for (size_t k = 0; k < source_->keys(); ++k) b.extend(source_->bound(lo, hi, k));
    return b;
}

void Patch::tessellate(TessellationContext& ctx) const {
    const int gridSize = std::max(1, ctx.gridSize());
    const int maxFactor = std::min(64, gridSize);
    // measured[i]: segments the edge wants (kNotFinal across the eye plane); f[i]: the same,
    // kNotFinal when more than an edge may take. Final edges keep their fixed segments.
    int measured[4], f[4];
    bool final[4];
    for (int i = 0; i < 4; ++i) {
        const PatchEdge& e = domain_.edge[i];
        measured[i] = e.factor != 0 ? e.segments() : edgeFactor(*source_, e, ctx, 1 << 30);
        f[i] = e.factor != 0 || measured[i] <= maxFactor ? measured[i] : kNotFinal;
        final[i] = f[i] != kNotFinal;
    }
    if (depth >= kMaxDepth) {
        // Runaway splitting (a degenerate or pathological surface): dice what we have unless it
        // still crosses the eye plane, which cannot be projected.
        for (int i = 0; i < 4; ++i) {
            if (measured[i] == kNotFinal) return;
            f[i] = std::min(measured[i], maxFactor);
        }
        dice(ctx, f);
        return;
    }
    if (final[0] && final[1] && final[2] && final[3]) {
        int nu = std::max(std::max(f[0], f[1]), 1);
        int nv = std::max(std::max(f[2], f[3]), 1);
        if (nu * nv <= gridSize) {
            dice(ctx, f);
            return;
        }
        split(ctx, nu >= nv, f);
        return;
    }
    // Split across the direction that has an edge to shorten; with both, the longer one.
    bool uOpen = !final[0] || !final[1];
    bool vOpen = !final[2] || !final[3];
    bool acrossU = uOpen;
    if (uOpen && vOpen) {
        auto size = [](int a, int b) { return std::max(unsigned(a), unsigned(b)); };
        unsigned su = size(measured[0], measured[1]), sv = size(measured[2], measured[3]);
        acrossU = su >= sv;
        if (su == unsigned(kNotFinal) && sv == unsigned(kNotFinal)) {
            // Both ways across the eye plane (or unmeasurable): halve the way depth changes
            // most, so that the pieces come clear of the eye plane.
            PatchPoint pts[4] = {domain_.corner[0], domain_.corner[1], domain_.corner[2],
                                 domain_.corner[3]};
            Vec3 P[4];
            source_->evaluate(pts, 4, 0, P, nullptr, nullptr, nullptr);
            float z[4];
            for (int i = 0; i < 4; ++i) z[i] = ctx.toRaster(P[i]).z;
            float alongU = std::fabs(z[1] - z[0]) + std::fabs(z[3] - z[2]);
            float alongV = std::fabs(z[2] - z[0]) + std::fabs(z[3] - z[1]);
            acrossU = !(alongV > alongU);
        }
    }
    split(ctx, acrossU, f);
}

void Patch::split(TessellationContext& ctx, bool acrossU, const int f[4]) const {
    const PatchDomain& d = domain_;
    PatchDomain first, second;
    if (acrossU) {
        // Cut the top (0->1) and bottom (2->3) edges; the cut line runs from top to bottom.
        EdgeCut top = cutEdge(d.edge[0], f[0], d.corner[0], d.corner[1]);
        EdgeCut bottom = cutEdge(d.edge[1], f[1], d.corner[2], d.corner[3]);
        PatchEdge cut;
        cut.a = top.point.uv;
        cut.b = bottom.point.uv;
        first.corner[0] = d.corner[0];
        first.corner[1] = top.point;
        first.corner[2] = d.corner[2];
        first.corner[3] = bottom.point;
        first.edge[0] = top.first;
        first.edge[1] = bottom.first;
        first.edge[2] = d.edge[2];
        first.edge[3] = cut;
        second.corner[0] = top.point;
        second.corner[1] = d.corner[1];
        second.corner[2] = bottom.point;
        second.corner[3] = d.corner[3];
        second.edge[0] = top.second;
        second.edge[1] = bottom.second;
        second.edge[2] = cut;
        second.edge[3] = d.edge[3];
        bool firstEmpty = top.atStart && bottom.atStart;
        auto push = [&](const PatchDomain& pd, bool empty) {
            if (empty) return;
            auto p = std::make_unique<Patch>(source_, pd);
            p->depth = depth + 1;
            ctx.push(std::move(p));
        };
        push(first, firstEmpty);
        push(second, false);
        return;
    }
    // Cut the left (0->2) and right (1->3) edges; the cut line runs from left to right.
    EdgeCut left = cutEdge(d.edge[2], f[2], d.corner[0], d.corner[2]);
    EdgeCut right = cutEdge(d.edge[3], f[3], d.corner[1], d.corner[3]);
    PatchEdge cut;
    cut.a = left.point.uv;
    cut.b = right.point.uv;
    first.corner[0] = d.corner[0];
    first.corner[1] = d.corner[1];
    first.corner[2] = left.point;
    first.corner[3] = right.point;
    first.edge[0] = d.edge[0];
    first.edge[1] = cut;
    first.edge[2] = left.first;
    first.edge[3] = right.first;
    second.corner[0] = left.point;
    second.corner[1] = right.point;
    second.corner[2] = d.corner[2];
    second.corner[3] = d.corner[3];
    second.edge[0] = cut;
    second.edge[1] = d.edge[1];
    second.edge[2] = left.second;
    second.edge[3] = right.second;
    if (!(left.atStart && right.atStart)) {
        auto p = std::make_unique<Patch>(source_, first);
        p->depth = depth + 1;
        ctx.push(std::move(p));
    }
    auto p = std::make_unique<Patch>(source_, second);
    p->depth = depth + 1;
    ctx.push(std::move(p));
}

void Patch::dice(TessellationContext& ctx, const int fIn[4]) const {
    // Fix every edge's tessellation (canonically) before placing vertices on it.
    PatchEdge e[4];
    int f[4];
    for (int i = 0; i < 4; ++i) {
        e[i] = domain_.edge[i].factor != 0 ? domain_.edge[i] : makeFinal(domain_.edge[i], fIn[i]);
        f[i] = e[i].segments();
    }
    const PatchPoint* c = domain_.corner;
    int nu = std::max(std::max(f[0], f[1]), 1);
    int nv = std::max(std::max(f[2], f[3]), 1);
    auto grid = std::make_unique<DicedGrid>();
    grid->nu = nu;
    grid->nv = nv;
    const size_t n = grid->count();
    std::vector<PatchPoint> pts(n);
    // Boundary rows and columns take the edges' own vertices (rounded to the nearest when the
    // edge has fewer segments than the grid); the interior is bilinear in the patch's corners.
    auto nearest = [](int i, int segs, int n) { return (i * segs * 2 + n) / (2 * n); };
    for (int j = 0; j <= nv; ++j) {
        for (int i = 0; i <= nu; ++i) {
            PatchPoint& p = pts[grid->index(i, j)];
            if (j == 0)
                p = edgeVertex(e[0], nearest(i, f[0], nu), c[0], c[1]);
            else if (j == nv)
                p = edgeVertex(e[1], nearest(i, f[1], nu), c[2], c[3]);
            else if (i == 0)
                p = edgeVertex(e[2], nearest(j, f[2], nv), c[0], c[2]);
            else if (i == nu)
                p = edgeVertex(e[3], nearest(j, f[3], nv), c[1], c[3]);
            else
                p.uv = bilinear(domain_, float(i) / float(nu), float(j) / float(nv));
        }
    }
    grid->keyTimes = source_->keyTimes();
    grid->trimmable = source_->trimmable();
    grid->P.resize(source_->keys());
    grid->dPdu.resize(n);
    grid->dPdv.resize(n);
    grid->Ng.resize(n);
    for (size_t k = 0; k < source_->keys(); ++k) {
        grid->P[k].resize(n);
        source_->evaluate(pts.data(), n, k, grid->P[k].data(), k == 0 ? grid->dPdu.data() : nullptr,
                          k == 0 ? grid->dPdv.data() : nullptr, k == 0 ? grid->Ng.data() : nullptr);
    }
    grid->u.resize(n);
    grid->v.resize(n);
    Vec2 lo{kInfinity}, hi{-kInfinity};
    for (size_t i = 0; i < n; ++i) {
        Vec2 uv = source_->surfaceUV(pts[i].uv);
        grid->u[i] = uv.x;
        grid->v[i] = uv.y;
        lo = glm::min(lo, uv);
        hi = glm::max(hi, uv);
    }
    grid->du = (hi.x - lo.x) / float(nu);
    grid->dv = (hi.y - lo.y) / float(nv);
    if (source_->primvars && !source_->primvars->empty()) {
        std::vector<Stencil> stencils(n);
        for (size_t i = 0; i < n; ++i) source_->stencil(pts[i], stencils[i]);
        source_->primvars->apply(stencils, *grid);
    }
    if (source_->hasDefaultST()) defaultTextureCoordinates(ctx.attributes().textureCoords, *grid);
    ctx.push(std::move(grid));
}

}  // namespace reyes
