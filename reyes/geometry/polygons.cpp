#include "reyes/geometry/polygons.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "reyes/geometry/geometry.h"
#include "reyes/primvars.h"

namespace reyes {

namespace {

struct MeshData {
    std::vector<std::vector<Vec3>> P;  // per key
    std::shared_ptr<const SurfaceProjection> projection;
    std::vector<std::pair<int, int>> edges;  // canonical (lo, hi) vertex pairs
};

// One quadrilateral (or triangle, with its last corner repeated) of a mesh as a bilinear patch.
class MeshFaceSource : public PatchSource {
  public:
    MeshFaceSource(std::shared_ptr<const MeshData> mesh, const int v[4], const int fv[4], int face,
                   const std::vector<float>& times)
        : mesh_(std::move(mesh)), face_(face) {
        for (int k = 0; k < 4; ++k) {
            v_[k] = v[k];
            fv_[k] = fv[k];
        }
        keyTimes_ = times;
    }

    void evaluate(const PatchPoint* pts, size_t n, size_t key, Vec3* P, Vec3* dPdu, Vec3* dPdv,
                  Vec3* Ng) const override {
        const std::vector<Vec3>& X = mesh_->P[key];
        const Vec3 &p0 = X[size_t(v_[0])], &p1 = X[size_t(v_[1])], &p2 = X[size_t(v_[2])],
                   &p3 = X[size_t(v_[3])];
        for (size_t i = 0; i < n; ++i) {
            const PatchPoint& q = pts[i];
            float u = q.uv.x, v = q.uv.y;
            if (q.meshVertex >= 0) {
                P[i] = X[size_t(q.meshVertex)];
            } else if (q.meshEdge >= 0) {
                // Shared edges: from the lower-numbered vertex, whatever face asks.
                auto [lo, hi] = mesh_->edges[size_t(q.meshEdge)];
                P[i] = X[size_t(lo)] + (X[size_t(hi)] - X[size_t(lo)]) * q.t;
            } else {
                P[i] = (p0 * (1 - u) + p1 * u) * (1 - v) + (p2 * (1 - u) + p3 * u) * v;
            }
            if (dPdu || dPdv || Ng) {
                Vec3 du = (p1 - p0) * (1 - v) + (p3 - p2) * v;
                Vec3 dv = (p2 - p0) * (1 - u) + (p3 - p1) * u;
                if (dPdu) dPdu[i] = du;
                if (dPdv) dPdv[i] = dv;
                if (Ng) {
                    Vec3 ng = glm::cross(du, dv);
                    // Triangles: at the collapsed corner the cross product vanishes; use the
                    // face's plane there.
                    if (glm::dot(ng, ng) == 0.0f) ng = glm::cross(p1 - p0, p2 - p0);
                    Ng[i] = ng;
                }
            }
        }
        if (mesh_->projection) mesh_->projection->project(P, n, key, dPdu, dPdv, Ng);
    }

    Bound3 bound(const Vec2& lo, const Vec2& hi, size_t key) const override {
        const std::vector<Vec3>& X = mesh_->P[key];
        auto at = [&](float u, float v) {
            return (X[size_t(v_[0])] * (1 - u) + X[size_t(v_[1])] * u) * (1 - v) +
                   (X[size_t(v_[2])] * (1 - u) + X[size_t(v_[3])] * u) * v;
        };
        Bound3 b;
        b.extend(at(lo.x, lo.y));
        b.extend(at(hi.x, lo.y));
        b.extend(at(lo.x, hi.y));
        b.extend(at(hi.x, hi.y));
        b.pad(1e-6f * (1 + b.diagonal()));
        if (mesh_->projection) b.pad(mesh_->projection->reach());
        return b;
    }

