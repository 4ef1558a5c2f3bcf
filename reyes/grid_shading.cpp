// A diced grid becomes a shaded grid in named steps: its geometry in camera space, its
// primitive variables, the shaders (displacement, surface, atmosphere) with what they move,
// the AOVs, the times it moves through and its raster positions then, and the micropolygons
// the hider may skip.
#include <algorithm>
#include <cmath>
#include <optional>

#include "reyes/frame_renderer.h"

namespace reyes {

namespace {

// Object-space positions at time t, between deformation keys.
void positionsAt(const DicedGrid& d, float t, std::vector<Vec3>& out) {
    const size_t n = d.count();
    const auto& kt = d.keyTimes;
    if (kt.size() <= 1 || t <= kt.front()) {
        out = d.P.front();
        return;
    }
    if (t >= kt.back()) {
        out = d.P.back();
        return;
    }
    size_t k = size_t(std::upper_bound(kt.begin(), kt.end(), t) - kt.begin()) - 1;
    float f = (t - kt[k]) / (kt[k + 1] - kt[k]);
    out.resize(n);
    for (size_t i = 0; i < n; ++i) out[i] = d.P[k][i] + (d.P[k + 1][i] - d.P[k][i]) * f;
}

// The grid at shutter open in camera space: positions, derivatives, true and shading normals
// (turned round where the primitive's handedness says so), I, and the surface parameters.
// `geometryOnly`: where the surface is and which way it faces (Sides 1), not its derivatives
// or shading normals (the visibility pass without displacement).
void cameraSpaceGeometry(const DicedGrid& d, const PrimState& prim, const std::vector<Vec3>& Pobj,
                         bool perspective, bool geometryOnly, ShadingGrid& g) {
    const size_t n = d.count();
    const Mat4& M = prim.open;
    g.nu = d.nu;
    g.nv = d.nv;
    g.P.resize(n);
    g.Ng.resize(n);
    g.N.resize(n);
    g.dPdu.resize(n);
    g.dPdv.resize(n);
    g.I.resize(n);
    Mat4 normalMatrix = glm::transpose(prim.openInverse);
    float flip = prim.flip ? -1.0f : 1.0f;
    for (size_t i = 0; i < n; ++i) {
        g.P[i] = transformPoint(M, Pobj[i]);
        if (!geometryOnly) {
            g.dPdu[i] = transformVector(M, d.dPdu[i]);
            g.dPdv[i] = transformVector(M, d.dPdv[i]);
        }
        Vec3 ng = flip * transformVector(normalMatrix, d.Ng[i]);
        float len = glm::length(ng);
        g.Ng[i] = len > 0 ? ng / len : Vec3(0.0f);
        g.I[i] = perspective ? g.P[i] : Vec3(0, 0, g.P[i].z);
    }
    // Degenerate points (poles, collapsed corners): the normal of a neighbour.
    for (int j = 0; j <= d.nv; ++j)
        for (int i = 0; i <= d.nu; ++i) {
            size_t k = d.index(i, j);
            if (glm::dot(g.Ng[k], g.Ng[k]) > 0) continue;
            for (int r = 1; r <= std::max(d.nu, d.nv) && glm::dot(g.Ng[k], g.Ng[k]) == 0; ++r)
                for (int dj = -r; dj <= r; ++dj)
                    for (int di = -r; di <= r; ++di) {
                        int ii = i + di, jj = j + dj;
                        if (ii < 0 || jj < 0 || ii > d.nu || jj > d.nv) continue;
                        const Vec3& c = g.Ng[d.index(ii, jj)];
                        if (glm::dot(g.Ng[k], g.Ng[k]) == 0 && glm::dot(c, c) > 0) g.Ng[k] = c;
                    }
        }
    if (d.hasN && !geometryOnly) {
        for (size_t i = 0; i < n; ++i) {
            Vec3 nn = flip * transformVector(normalMatrix, d.N[i]);
            float len = glm::length(nn);
            g.N[i] = len > 0 ? nn / len : g.Ng[i];
        }
    } else {
        g.N = g.Ng;
    }
    g.u = d.u;
    g.v = d.v;
    g.du = d.du;
    g.dv = d.dv;
}

// The primitive variables, moved over from the diced grid (done with once shaded), in camera
// space where they are geometric; Ci and Oi to start from.
void takePrimitiveVariables(DicedGrid& d, const PrimState& prim, bool geometryOnly,
                            ShadingGrid& g) {
    const size_t n = d.count();
    const Mat4& M = prim.open;
    const Mat4 normalMatrix = glm::transpose(prim.openInverse);
    if (d.s.size() == n)
        g.s = std::move(d.s);
    else
        g.s.assign(n, 0.0f);
    if (d.t.size() == n)
        g.t = std::move(d.t);
    else
        g.t.assign(n, 0.0f);
    if (d.Cs.size() == n)
        g.Cs = std::move(d.Cs);
    else
        g.Cs.assign(n, prim.attrs->color);
    if (d.Os.size() == n)
        g.Os = std::move(d.Os);
    else
        g.Os.assign(n, prim.attrs->opacity);
    for (GridVar& v : d.vars) {
        if (!v.strings.empty()) continue;
        ShadingVar sv;
        sv.name = v.name;
        sv.components = v.components;
        sv.uniform = v.uniform;
        sv.values = std::move(v.values);
        // Points, vectors and normals are given in object space and reach shaders in the
        // current (camera) space, as P does (RISpec §4: Pref for sticky textures).
        const ParamType type = v.decl.type;
        if (v.components == 3 && !geometryOnly &&
            (type == ParamType::Point || type == ParamType::Vector || type == ParamType::Normal)) {
            for (size_t i = 0; i + 2 < sv.values.size(); i += 3) {
                Vec3 x(sv.values[i], sv.values[i + 1], sv.values[i + 2]);
                x = type == ParamType::Point    ? transformPoint(M, x)
                    : type == ParamType::Vector ? transformVector(M, x)
                                                : transformVector(normalMatrix, x);
                sv.values[i] = x.x;
                sv.values[i + 1] = x.y;
                sv.values[i + 2] = x.z;
            }
        }
        g.inputs.push_back(std::move(sv));
    }
    g.Ci.assign(n, Vec3(0.0f));
    g.Oi.assign(n, Vec3(1.0f));
    g.surface = d.disk.empty();  // RiPoints' grids are separate disks
    g.flipCalculatedNormals = prim.flipCalculatedNormals;
}

// The times a grid's raster positions are taken at: shutter open, the transformation's and
// deformation's keys inside the shutter, and close when it moves.
std::vector<float> motionTimes(const DicedGrid& d, const PrimState& prim,
                               const std::vector<Vec3>& Pobj, const Camera& camera) {
    const float open = camera.shutterOpen(), close = camera.shutterClose();
    std::vector<float> times{open};
    if (close > open) {
        for (float t : prim.objectToCamera.times())
            if (t > open && t < close) times.push_back(t);
        for (float t : d.keyTimes)
            if (t > open && t < close) times.push_back(t);
        bool moves = prim.objectToCamera.moving() || d.keyTimes.size() > 1;
        if (moves) times.push_back(close);
        std::sort(times.begin(), times.end());
        times.erase(std::unique(times.begin(), times.end()), times.end());
        if (prim.objectToCamera.moving()) {
            // Rotations are not linear, nor is perspective when depth changes: subdivide such
            // segments so that micropolygons follow the arc. A translation at about constant
            // depth moves raster positions linearly and needs no more than its ends.
            const Vec3 probe = Pobj.empty() ? Vec3(0.0f) : Pobj[Pobj.size() / 2];
            std::vector<float> fine;
            for (size_t k = 0; k + 1 < times.size(); ++k) {
                Mat4 a = prim.objectToCamera.at(times[k]), b = prim.objectToCamera.at(times[k + 1]);
                float change = 0, scale = 0;
                for (int c = 0; c < 3; ++c)
                    for (int r = 0; r < 3; ++r) {
                        change = std::max(change, std::fabs(a[c][r] - b[c][r]));
                        scale = std::max(scale, std::fabs(a[c][r]));
                    }
                float za = transformPoint(a, probe).z, zb = transformPoint(b, probe).z;
                bool linear =
                    change <= 1e-5f * scale && camera.perspective()
                        ? std::fabs(za - zb) <=
                              0.01f * std::max(1e-6f, std::min(std::fabs(za), std::fabs(zb)))
                        : change <= 1e-5f * scale;
                int parts = linear ? 1 : 4;
                for (int q = 0; q < parts; ++q)
                    fine.push_back(times[k] + (times[k + 1] - times[k]) * float(q) / float(parts));
            }
            fine.push_back(times.back());
            times = fine;
        }
    }
    return times;
}

// Raster positions at every motion time (transform samples and deformation keys), the grid's
// raster bound and depth range; `behind`: the vertices before the eye plane at some time.
void rasterPositions(const DicedGrid& d, const PrimState& prim, const std::vector<Vec3>& Pobj,
                     const std::vector<float>& times, const Camera& camera, ShadedGrid& s,
                     std::vector<uint8_t>& behind) {
    const size_t n = d.count();
    const Mat4& M = prim.open;
    s.times = times;
    s.pos.resize(times.size() * n);
    s.zmin = kInfinity;
    s.zmax = -kInfinity;
    std::vector<Vec3> Pt;
    for (size_t k = 0; k < times.size(); ++k) {
        Mat4 Mt = k == 0 ? M : prim.objectToCamera.at(times[k]);
        if (k == 0)
            Pt = Pobj;
        else
            positionsAt(d, times[k], Pt);
        for (size_t i = 0; i < n; ++i) {
            Vec3 pc = transformPoint(Mt, Pt[i]);
            // Between the eye plane and the near clipping plane: projected; the samples clip.
            if (pc.z < camera.eyePlane()) {
                behind[i] = 1;
                s.pos[k * n + i] = Vec3(0, 0, pc.z);
                continue;
            }
            Vec3 r = camera.toRaster(pc);
            s.pos[k * n + i] = r;
            s.bound.extend(Vec2(r));
            s.zmin = std::min(s.zmin, r.z);
            s.zmax = std::max(s.zmax, r.z);
        }
    }
}

// Micropolygons to skip: left out by the surface, behind the eye, or facing away under
// Sides 1; of a CSG solid's, which face away (where a ray leaves the solid).
void cullMicropolygons(const DicedGrid& d, const PrimState& prim, const ShadingGrid& g,
                       const std::vector<uint8_t>& behind, ShadedGrid& s) {
    s.skip = d.skip.size() == size_t(d.nu) * size_t(d.nv)
                 ? d.skip
                 : std::vector<uint8_t>(size_t(d.nu) * size_t(d.nv), 0);
    s.disk = d.disk;
    bool oneSided = prim.attrs->sides == 1;
    // A CSG solid's surfaces are all kept: which face is seen depends on the other solids;
    // facing away, a micropolygon is where a ray leaves the solid.
    s.csg = prim.attrs->csgSolid;
    if (s.csg >= 0) {
        s.back.assign(s.skip.size(), 0);
        for (int j = 0; j < d.nv; ++j)
            for (int i = 0; i < d.nu; ++i) {
                size_t v00 = d.index(i, j), v10 = d.index(i + 1, j), v01 = d.index(i, j + 1),
                       v11 = d.index(i + 1, j + 1);
                Vec3 nrm = g.Ng[v00] + g.Ng[v10] + g.Ng[v01] + g.Ng[v11];
                Vec3 eye = g.I[v00] + g.I[v10] + g.I[v01] + g.I[v11];
                s.back[size_t(j) * size_t(d.nu) + size_t(i)] = glm::dot(nrm, eye) > 0;
            }
        oneSided = false;
    }
    for (int j = 0; j < d.nv; ++j)
        for (int i = 0; i < d.nu; ++i) {
            size_t v00 = d.index(i, j), v10 = d.index(i + 1, j), v01 = d.index(i, j + 1),
                   v11 = d.index(i + 1, j + 1);
            uint8_t& skip = s.skip[size_t(j) * size_t(d.nu) + size_t(i)];
            if (skip) continue;
            if (behind[v00] || behind[v10] || behind[v01] || behind[v11]) {
                skip = 1;
                continue;
            }
            if (oneSided) {
                Vec3 nrm = g.Ng[v00] + g.Ng[v10] + g.Ng[v01] + g.Ng[v11];
                Vec3 eye = g.I[v00] + g.I[v10] + g.I[v01] + g.I[v11];
                if (glm::dot(nrm, eye) > 0) skip = 1;
            }
        }
}

}  // namespace

std::shared_ptr<ShadedGrid> FrameRenderer::shade(DicedGrid& d, const PrimState& prim, uint64_t key,
                                                 const Bucket& bucket) {
    const size_t n = d.count();
    std::vector<Vec3> Pobj;
    positionsAt(d, camera_.shutterOpen(), Pobj);
    // The visibility pass without displacement needs only where the surface is.
    const bool geometryOnly = !pass_.shadesSurfaces && !prim.displacement;
    ShadingGrid g;
    cameraSpaceGeometry(d, prim, Pobj, camera_.perspective(), geometryOnly, g);
    takePrimitiveVariables(d, prim, geometryOnly, g);
    runShaders(d, prim, Pobj, bucket, geometryOnly, g);

    auto out = std::make_shared<ShadedGrid>();
    ShadedGrid& s = *out;
    s.nu = d.nu;
    s.nv = d.nv;
    s.key = key;
    s.smooth = prim.attrs->smoothShading;
    s.matte = prim.attrs->matte;
    s.C = std::move(g.Ci);
    s.O = std::move(g.Oi);
    if (pass_.leavesVisibleDepth && !pass_.shadesSurfaces && g.Ng.size() == n && g.I.size() == n) {
        // The visibility pass shows no colours: C says where the surface is seen from behind
        // (the far side of a closed object, or an open one seen from its back).
        s.C.assign(n, Vec3(0.0f));
        for (size_t i = 0; i < n; ++i)
            if (glm::dot(g.Ng[i], g.I[i]) > 0) s.C[i] = Vec3(1.0f);
    }
    s.opaque = std::all_of(s.O.begin(), s.O.end(),
                           [](const Vec3& o) { return o.x >= 1 && o.y >= 1 && o.z >= 1; });
    if (d.trimmable && prim.trim) {
        s.trim = prim.trim;
        s.uv.resize(n);
        for (size_t i = 0; i < n; ++i) s.uv[i] = Vec2(d.u[i], d.v[i]);
    }
    collectAovs(g, s);
    std::vector<uint8_t> behind(n, 0);
    rasterPositions(d, prim, Pobj, motionTimes(d, prim, Pobj, camera_), camera_, s, behind);
    cullMicropolygons(d, prim, g, behind, s);
    if (camera_.depthOfField()) {
        float r = camera_.maxCoc(s.zmin, s.zmax);
        s.bound.min -= Vec2(r, r * camera_.cocAspect());
        s.bound.max += Vec2(r, r * camera_.cocAspect());
    }
    prepareForSampling(s, camera_);
    return out;
}

// The shaders of the pass: displacement (which moves P and every motion key with it), the
// surface shader (which may move P too), emission of area lights, the atmosphere.
void FrameRenderer::runShaders(DicedGrid& d, const PrimState& prim, std::vector<Vec3>& Pobj,
                               const Bucket& bucket, bool geometryOnly, ShadingGrid& g) {
    const size_t n = d.count();
    const Mat4& M = prim.open;
    const float open = camera_.shutterOpen();
    const bool perspective = camera_.perspective();
    // The visibility pass runs no surface shaders: without displacement, nothing to serve.
    std::optional<GridServices> services;
    IrradianceContext irradiance;
    if (!geometryOnly) {
        // The prepass keeps only the records its shaders make: their direct light (a shadow
        // ray per light and point) would be thrown away, so they see no lights.
        services.emplace(pass_.lit ? prim.lights : lights_none_, frame_, M, open, *prim.attrs,
                         textures_.get(), camera_);
        services->enableRays(this, prim.ctx.get(), 0);
        // Camera rays come through the atmosphere; opposite lies the surface's inside when
        // the camera sees its outside (by the grid's first point), its outside otherwise.
        const bool seenFromOutside = g.Ng.empty() || glm::dot(g.I[0], g.Ng[0]) <= 0;
        services->setVolumes(prim.atmosphere.get(), prim.atmosphere.get(),
                             seenFromOutside ? prim.interior.get() : prim.exterior.get(),
                             prim.interior.get(), prim.exterior.get());
        services->setAreaLights(&areaLights_);
        irradiance = irradianceFor(bucket);
        services->setIrradiance(&irradiance);
    }
    // Displacement at shutter open moves P (and sets N); the same object-space offset moves
    // every motion key, so the displaced surface blurs as the undisplaced one would. Surface
    // shaders may move P too (displacement written inside the surface shader): the same rule.
    auto followMovedP = [&](std::vector<Vec3>& before, std::vector<Vec3>& ngBefore) {
        bool moved = false;
        for (size_t i = 0; i < n; ++i) {
            Vec3 delta = transformVector(prim.openInverse, g.P[i] - before[i]);
            if (delta == Vec3(0.0f)) continue;
            moved = true;
            Pobj[i] += delta;
            for (auto& key : d.P) key[i] += delta;
        }
        if (moved) {
            // The true normal of the displaced surface, on the side the old one faced.
            std::vector<Vec3> ng;
            calculateNormals(g, g.P, ng);
            for (size_t i = 0; i < n; ++i) {
                float len = glm::length(ng[i]);
                if (len == 0) continue;
                Vec3 u = ng[i] / len;
                g.Ng[i] = glm::dot(u, g.Ng[i]) < 0 ? -u : u;
            }
            for (size_t i = 0; i < n; ++i)
                if (perspective)
                    g.I[i] = g.P[i];
                else
                    g.I[i] = Vec3(0, 0, g.P[i].z);
            // Irradiance records stay on the undisplaced surface (§3.2.3).
            if (g.Pbase.empty()) {
                g.Pbase = std::move(before);
                g.Nbase = std::move(ngBefore);
            }
        }
    };
    if (prim.displacement) {
        std::vector<Vec3> before = g.P, ngBefore = g.Ng;
        prim.displacement->run(g, *services);
        followMovedP(before, ngBefore);
    }
    if (!pass_.shadesSurfaces) {
        // Only where surfaces are: no shading.
        std::fill(g.Ci.begin(), g.Ci.end(), Vec3(0.0f));
        std::fill(g.Oi.begin(), g.Oi.end(), Vec3(1.0f));
    } else {
        std::vector<Vec3> before, ngBefore;
        const bool surfaceMovesP = prim.surface->writes("P");
        if (surfaceMovesP) before = g.P, ngBefore = g.Ng;
        prim.surface->run(g, *services);
        if (surfaceMovesP) followMovedP(before, ngBefore);
        addEmission(prim, g, lightShapeArea(prim));
        // The atmosphere between the eye and the surface changes what the surface sends.
        if (prim.atmosphere) prim.atmosphere->run(g, *services);
    }
}

// AOV values per vertex, from shader outputs, primitive variables or standard variables.
void FrameRenderer::collectAovs(ShadingGrid& g, ShadedGrid& s) {
    const size_t n = g.count();
    s.aovSize = aovSize_;
    if (aovSize_) {
        s.aov.assign(n * size_t(aovSize_), 0.0f);
        for (const AovSpec& a : aovs_) {
            auto put3 = [&](const std::vector<Vec3>& src) {
                for (size_t i = 0; i < n; ++i)
                    for (int c = 0; c < std::min(3, a.size); ++c)
                        s.aov[i * size_t(aovSize_) + size_t(a.offset + c)] = src[i][c];
            };
            auto put1 = [&](const std::vector<float>& src) {
                for (size_t i = 0; i < n; ++i)
                    s.aov[i * size_t(aovSize_) + size_t(a.offset)] = src[i];
            };
            const ShadingVar* var = g.findOutput(a.name);
            if (!var) var = g.findInput(a.name);
            if (var) {
                for (size_t i = 0; i < n; ++i)
                    for (int c = 0; c < a.size && c < var->components; ++c)
                        s.aov[i * size_t(aovSize_) + size_t(a.offset + c)] =
                            var->values[(var->uniform ? 0 : i) * size_t(var->components) +
                                        size_t(c)];
                continue;
            }
            const std::string& nm = a.name;
            if (nm == "P")
                put3(g.P);
            else if (nm == "N")
                put3(g.N);
            else if (nm == "Ng")
                put3(g.Ng);
            else if (nm == "dPdu")
                put3(g.dPdu);
            else if (nm == "dPdv")
                put3(g.dPdv);
            else if (nm == "I")
                put3(g.I);
            else if (nm == "Cs")
                put3(g.Cs);
            else if (nm == "Os")
                put3(g.Os);
            else if (nm == "Oi")
                put3(s.O);
            else if (nm == "s")
                put1(g.s);
            else if (nm == "t")
                put1(g.t);
            else if (nm == "u")
                put1(g.u);
            else if (nm == "v")
                put1(g.v);
            else if (nm == "du")
                put1(std::vector<float>(n, g.du));
            else if (nm == "dv")
                put1(std::vector<float>(n, g.dv));
            else
                warnOnce("Display: nothing provides the AOV \"" + nm + "\"; it is black",
                         SourceLoc{});
        }
    }
}

// False where a camera-space point is certainly hidden: behind the farthest depth the
// visibility pass saw in the 3 x 3 pixels around it (a grid point's micropolygons reach its
// neighbours), or on the far side of its object where no pixel near saw a surface from behind.
bool FrameRenderer::maybeVisible(const ShadeVec& p, bool farSide) const {
    if (camera_.perspective() && p.z < camera_.hither()) return false;
    const Vec3 r = camera_.toRaster(p);
    const int px = int(std::floor(r.x)), py = int(std::floor(r.y));
    const int cw = camera_.cropX1 - camera_.cropX0;
    float farthest = -1;
    bool inside = false, backSeen = false, empty = false;
    // The 3 x 3 pixels around: a grid point's micropolygons reach its neighbours.
    for (int y = py - 1; y <= py + 1; ++y)
        for (int x = px - 1; x <= px + 1; ++x) {
            if (x < camera_.cropX0 || x >= camera_.cropX1 || y < camera_.cropY0 ||
                y >= camera_.cropY1)
                continue;
            inside = true;
            const size_t at = size_t(y - camera_.cropY0) * size_t(cw) + size_t(x - camera_.cropX0);
            const float z = visibleDepth_[at];
            backSeen = backSeen || visibleBack_[at];
            if (z >= 1e30f)
                empty = true;  // an empty pixel: nothing in front
            else
                farthest = std::max(farthest, z);
        }
    if (!inside) return false;  // off the image
    // A point seen from behind shows only where some surface was seen so: along a
    // closed object's silhouette the pixels around see its front and what lies
    // behind it, never its far side.
    if (farSide && !backSeen) return false;
    return empty || p.z <= farthest * 1.002f + 1e-4f;
}

float FrameRenderer::pixelSizeAt(const ShadeVec& p) const {
    // The raster footprint of a camera-space step at p.
    const float step = std::max(1e-4f, 1e-3f * std::fabs(p.z));
    if (camera_.perspective() && p.z < camera_.hither()) return 0.0f;
    Vec3 a = camera_.toRaster(p), c = camera_.toRaster(p + Vec3(step, 0, 0));
    const float pixels = std::fabs(c.x - a.x);
    return pixels > 0 ? step / pixels : 0.0f;
}

IrradianceContext FrameRenderer::irradianceFor(const Bucket& b) const {
    BucketCacheView view;
    view.i = b.i;
    view.j = b.j;
    view.finalPass = pass_.kind == PassKind::Final;
    view.perspective = camera_.perspective();
    view.pixelSize = [this](const ShadeVec& p) { return pixelSizeAt(p); };
    if (haveDepth_) {
        view.maybeVisible = [this](const ShadeVec& p, bool farSide) {
            return maybeVisible(p, farSide);
        };
    }
    return ic_->bucketContext(view, textures_.get());
}

}  // namespace reyes
