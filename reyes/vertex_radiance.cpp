#include "reyes/vertex_radiance.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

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
    tbb::parallel_for(size_t(0), out.size(), [&](size_t i) { out[i] = scene.worldVertices(i); });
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
    tbb::parallel_for(tbb::blocked_range<size_t>(0, v.points.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
        std::vector<ShadeVec> I(r.size()), L(r.size(), ShadeVec(0.0f));
        for (size_t k = 0; k < r.size(); ++k) I[k] = back ? v.normals[r.begin() + k] : -v.normals[r.begin() + k];
        shader.hitRadiance(v.points.data() + r.begin(), I.data(), r.size(), L.data(), &context, 1, 64, 0.2f);
        for (size_t k = 0; k < r.size(); ++k) out[r.begin() + k] = L[k];
    });
    return out;
}

VertexLight::VertexLight(const TraceScene& ts, const HitShader& shader, const IrradianceContext& context)
    : vertices_(vertexHits(ts, worldVertices(ts.rays()))),
      front_(vertexRadiance(shader, context, vertices_, false)),
      back_(vertexRadiance(shader, context, vertices_, true)) {
    const raytrace::Scene& scene = ts.rays();
    for (size_t mi = 0; mi < scene.worldMeshCount(); ++mi)
        if (const raytrace::Mesh* m = scene.worldMesh(mi))
            if (vertices_.meshStart[mi + 1] > vertices_.meshStart[mi]) meshIndex_[m] = mi;
}

bool VertexLight::at(const raytrace::SurfacePoint& hit, const ShadeVec& I, ShadeVec& L) const {
    auto it = meshIndex_.find(hit.mesh);
    if (it == meshIndex_.end() || hit.triangle == raytrace::kNone) return false;
    const raytrace::Mesh& m = *hit.mesh;
    const size_t base = vertices_.meshStart[it->second];
    const uint32_t* tri = &m.triangles[3 * size_t(hit.triangle)];
    // The side the ray arrives on: against the interpolated normal is the front.
    const std::vector<ShadeVec>& side = glm::dot(hit.N, I) <= 0 ? front_ : back_;
    const float b0 = 1 - hit.b1 - hit.b2;
    L = b0 * side[base + tri[0]] + hit.b1 * side[base + tri[1]] + hit.b2 * side[base + tri[2]];
    return true;
}

}  // namespace reyes