    void stencil(const PatchPoint& q, Stencil& s) const override {
        float u = q.uv.x, v = q.uv.y;
        float w[4] = {(1 - u) * (1 - v), u * (1 - v), (1 - u) * v, u * v};
        s.uniform = face_;
        if (q.meshVertex >= 0) {
            s.nVarying = 1;
            s.varying[0] = q.meshVertex;
            s.varyingW[0] = 1;
        } else if (q.meshEdge >= 0) {
            auto [lo, hi] = mesh_->edges[size_t(q.meshEdge)];
            s.nVarying = 2;
            s.varying[0] = lo;
            s.varyingW[0] = 1 - q.t;
            s.varying[1] = hi;
            s.varyingW[1] = q.t;
        } else {
            s.nVarying = 4;
            for (int k = 0; k < 4; ++k) {
                s.varying[k] = v_[k];
                s.varyingW[k] = w[k];
            }
        }
        s.nFaceVarying = 4;
        for (int k = 0; k < 4; ++k) {
            s.faceVarying[k] = fv_[k];
            s.faceVaryingW[k] = w[k];
        }
    }

    bool hasDefaultST() const override { return false; }

  private:
    std::shared_ptr<const MeshData> mesh_;
    int v_[4], fv_[4];
    int face_;
};

class PolygonMeshFactory : public PrimitiveFactory {
  public:
    struct Piece {
        std::shared_ptr<const PatchSource> source;
        PatchDomain domain;
    };
    std::vector<Piece> pieces;

