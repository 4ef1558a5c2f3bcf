// Building the Embree scene: one triangle geometry per mesh (multi-segment motion when it has
// several keys), prototypes as their own scenes placed by instance geometries.
#include "raytrace/scene.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include "raytrace/scene_impl.h"
#include "util/diagnostics.h"

namespace raytrace {

namespace {

void reportError(void*, RTCError code, const char* what) {
    // Embree errors are programming errors here (bad buffers, bad calls): say so loudly.
    reyes::runtimeWarning(
        reyes::SourceLoc{},
        "raytrace: Embree error " + std::to_string(int(code)) + ": " + (what ? what : ""));
}

// One device for the process: creating an Embree device is costly (ISA detection, thread
// setup) and devices share nothing we need to keep apart.
RTCDevice sharedDevice() {
    static RTCDevice device = [] {
        RTCDevice d = rtcNewDevice("verbose=0");
        if (!d) throw std::runtime_error("raytrace: cannot create an Embree device");
        rtcSetDeviceErrorFunction(d, reportError, nullptr);
        return d;
    }();
    return device;
}

// Non-finite or degenerate keys would trip the asserts compiled into Debian's Embree.
bool finite(const Vec3& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

}  // namespace

Scene::Impl::Impl() : device(sharedDevice()) {
    scene = rtcNewScene(device);
    // The context filter does the ray offsetting; the scene must allow it. The world is
    // built once a frame and then serves millions of incoherent rays: the best build.
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
}

Scene::Impl::~Impl() {
    for (RTCScene s : prototypeScenes) rtcReleaseScene(s);
    if (scene) rtcReleaseScene(scene);
}

RTCGeometry Scene::Impl::makeGeometry(Mesh& m) {
    const size_t keys = std::max<size_t>(1, m.P.size());
    const size_t nv = m.vertexCount(), nt = m.triangleCount();
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryTimeStepCount(g, unsigned(keys));
    if (keys > 1) rtcSetGeometryTimeRange(g, m.timeBegin, m.timeEnd);
    for (size_t k = 0; k < keys; ++k) {
        // Embree reads vertices with 16-byte loads: its own buffers are padded for that.
        auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
            g, RTC_BUFFER_TYPE_VERTEX, unsigned(k), RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
        const std::vector<Vec3>& src = m.P[std::min(k, m.P.size() - 1)];
        for (size_t i = 0; i < nv; ++i) {
            Vec3 p = finite(src[i]) ? src[i] : Vec3(0.0f);
            v[3 * i] = p.x;
            v[3 * i + 1] = p.y;
            v[3 * i + 2] = p.z;
        }
    }
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt));
    std::memcpy(idx, m.triangles.data(), nt * 3 * sizeof(unsigned));
    rtcSetGeometryMask(g, m.mask);
    // Static meshes get Embree's spatial-split build: a few times the build time, small
    // beside the hemisphere rays they then serve (Sibenik at 500x500: 0.02 -> 0.07 s to
    // build, 6-12% off the render, side by side). Moving ones keep the medium build.
    rtcSetGeometryBuildQuality(g, keys > 1 ? RTC_BUILD_QUALITY_MEDIUM : RTC_BUILD_QUALITY_HIGH);
    rtcCommitGeometry(g);
    // Positions live in Embree now; hits are placed from the ray, not from the vertices.
    std::vector<std::vector<Vec3>>().swap(m.P);
    return g;
}

Scene::Scene() : impl_(std::make_unique<Impl>()) {}
Scene::~Scene() = default;

uint32_t Scene::add(Mesh mesh) {
    auto m = std::make_unique<Mesh>(std::move(mesh));
    if (glm::any(glm::lessThan(m->opacity, Vec3(1.0f)))) translucent_ = true;
    stats_.triangles += m->triangleCount();
    ++stats_.meshes;
    RTCGeometry g = impl_->makeGeometry(*m);
    unsigned id = rtcAttachGeometry(impl_->scene, g);
    rtcReleaseGeometry(g);
    if (impl_->meshes.size() <= id) impl_->meshes.resize(id + 1);
    if (impl_->instances.size() <= id) impl_->instances.resize(id + 1);
    impl_->meshes[id] = std::move(m);
    return id;
}

