#include "reyes/vertex_radiance.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "util/parallel.h"

namespace reyes {

raytrace::SurfacePoint toCameraHit(const TraceScene& ts, raytrace::SurfacePoint sp) {
    sp.P = transformPoint(ts.worldToCamera(), sp.P);
    const glm::mat3 normalMatrix = glm::transpose(glm::mat3(ts.cameraToWorld()));
    sp.N = normalMatrix * sp.N;
    sp.Ng = normalMatrix * sp.Ng;
    return sp;
}

WorldVertices worldVertices(const raytrace::Scene& scene) {
    WorldVertices out(scene.worldMeshCount());
    parallel::forEach(0, out.size(), [&](size_t i) { out[i] = scene.worldVertices(i); });
    return out;
}

VertexHits vertexHits(const TraceScene& ts, const WorldVertices& vertices) {
    const raytrace::Scene& scene = ts.rays();
    VertexHits out;
    out.meshStart.assign(scene.worldMeshCount() + 1, 0);
    for (size_t mi = 0; mi < scene.worldMeshCount(); ++mi) {
        out.meshStart[mi] = out.points.size();
        const raytrace::Mesh* mp = scene.worldMesh(mi);
        if (!mp || !(mp->mask & raytrace::kTraceRays) || mi >= vertices.size() || vertices[mi].empty())
            continue;
        const raytrace::Mesh& m = *mp;
        const std::vector<Vec3>& P = vertices[mi];
        // Each vertex as a corner of one of its triangles (barycentrics 0 or 1 there).
        std::vector<uint32_t> triangleOf(P.size(), raytrace::kNone);
        std::vector<uint8_t> cornerOf(P.size(), 0);
        for (size_t t = 0; t < m.triangleCount(); ++t)
            for (int c = 0; c < 3; ++c) {
                const uint32_t v = m.triangles[3 * t + size_t(c)];
                if (triangleOf[v] == raytrace::kNone) {
                    triangleOf[v] = uint32_t(t);
                    cornerOf[v] = uint8_t(c);
                }
            }
        for (size_t v = 0; v < P.size(); ++v) {
            raytrace::SurfacePoint sp;
            sp.P = P[v];
            sp.user = m.user;
            sp.mesh = &m;
            sp.triangle = triangleOf[v];
            sp.b1 = cornerOf[v] == 1 ? 1.0f : 0.0f;
            sp.b2 = cornerOf[v] == 2 ? 1.0f : 0.0f;
            if (sp.triangle != raytrace::kNone) {
                const uint32_t* tri = &m.triangles[3 * size_t(sp.triangle)];
                sp.Ng = glm::cross(P[tri[1]] - P[tri[0]], P[tri[2]] - P[tri[0]]);
            }
            sp.N = m.N.size() > v ? m.N[v] : sp.Ng;
            if (!m.uv.empty()) sp.uv = m.uv[v];
            const Vec3 n = glm::length(sp.N) > 0 ? glm::normalize(sp.N) : Vec3(0, 0, 1);
            out.points.push_back(sp.triangle != raytrace::kNone ? toCameraHit(ts, sp) : raytrace::SurfacePoint{});
            out.normals.push_back(glm::normalize(transformVector(ts.worldToCamera(), n)));
        }
    }
    out.meshStart[scene.worldMeshCount()] = out.points.size();
    return out;
}

std::vector<ShadeVec> vertexRadiance(const HitShader& shader, const IrradianceContext& context,
                                     const VertexHits& v, bool back) {
    std::vector<ShadeVec> out(v.points.size(), ShadeVec(0.0f));
    parallel::forChunks(0, v.points.size(), 256, [&](size_t first, size_t last) {
        const size_t count = last - first;
        std::vector<ShadeVec> I(count), L(count, ShadeVec(0.0f));
        for (size_t k = 0; k < count; ++k)
            I[k] = back ? v.normals[first + k] : -v.normals[first + k];
        shader.hitRadiance(v.points.data() + first, I.data(), count, L.data(), &context, 1, 64,
                           0.2f);
        for (size_t k = 0; k < count; ++k) out[first + k] = L[k];
    });
    return out;
}

namespace {

// How far toward a triangle's centre its border lattice points are shaded: this over the
// divisions of their distance to it (a sixth to a third of a lattice cell). Measured on
// Sibenik: 0.25 left a third of the darkening, 0.5 none.
constexpr float kBorderPull = 0.5f;

// Lattice point (i, j) of a triangle with n divisions (i + j <= n), row by row in j.
inline size_t latticeIndex(int n, int i, int j) {
    return size_t(j) * size_t(n + 1) - size_t(j) * size_t(j - 1) / 2 + size_t(i);
}

}  // namespace

VertexLight::VertexLight(const TraceScene& ts, const HitShader& shader,
                         const IrradianceContext& context, float spacing, float contrast)
    : ts_(ts), shader_(shader), context_(context), contrast_(contrast) {
    const raytrace::Scene& scene = ts.rays();
    WorldVertices vertices = worldVertices(scene);
    meshes_.resize(scene.worldMeshCount());
    if (spacing < 0) {  // a fraction of the scene's size
        Bound3 b;
        for (const auto& mesh : vertices)
            for (const Vec3& p : mesh) b.extend(p);
        spacing = b.empty() ? 0.0f : -spacing * b.diagonal();
    }
    for (size_t mi = 0; mi < scene.worldMeshCount(); ++mi) {
        const raytrace::Mesh* mp = scene.worldMesh(mi);
        if (!mp || !(mp->mask & raytrace::kTraceRays) || mi >= vertices.size() || vertices[mi].empty())
            continue;
        const raytrace::Mesh& m = *mp;
        // A surface with a global photon map gives its hits the map's estimate, and the
        // direct light only where the hit is nearer its ray's origin than the estimate's
        // radius (final gathering, book §4.3.3.3): that depends on the ray, so it is shaded.
        if (const auto ctx = ts.primitive(m.user);
            ctx && !ctx->attrs->stringValue("photon:globalmap").empty())
            continue;
        MeshLattice& ml = meshes_[mi];
        ml.mesh = &m;
        ml.P = std::move(vertices[mi]);
        ml.triangles.resize(m.triangleCount());
        const size_t blocks = (m.triangleCount() + kBlock - 1) / kBlock;
        ml.state.reset(new std::atomic<uint8_t>[2 * blocks]);
        for (size_t k = 0; k < 2 * blocks; ++k) ml.state[k].store(0, std::memory_order_relaxed);
        for (size_t t = 0; t < m.triangleCount(); ++t) {
            const uint32_t* tri = &m.triangles[3 * t];
            const Vec3 &p0 = ml.P[tri[0]], &p1 = ml.P[tri[1]], &p2 = ml.P[tri[2]];
            const float edge = std::max({glm::length(p1 - p0), glm::length(p2 - p1), glm::length(p0 - p2)});
            int n = 1;
            if (spacing > 0 && std::isfinite(edge))
                n = int(std::clamp(std::ceil(edge / spacing), 1.0f, float(kMaxLatticeDivisions)));
            // Hits tell front from back by their geometric normal (the winding's); the lattice
            // by the interpolated normal. Where the two disagree the side flips.
            int8_t facing = 1;
            if (m.N.size() == ml.P.size() &&
                glm::dot(glm::cross(p1 - p0, p2 - p0), m.N[tri[0]] + m.N[tri[1]] + m.N[tri[2]]) < 0)
                facing = -1;
            ml.triangles[t] = MeshLattice::Triangle{uint32_t(total_), uint8_t(n), facing};
            total_ += size_t(n + 1) * size_t(n + 2) / 2;
        }
        meshIndex_.emplace_back(&m, mi);
    }
    std::sort(meshIndex_.begin(), meshIndex_.end());
    front_.assign(total_, Point{});
    back_.assign(total_, Point{});
}

// Shades one side of a block of triangles' lattice points, as hits seen along (or against)
// the interpolated normal.
void VertexLight::bake(const MeshLattice& ml, size_t block, bool back) const {
    const raytrace::Mesh& m = *ml.mesh;
    const glm::mat3 normalToCamera = glm::transpose(glm::mat3(ts_.cameraToWorld()));
    const size_t first = block * kBlock, last = std::min(ml.triangles.size(), first + kBlock);
    VertexHits points;
    for (size_t t = first; t < last; ++t) {
        const uint32_t* tri = &m.triangles[3 * t];
        const Vec3 &p0 = ml.P[tri[0]], &p1 = ml.P[tri[1]], &p2 = ml.P[tri[2]];
        const Vec3 ng = glm::cross(p1 - p0, p2 - p0);
        const int n = ml.triangles[t].divisions;
        for (int j = 0; j <= n; ++j)
            for (int i = 0; i + j <= n; ++i) {
                raytrace::SurfacePoint sp;
                sp.b1 = float(i) / float(n);
                sp.b2 = float(j) / float(n);
                // Points on the triangle's border lie on the mesh's edges, where another
                // surface may meet it: shaded there, their shadow rays meet that surface at
                // distance 0, within float error of the origin, and about half come out
                // blocked (Sibenik: baked hit light 1.7% darker than shaded hits). They are
                // shaded a little inside, toward the centre (as indirect rays step off grid
                // borders).
                if (i == 0 || j == 0 || i + j == n) {
                    sp.b1 += (1.0f / 3.0f - sp.b1) * kBorderPull / float(n);
                    sp.b2 += (1.0f / 3.0f - sp.b2) * kBorderPull / float(n);
                }
                const float b0 = 1 - sp.b1 - sp.b2;
                sp.P = b0 * p0 + sp.b1 * p1 + sp.b2 * p2;
                sp.Ng = ng;
                sp.N = m.N.size() == ml.P.size() ? b0 * m.N[tri[0]] + sp.b1 * m.N[tri[1]] + sp.b2 * m.N[tri[2]] : ng;
                if (m.uv.size() == ml.P.size()) sp.uv = b0 * m.uv[tri[0]] + sp.b1 * m.uv[tri[1]] + sp.b2 * m.uv[tri[2]];
                sp.user = m.user;
                sp.mesh = &m;
                sp.triangle = uint32_t(t);
                const Vec3 nn = glm::length(sp.N) > 0 ? glm::normalize(sp.N) : Vec3(0, 0, 1);
                points.points.push_back(toCameraHit(ts_, sp));
                points.normals.push_back(glm::normalize(normalToCamera * nn));
            }
    }
    std::vector<ShadeVec> I(points.points.size()), L(points.points.size(), ShadeVec(0.0f));
    std::vector<float> visibility(I.size(), 1.0f), pointLight(I.size(), 0.0f);
    HitLightProfile profile;
    profile.areaVisibility = visibility.data();
    profile.pointLight = pointLight.data();
    for (size_t k = 0; k < I.size(); ++k) I[k] = back ? points.normals[k] : -points.normals[k];
    shader_.hitRadiance(points.points.data(), I.data(), I.size(), L.data(), &context_, 1, 64, 0.2f,
                        nullptr, contrast_ < 1 ? &profile : nullptr);
    // The block's points are consecutive in the lattice.
    Point* out = (back ? back_ : front_).data() + ml.triangles[first].start;
    auto fraction = [](float f) {
        return uint16_t(std::lround(std::clamp(f, 0.0f, 1.0f) * 65535.0f));
    };
    for (size_t k = 0; k < I.size(); ++k) {
        const float sum = L[k].x + L[k].y + L[k].z;
        out[k] =
            Point{L[k], fraction(visibility[k]), fraction(sum > 0 ? pointLight[k] / sum : 0.0f)};
    }
    baked_.fetch_add(L.size(), std::memory_order_relaxed);
}

const VertexLight::MeshLattice* VertexLight::latticeOf(const raytrace::Mesh& mesh) const {
    auto it = std::lower_bound(meshIndex_.begin(), meshIndex_.end(), std::make_pair(&mesh, size_t(0)));
    if (it == meshIndex_.end() || it->first != &mesh) return nullptr;
    return &meshes_[it->second];
}

bool VertexLight::ensureBaked(const MeshLattice& ml, size_t triangle, bool back,
                              bool mayBake) const {
    const size_t block = triangle / kBlock;
    std::atomic<uint8_t>& state = ml.state[2 * block + (back ? 1 : 0)];
    if (state.load(std::memory_order_acquire) == 2) return true;
    if (!mayBake) return false;
    uint8_t idle = 0;
    if (state.compare_exchange_strong(idle, 1, std::memory_order_acq_rel)) {
        bake(ml, block, back);
        state.store(2, std::memory_order_release);
    } else {
        while (state.load(std::memory_order_acquire) != 2) std::this_thread::yield();
    }
    return true;
}

void VertexLight::cellOf(int n, float b1, float b2, size_t index[3], float weight[3]) {
    // The lattice cell holding (b1, b2), and the sub-triangle of it: linear in each.
    const float x = std::clamp(b1, 0.0f, 1.0f) * float(n), y = std::clamp(b2, 0.0f, 1.0f) * float(n);
    int i = std::min(int(x), n - 1), j = std::min(int(y), n - 1);
    if (i + j > n - 1) {  // rounding past the long edge
        if (i > 0) --i; else --j;
    }
    const float fx = x - float(i), fy = y - float(j);
    if (fx + fy <= 1 || i + j >= n - 1) {
        index[0] = latticeIndex(n, i, j);
        index[1] = latticeIndex(n, i + 1, j);
        index[2] = latticeIndex(n, i, j + 1);
        weight[0] = 1 - fx - fy;
        weight[1] = fx;
        weight[2] = fy;
    } else {
        // The cell's upper triangle (i+1, j), (i, j+1), (i+1, j+1).
        const float gx = 1 - fx, gy = 1 - fy;
        index[0] = latticeIndex(n, i + 1, j + 1);
        index[1] = latticeIndex(n, i + 1, j);
        index[2] = latticeIndex(n, i, j + 1);
        weight[0] = 1 - gx - gy;
        weight[1] = gy;
        weight[2] = gx;
    }
}

bool VertexLight::steepCell(const Point& c0, const Point& c1, const Point& c2, float contrast) {
    const float v0 = c0.visibility(), v1 = c1.visibility(), v2 = c2.visibility();
    // Area lights' shadows at half the contrast: their penumbrae are where the lattice's own
    // few samples a point leave it least sure (a penumbra under a 4-sample light: 6.4% from a
    // converged image after 4x4 blocks at the full contrast, 5.9% at half, shaded hits 5.8%).
    if (std::max({v0, v1, v2}) - std::min({v0, v1, v2}) > 0.5f * contrast) return true;
    const float p0 = c0.pointLight(), p1 = c1.pointLight(), p2 = c2.pointLight();
    const float brightest =
        std::max({c0.L.x + c0.L.y + c0.L.z, c1.L.x + c1.L.y + c1.L.z, c2.L.x + c2.L.y + c2.L.z});
    return std::max({p0, p1, p2}) - std::min({p0, p1, p2}) > contrast * brightest;
}

void VertexLight::at(const raytrace::Scene& scene, const raytrace::Hit* hits, const Vec3* dirs,
                     size_t n, ShadeVec* L, uint8_t* found, bool mayBake) const {
    // First every hit's lattice points, with their cache lines asked for; then the sums, by
    // when the first of those lines have come.
    struct Lookup {
        const Point* side;
        size_t index[3];
        float weight[3];
    };
    constexpr size_t kBatch = 64;
    Lookup lookups[kBatch];
    size_t contrasted = 0;
    for (size_t first = 0; first < n; first += kBatch) {
        const size_t last = std::min(n, first + kBatch);
        for (size_t k = first; k < last; ++k) {
            const raytrace::Hit& hit = hits[k];
            found[k] = 0;
            if (!hit.valid() || hit.instance != raytrace::kNone) continue;
            const MeshLattice* ml = latticeOf(scene.mesh(hit));
            if (!ml || hit.triangle == raytrace::kNone || hit.triangle >= ml->triangles.size()) continue;
            const MeshLattice::Triangle& tl = ml->triangles[hit.triangle];
            const bool back = float(tl.facing) * glm::dot(hit.Ng, dirs[k]) > 0;
            if (!ensureBaked(*ml, hit.triangle, back, mayBake)) continue;
            Lookup& l = lookups[k - first];
            l.side = (back ? back_ : front_).data() + tl.start;
            cellOf(tl.divisions, hit.b1, hit.b2, l.index, l.weight);
            for (int c = 0; c < 3; ++c) __builtin_prefetch(l.side + l.index[c]);
            found[k] = 1;
        }
        for (size_t k = first; k < last; ++k) {
            if (!found[k]) continue;
            const Lookup& l = lookups[k - first];
            const Point &c0 = l.side[l.index[0]], &c1 = l.side[l.index[1]],
                        &c2 = l.side[l.index[2]];
            // Linear interpolation across a shadow's edge smears it, and a corner on the
            // wrong side of it darkens or lights the whole cell: Sibenik's baked light came
            // out 0.9% dark and 3.1% from the reference, where shaded hits give 2.1%. Such
            // cells (8% of the hits there) are shaded at the hit, and so are cells near a
            // point light, whose fall-off they cannot follow. (Comparing the corners' whole
            // light did both, but an area light's 4 samples a point set 74% of an area-lit
            // box's hits off, shading them to no gain: 1.20 s and 1.71% against 0.94 s and
            // 1.63%.)
            if (contrast_ < 1 && steepCell(c0, c1, c2, contrast_)) {
                found[k] = 0;
                ++contrasted;
                continue;
            }
            L[k] = l.weight[0] * c0.L + l.weight[1] * c1.L + l.weight[2] * c2.L;
        }
    }
    if (contrasted) contrasted_.fetch_add(contrasted, std::memory_order_relaxed);
}

}  // namespace reyes