    void emit(std::vector<std::unique_ptr<Surface>>& out, const EmitContext&) const override {
        for (const Piece& p : pieces) out.push_back(std::make_unique<Patch>(p.source, p.domain));
    }
};

int edgeId(MeshData& mesh, std::map<std::pair<int, int>, int>& ids, int a, int b) {
    std::pair<int, int> key(std::min(a, b), std::max(a, b));
    auto it = ids.find(key);
    if (it != ids.end()) return it->second;
    int id = int(mesh.edges.size());
    mesh.edges.push_back(key);
    ids.emplace(key, id);
    return id;
}

// The patch domain of a face with corner vertices v[0..3] (c0, c1, c2, c3): corners are mesh
// vertices, sides are mesh edges (or points, where a triangle's corner repeats).
PatchDomain faceDomain(MeshData& mesh, std::map<std::pair<int, int>, int>& ids, const int v[4]) {
    PatchDomain d = PatchDomain::rectangle(0, 1, 0, 1);
    for (int k = 0; k < 4; ++k) d.corner[k].meshVertex = v[k];
    const int sides[4][2] = {{0, 1}, {2, 3}, {0, 2}, {1, 3}};
    for (int e = 0; e < 4; ++e) {
        int c0 = sides[e][0], c1 = sides[e][1];
        int a = v[c0], b = v[c1];
        PatchEdge& edge = d.edge[e];
        if (a == b) {
            edge.a = edge.b = d.corner[c0].uv;
            continue;
        }
        edge.meshEdge = edgeId(mesh, ids, a, b);
        bool forward = a < b;
        edge.a = forward ? d.corner[c0].uv : d.corner[c1].uv;
        edge.b = forward ? d.corner[c1].uv : d.corner[c0].uv;
        edge.ta = forward ? 0.0f : 1.0f;
        edge.tb = forward ? 1.0f : 0.0f;
    }
    return d;
}

// A triangle is a bilinear patch with one corner repeated: u runs along the edge opposite
// that corner and v from it to the corner, so the grid has about |opposite| x max(adjacent)
// micropolygons whatever the triangle's area. Collapsing the corner that makes this product
// least keeps long thin triangles from dicing into thousands of slivers (the Sibenik
// cathedral's triangles: 10.9 times their area as the order came, 2.6 times chosen). Returns
// the corner (0-2) to collapse; a cyclic choice keeps the winding.
int collapsedCorner(const std::vector<Vec3>& P, const int* tri) {
    float cost[3];
    for (int r = 0; r < 3; ++r) {
        const Vec3 &c = P[size_t(tri[r])], &a = P[size_t(tri[(r + 1) % 3])],
                   &b = P[size_t(tri[(r + 2) % 3])];
        cost[r] = glm::length(b - a) * std::max(glm::length(c - a), glm::length(c - b));
    }
    // Near ties keep the order given (the last corner collapsed).
    int best = 2;
    for (int r = 0; r < 2; ++r)
        if (cost[r] < 0.999f * cost[best]) best = r;
    return best;
}

// Plane of a loop by Newell's method.
Vec3 newellNormal(const std::vector<Vec3>& pts, const std::vector<int>& loop) {
    Vec3 n(0.0f);
    for (size_t i = 0; i < loop.size(); ++i) {
        const Vec3& a = pts[size_t(loop[i])];
        const Vec3& b = pts[size_t(loop[(i + 1) % loop.size()])];
        n.x += (a.y - b.y) * (a.z + b.z);
        n.y += (a.z - b.z) * (a.x + b.x);
        n.z += (a.x - b.x) * (a.y + b.y);
    }
    return n;
}

double cross2(const glm::dvec2& o, const glm::dvec2& a, const glm::dvec2& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

bool inTriangle(const glm::dvec2& p, const glm::dvec2& a, const glm::dvec2& b,
                const glm::dvec2& c) {
    return cross2(a, b, p) >= 0 && cross2(b, c, p) >= 0 && cross2(c, a, p) >= 0;
}

}  // namespace

bool triangulate(const std::vector<Vec3>& points, const std::vector<std::vector<int>>& loops,
                 std::vector<int>& triangles) {
    if (loops.empty() || loops[0].size() < 3) return false;
    Vec3 n = newellNormal(points, loops[0]);
    if (glm::dot(n, n) == 0.0f) return false;
    // Project onto the plane's two major axes, in double precision.
    int drop = std::fabs(n.x) > std::fabs(n.y) ? (std::fabs(n.x) > std::fabs(n.z) ? 0 : 2)
                                               : (std::fabs(n.y) > std::fabs(n.z) ? 1 : 2);
    int ax = drop == 0 ? 1 : 0, ay = drop == 2 ? 1 : 2;
    bool flip = n[drop] < 0;
    auto project = [&](int idx) {
        const Vec3& p = points[size_t(idx)];
        glm::dvec2 q(p[ax], p[ay]);
        if (flip) q.x = -q.x;
        return q;
    };
    auto area = [&](const std::vector<int>& loop) {
        double a = 0;
        for (size_t i = 0; i < loop.size(); ++i) {
            glm::dvec2 p = project(loop[i]), q = project(loop[(i + 1) % loop.size()]);
            a += p.x * q.y - q.x * p.y;
        }
        return a;
    };
    // Outer loop counter-clockwise, holes clockwise.
    std::vector<int> poly = loops[0];
    if (area(poly) < 0) std::reverse(poly.begin(), poly.end());
    std::vector<std::vector<int>> holes(loops.begin() + 1, loops.end());
    for (auto& h : holes)
        if (area(h) > 0) std::reverse(h.begin(), h.end());
    // Bridge holes into the outer loop, rightmost hole first (Eberly, "Triangulation by ear
    // clipping"): connect the hole's rightmost vertex to a visible vertex of the polygon.
    std::sort(holes.begin(), holes.end(), [&](const auto& a, const auto& b) {
        double ma = -1e300, mb = -1e300;
        for (int i : a) ma = std::max(ma, project(i).x);
        for (int i : b) mb = std::max(mb, project(i).x);
        return ma > mb;
    });
    for (const auto& hole : holes) {
        if (hole.size() < 3) continue;
        size_t mi = 0;
        for (size_t i = 1; i < hole.size(); ++i)
            if (project(hole[i]).x > project(hole[mi]).x) mi = i;
        glm::dvec2 m = project(hole[mi]);
        // Nearest edge crossed by the ray from m towards +x.
        double bestX = 1e300;
        size_t bestV = SIZE_MAX;
        for (size_t i = 0; i < poly.size(); ++i) {
            glm::dvec2 a = project(poly[i]), b = project(poly[(i + 1) % poly.size()]);
            if ((a.y > m.y) == (b.y > m.y)) continue;
            double x = a.x + (m.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if (x >= m.x && x < bestX) {
                bestX = x;
                bestV = a.x > b.x ? i : (i + 1) % poly.size();
            }
        }
        if (bestV == SIZE_MAX) continue;  // the hole is not inside: ignore it
        // A reflex vertex inside the triangle (m, hit, candidate) would block the bridge: take
        // the one closest in angle instead.
        glm::dvec2 hit(bestX, m.y), p = project(poly[bestV]);
        double bestAngle = 1e300;
        for (size_t i = 0; i < poly.size(); ++i) {
            glm::dvec2 q = project(poly[i]);
            glm::dvec2 prev = project(poly[(i + poly.size() - 1) % poly.size()]);
            glm::dvec2 next = project(poly[(i + 1) % poly.size()]);
            bool reflex = cross2(prev, q, next) < 0;
            if (!reflex || i == bestV) continue;
            if (inTriangle(q, m, hit, p) || inTriangle(q, m, p, hit)) {
                double angle = std::atan2(std::fabs(q.y - m.y), q.x - m.x);
                if (angle < bestAngle) {
                    bestAngle = angle;
                    bestV = i;
                }
            }
        }
        std::vector<int> merged(poly.begin(), poly.begin() + long(bestV) + 1);
        for (size_t k = 0; k <= hole.size(); ++k) merged.push_back(hole[(mi + k) % hole.size()]);
        merged.insert(merged.end(), poly.begin() + long(bestV), poly.end());
        poly = std::move(merged);
    }
    // Ear clipping.
    std::vector<int> v = poly;
    size_t guard = 0;
    while (v.size() > 3 && guard < 4 * poly.size() * poly.size() + 16) {
        bool clipped = false;
        for (size_t i = 0; i < v.size() && !clipped; ++i) {
            size_t ip = (i + v.size() - 1) % v.size(), in = (i + 1) % v.size();
            glm::dvec2 a = project(v[ip]), b = project(v[i]), c = project(v[in]);
            double turn = cross2(a, b, c);
            if (turn <= 0) continue;  // reflex or flat
            bool ear = true;
            for (size_t k = 0; k < v.size() && ear; ++k) {
                if (k == ip || k == i || k == in) continue;
                if (v[k] == v[ip] || v[k] == v[i] || v[k] == v[in]) continue;  // bridge twins
                if (inTriangle(project(v[k]), a, b, c)) ear = false;
            }
            if (!ear) continue;
            triangles.insert(triangles.end(), {v[ip], v[i], v[in]});
            v.erase(v.begin() + long(i));
            clipped = true;
        }
        if (!clipped) {
            // Numerically stuck (nearly collinear points): drop a flat vertex, or fan the rest.
            bool dropped = false;
            for (size_t i = 0; i < v.size() && !dropped; ++i) {
                size_t ip = (i + v.size() - 1) % v.size(), in = (i + 1) % v.size();
                if (std::fabs(cross2(project(v[ip]), project(v[i]), project(v[in]))) < 1e-300) {
                    v.erase(v.begin() + long(i));
                    dropped = true;
                }
            }
            if (!dropped) {
                for (size_t i = 1; i + 1 < v.size(); ++i)
                    triangles.insert(triangles.end(), {v[0], v[i], v[i + 1]});
                v.clear();
            }
        }
        ++guard;
    }
    if (v.size() == 3 && cross2(project(v[0]), project(v[1]), project(v[2])) != 0)
        triangles.insert(triangles.end(), {v[0], v[1], v[2]});
    return !triangles.empty();
}

std::shared_ptr<PrimitiveFactory> makePolygonMesh(PolygonMeshInput in) {
    auto mesh = std::make_shared<MeshData>();
    mesh->P = std::move(in.P);
    mesh->projection = std::move(in.projection);
    std::map<std::pair<int, int>, int> ids;
    auto factory = std::make_shared<PolygonMeshFactory>();
    int faceVaryingBase = 0;
    std::vector<float> times = in.keyTimes.empty() ? std::vector<float>{0.0f} : in.keyTimes;
    auto addPiece = [&](const int v[4], const int fv[4], int face) {
        auto src = std::make_shared<MeshFaceSource>(mesh, v, fv, face, times);
        src->primvars = in.primvars;
        factory->pieces.push_back({src, faceDomain(*mesh, ids, v)});
    };
    for (size_t f = 0; f < in.faces.size(); ++f) {
        const auto& loops = in.faces[f];
        // facevarying index of each vertex of the face: its position in the face's loops.
        std::map<int, int> fvOf;
        int offset = faceVaryingBase;
        for (const auto& loop : loops)
            for (int vtx : loop) fvOf.emplace(vtx, offset++);
        faceVaryingBase = offset;
        const std::vector<Vec3>& P0 = mesh->P[0];
        if (loops.size() == 1 && loops[0].size() == 4) {
            // A convex quad stays one bilinear patch: corners c0 c1 c3 c2 in loop order.
            const auto& l = loops[0];
            Vec3 n = newellNormal(P0, l);
            bool convex = glm::dot(n, n) > 0;
            for (size_t i = 0; i < 4 && convex; ++i) {
                Vec3 e0 = P0[size_t(l[(i + 1) % 4])] - P0[size_t(l[i])];
                Vec3 e1 = P0[size_t(l[(i + 2) % 4])] - P0[size_t(l[(i + 1) % 4])];
                convex = glm::dot(glm::cross(e0, e1), n) > 0;
            }
            if (convex) {
                int v[4] = {l[0], l[1], l[3], l[2]};
                int fv[4] = {fvOf[l[0]], fvOf[l[1]], fvOf[l[3]], fvOf[l[2]]};
                addPiece(v, fv, int(f));
                continue;
            }
        }
        std::vector<int> tris;
        if (loops.size() == 1 && loops[0].size() == 3) {
            tris = loops[0];
        } else if (!triangulate(P0, loops, tris)) {
            continue;
        }
        for (size_t t = 0; t + 2 < tris.size(); t += 3) {
            const int r = collapsedCorner(P0, &tris[t]);
            const int a = tris[t + size_t((r + 1) % 3)], b = tris[t + size_t((r + 2) % 3)],
                      c = tris[t + size_t(r)];
            int v[4] = {a, b, c, c};
            int fv[4] = {fvOf[v[0]], fvOf[v[1]], fvOf[v[2]], fvOf[v[3]]};
            addPiece(v, fv, int(f));
        }
    }
    return factory;
}

// ---- The RIB request's builder (the geometry table's row, table.cpp).
// Polygon, GeneralPolygon, PointsPolygons, PointsGeneralPolygons (RISpec 3.2 §5.1): one
// polygon mesh each, the first sample's faces with every sample's positions as keys.

void buildPolygons(GeometrySink& sink, const GeometrySamples& samples) {
    const Request& first = samples.first();
    const std::string& name = samples.name();
    std::vector<std::vector<std::vector<int>>> faces;
    if (name == "Polygon") {
        std::vector<int> loop(positionsOf(first.params).size());
        for (size_t i = 0; i < loop.size(); ++i) loop[i] = int(i);
        faces.push_back({loop});
    } else if (name == "GeneralPolygon") {
        std::vector<std::vector<int>> loops;
        int next = 0;
        for (int nv : samples.arg("nvertices").ints) {
            std::vector<int> loop;
            for (int k = 0; k < nv; ++k) loop.push_back(next++);
            loops.push_back(loop);
        }
        faces.push_back(loops);
    } else if (name == "PointsPolygons") {
        const std::vector<int>& vertices = samples.arg("vertices").ints;
        size_t at = 0;
        for (int nv : samples.arg("nvertices").ints) {
            faces.push_back(
                {std::vector<int>(vertices.begin() + long(at), vertices.begin() + long(at) + nv)});
            at += size_t(nv);
        }
    } else {
        const std::vector<int>& nvertices = samples.arg("nvertices").ints;
        const std::vector<int>& vertices = samples.arg("vertices").ints;
        size_t loopAt = 0, vertAt = 0;
        for (int nl : samples.arg("nloops").ints) {
            std::vector<std::vector<int>> loops;
            for (int l = 0; l < nl; ++l) {
                int nv = nvertices[loopAt++];
                loops.emplace_back(vertices.begin() + long(vertAt),
                                   vertices.begin() + long(vertAt) + nv);
                vertAt += size_t(nv);
            }
            faces.push_back(loops);
        }
    }
    PolygonMeshInput mesh;
    mesh.faces = std::move(faces);
    mesh.P = samples.positions();
    mesh.keyTimes = samples.times();
    mesh.primvars = std::make_shared<Primvars>(first.params, sink.colorSamples());
    sink.setLocation(first.loc);
    sink.add(makePolygonMesh(std::move(mesh)));
}

}  // namespace reyes