uint32_t Scene::addPrototype(std::vector<Mesh> meshes) {
    Impl::Prototype proto;
    RTCScene s = rtcNewScene(impl_->device);
    rtcSetSceneFlags(s, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
    rtcSetSceneBuildQuality(s, RTC_BUILD_QUALITY_HIGH);
    for (Mesh& mesh : meshes) {
        auto m = std::make_unique<Mesh>(std::move(mesh));
        if (glm::any(glm::lessThan(m->opacity, Vec3(1.0f)))) translucent_ = true;
        proto.triangles += m->triangleCount();
        RTCGeometry g = impl_->makeGeometry(*m);
        unsigned id = rtcAttachGeometry(s, g);
        rtcReleaseGeometry(g);
        if (proto.meshes.size() <= id) proto.meshes.resize(id + 1);
        proto.meshes[id] = std::move(m);
    }
    impl_->prototypeScenes.push_back(s);
    impl_->prototypes.push_back(std::move(proto));
    return uint32_t(impl_->prototypes.size() - 1);
}

uint32_t Scene::addInstance(uint32_t prototype, const std::vector<Mat4>& objectToWorld,
                            float timeBegin, float timeEnd, uint32_t mask, uint32_t user) {
    if (prototype >= impl_->prototypes.size() || objectToWorld.empty())
        throw std::invalid_argument("raytrace: addInstance of an unknown prototype");
    RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(g, impl_->prototypeScenes[prototype]);
    rtcSetGeometryTimeStepCount(g, unsigned(objectToWorld.size()));
    if (objectToWorld.size() > 1) rtcSetGeometryTimeRange(g, timeBegin, timeEnd);
    for (size_t k = 0; k < objectToWorld.size(); ++k)
        rtcSetGeometryTransform(g, unsigned(k), RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR,
                                &objectToWorld[k][0][0]);
    rtcSetGeometryMask(g, mask);
    rtcCommitGeometry(g);
    unsigned id = rtcAttachGeometry(impl_->scene, g);
    if (impl_->meshes.size() <= id) impl_->meshes.resize(id + 1);
    if (impl_->instances.size() <= id) impl_->instances.resize(id + 1);
    impl_->instances[id] = std::make_unique<Impl::Instance>(Impl::Instance{prototype, g, user});
    stats_.instancedTriangles += impl_->prototypes[prototype].triangles;
    ++stats_.instances;
    rtcReleaseGeometry(g);  // the scene holds it (and the instance entry keeps the handle)
    return id;
}

void Scene::commit() {
    auto t0 = std::chrono::steady_clock::now();
    // Prototypes first: an instance's bound comes from its committed scene.
    for (RTCScene s : impl_->prototypeScenes) rtcCommitScene(s);
    rtcCommitScene(impl_->scene);
    stats_.buildSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    impl_->committed = true;
}

bool Scene::empty() const { return stats_.meshes == 0 && stats_.instances == 0; }

bool Scene::bounds(Vec3& lower, Vec3& upper) const {
    if (empty() || !impl_->scene) return false;
    RTCBounds b;
    rtcGetSceneBounds(impl_->scene, &b);
    lower = Vec3(b.lower_x, b.lower_y, b.lower_z);
    upper = Vec3(b.upper_x, b.upper_y, b.upper_z);
    return lower.x <= upper.x;
}

float Scene::offsetFor(const Mesh& m, float floor) {
    // "Slightly greater than the maximum distance between the original and coarse geometry"
    // (book §3.2.1): a quarter more, and a relative margin for float rounding.
    return std::max(floor, m.errorBound * 1.25f);
}

const Mesh& Scene::mesh(const Hit& hit) const {
    if (hit.instance != kNone) {
        const Impl::Instance& inst = *impl_->instances[hit.instance];
        return *impl_->prototypes[inst.prototype].meshes[hit.mesh];
    }
    return *impl_->meshes[hit.mesh];
}

size_t Scene::worldMeshCount() const { return impl_->meshes.size(); }
const Mesh* Scene::worldMesh(size_t i) const { return i < impl_->meshes.size() ? impl_->meshes[i].get() : nullptr; }

std::vector<Vec3> Scene::worldVertices(size_t i) const {
    std::vector<Vec3> out;
    const Mesh* m = worldMesh(i);
    if (!m || m->triangles.empty()) return out;
    const uint32_t count = *std::max_element(m->triangles.begin(), m->triangles.end()) + 1;
    RTCGeometry g = rtcGetGeometry(impl_->scene, unsigned(i));
    const auto* v = static_cast<const float*>(rtcGetGeometryBufferData(g, RTC_BUFFER_TYPE_VERTEX, 0));
    if (!v) return out;
    out.resize(count);
    for (uint32_t k = 0; k < count; ++k) out[k] = Vec3(v[3 * k], v[3 * k + 1], v[3 * k + 2]);
    return out;
}

SurfacePoint Scene::surface(const Ray& ray, const Hit& hit) const {
    SurfacePoint sp;
    const Mesh& m = mesh(hit);
    sp.mesh = &m;
    sp.user = m.user;
    sp.triangle = hit.triangle;
    sp.b1 = hit.b1;
    sp.b2 = hit.b2;
    sp.P = ray.org + hit.t * ray.dir;
    sp.Ng = hit.Ng;
    const uint32_t* tri = &m.triangles[size_t(hit.triangle) * 3];
    const float w0 = 1.0f - hit.b1 - hit.b2;
    if (!m.uv.empty())
        sp.uv = w0 * m.uv[tri[0]] + hit.b1 * m.uv[tri[1]] + hit.b2 * m.uv[tri[2]];
    Vec3 N = sp.Ng;
    if (!m.N.empty()) {
        N = w0 * m.N[tri[0]] + hit.b1 * m.N[tri[1]] + hit.b2 * m.N[tri[2]];
        if (hit.instance != kNone) {
            const Impl::Instance& inst = *impl_->instances[hit.instance];
            if (inst.user != kNone) sp.user = inst.user;
            Mat4 xf;
            rtcGetGeometryTransform(inst.geometry, ray.time, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR,
                                    &xf[0][0]);
            N = Vec3(glm::transpose(glm::inverse(xf)) * glm::vec4(N, 0.0f));
        }
        if (glm::dot(N, N) == 0) N = sp.Ng;
    } else if (hit.instance != kNone) {
        const Impl::Instance& inst = *impl_->instances[hit.instance];
        if (inst.user != kNone) sp.user = inst.user;
    }
    sp.N = N;
    return sp;
}

void Scene::interpolate(const Hit& hit, size_t var, float* out) const {
    SurfacePoint sp;
    sp.mesh = &mesh(hit);
    sp.triangle = hit.triangle;
    sp.b1 = hit.b1;
    sp.b2 = hit.b2;
    interpolate(sp, var, out);
}

void Scene::interpolate(const SurfacePoint& sp, size_t var, float* out) {
    const Mesh& m = *sp.mesh;
    const MeshVar& v = m.vars.at(var);
    const uint32_t* tri = &m.triangles[size_t(sp.triangle) * 3];
    const float w[3] = {1.0f - sp.b1 - sp.b2, sp.b1, sp.b2};
    const size_t c = size_t(v.components);
    for (size_t k = 0; k < c; ++k) {
        float s = 0;
        for (int j = 0; j < 3; ++j) s += w[j] * v.values[size_t(tri[j]) * c + k];
        out[k] = s;
    }
}

}  // namespace raytrace
