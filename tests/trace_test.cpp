// The trace scene against the fine REYES surface it stands in for (book §3.2.1): rays leave
// points of a finely diced surface and are traced against the coarse one, with and without
// Tabellion-Lamorlette offsetting.
#include <catch2/catch.hpp>
#include <cstdio>
#include <random>

#include "reyes/trace_scene.h"
#include "tests/support/render.h"

using namespace reyes;

namespace {

// The frames a RIB text describes, without rendering them.
std::vector<FrameScene> framesOf(const std::string& rib) {
    std::vector<FrameScene> frames;
    std::ostringstream log;
    Diagnostics diag(&log);
    SceneBuilder builder(diag, [&](FrameScene& f) { frames.push_back(f); });
    RibParser parser(builder, diag);
    builder.setParser(&parser);
    parser.parseString(rib, "trace_test.rib");
    parser.finish();
    INFO(log.str());
    REQUIRE(diag.errorCount() == 0);
    return frames;
}

std::string sceneWith(const std::string& world) {
    return "Format 64 64 1\nProjection \"perspective\" \"fov\" [40]\nTranslate 0 0 6\n"
           "WorldBegin\n" + world + "\nWorldEnd\n";
}

// A one-frame scene of `world` and its trace scene.
struct Traced {
    explicit Traced(const std::string& world)
        : frames(framesOf(sceneWith(world))),
          camera(frames.at(0).options, frames.at(0).worldToCamera),
          ts(frames.at(0), camera) {}
    std::vector<FrameScene> frames;
    Camera camera;
    TraceScene ts;
    const PrimitiveContext* context(size_t i) const { return frames[0].primitives.at(i).context.get(); }
};

Vec3 cosineAround(const Vec3& n, float u1, float u2) {
    Vec3 a = std::fabs(n.x) < 0.9f ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    Vec3 t = glm::normalize(glm::cross(a, n)), b = glm::cross(n, t);
    float r = std::sqrt(u1), phi = 6.2831853f * u2;
    return r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.0f, 1 - u1)) * n;
}

struct SelfHits {
    size_t rays = 0;
    size_t selfWithOffset = 0;     // hits within the offset band, offsetting on
    size_t selfWithoutOffset = 0;  // the same with plain rays
    // Hit, though the fine surface lets the ray escape: near the origin (within 4 bands:
    // what offsetting is for), and farther (where the coarse surface stands out of the fine
    // one: a ray passing a concave part closely).
    size_t blockedNear = 0, blockedFar = 0;
    float offset = 0;
    size_t blocked() const { return blockedNear + blockedFar; }
};

// Rays from fine-surface points into the outer hemisphere, against the coarse trace scene.
// `outward` gives the outer normal at a fine point.
template <class Outward>
SelfHits shoot(const std::string& world, size_t rays, Outward outward) {
    std::vector<FrameScene> frames = framesOf(sceneWith(world));
    REQUIRE(frames.size() == 1);
    FrameScene& frame = frames[0];
    REQUIRE(frame.primitives.size() == 1);
    Camera camera(frame.options, frame.worldToCamera);
    TraceScene coarse(frame, camera);
    TraceDicing fine = diceForTrace(frame.primitives[0], camera, frame.worldToCamera, 0.002f);
    REQUIRE(fine.P.size() > 10000);
    REQUIRE(coarse.counts().triangles * 20 < fine.triangles.size());
    // The fine surface itself as a trace scene: what should escape does escape it.
    raytrace::Scene reference;
    raytrace::Mesh m;
    m.P.push_back(fine.P);
    m.triangles = fine.triangles;
    reference.add(std::move(m));
    reference.commit();
    const float fineOffset = 1.25f * fine.errorBound + 1e-5f;

    SelfHits out;
    out.offset = coarse.offsetFor(frame.primitives[0].context.get());
    const uint32_t own = coarse.sourceFor(frame.primitives[0].context.get()).user;
    std::mt19937 rng(12345);
    std::uniform_int_distribution<size_t> pick(0, fine.P.size() - 1);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (size_t i = 0; i < rays; ++i) {
        size_t k = pick(rng);
        Vec3 n = outward(fine.P[k], fine.N[k]);
        raytrace::Ray r;
        r.org = fine.P[k];
        r.dir = cosineAround(n, unit(rng), unit(rng));
        r.offset = out.offset;
        r.normal = n;
        r.from = own;
        raytrace::Hit with = coarse.rays().intersect(r);
        // What the fine surface itself answers (its vertices are the ray origins: a hair of
        // offset is enough there).
        raytrace::Ray ref = r;
        ref.offset = fineOffset;
        raytrace::Hit truth = reference.intersect(ref);
        // The band this ray had: the offset along the normal, stretched along the ray.
        const float band =
            out.offset / std::max(glm::dot(r.dir, n), 1 / raytrace::kMaxOffsetStretch);
        // A hit within the band that the fine surface does not have there is the ray meeting
        // its own coarse surface. (Grazing rays in a concave part meet the fine surface again
        // close by too: those hits are real.)
        auto selfHit = [&](const raytrace::Hit& h) {
            return h.valid() && std::fabs(h.t) <= band &&
                   !(truth.valid() && std::fabs(truth.t - h.t) <= band);
        };
        if (selfHit(with)) ++out.selfWithOffset;
        if (with.valid() && !truth.valid())
            ++(with.t <= 4 * band ? out.blockedNear : out.blockedFar);
        raytrace::Ray plain = r;
        plain.offset = 0;
        plain.normal = Vec3(0.0f);
        if (selfHit(coarse.rays().intersect(plain))) ++out.selfWithoutOffset;
        ++out.rays;
    }
    std::printf("self-intersection %-12s %zu coarse / %zu fine triangles, offset %.5f: "
                "own-surface hits within the offset %zu of %zu rays (%.2e) with offsetting, "
                "%zu (%.2e) without; escaping rays blocked near %zu, far %zu\n",
                world.substr(0, 12).c_str(), coarse.counts().triangles, fine.triangles.size(),
                out.offset, out.selfWithOffset, out.rays,
                double(out.selfWithOffset) / double(out.rays), out.selfWithoutOffset,
                double(out.selfWithoutOffset) / double(out.rays), out.blockedNear,
                out.blockedFar);
    return out;
}

}  // namespace

TEST_CASE("offsetting keeps rays from fine surfaces off their coarse versions", "[trace]") {
    const size_t kRays = 340000;  // three shapes: about a million rays
    SECTION("sphere") {
        SelfHits s = shoot("Sphere 1 -1 1 360", kRays, [](const Vec3& p, const Vec3&) {
            return glm::normalize(p);
        });
        CHECK(double(s.selfWithOffset) < 1e-4 * double(s.rays));
        CHECK(s.blocked() == 0);  // convex: every outward ray escapes
        CHECK(s.selfWithoutOffset > 100);
    }
    SECTION("torus") {
        SelfHits s = shoot("Torus 1 0.35 0 360 360", kRays, [](const Vec3& p, const Vec3&) {
            // Away from the nearest point of the tube's centre circle.
            Vec3 ring = glm::length(Vec2(p.x, p.y)) > 0
                            ? glm::normalize(Vec3(p.x, p.y, 0.0f))
                            : Vec3(1, 0, 0);
            return glm::normalize(p - ring);
        });
        CHECK(double(s.selfWithOffset) < 1e-4 * double(s.rays));
        // Rays that escape the fine torus (past its inner ring too) escape the coarse one.
        CHECK(s.blocked() == 0);
        CHECK(s.selfWithoutOffset > 100);
    }
    SECTION("subdivision surface") {
        SelfHits s = shoot(
            "SubdivisionMesh \"catmull-clark\" [4 4 4 4 4 4] "
            "[0 1 3 2 2 3 5 4 4 5 7 6 6 7 1 0 1 7 5 3 6 0 2 4] [] [] [] [] "
            "\"P\" [-1 -1 1 1 -1 1 -1 1 1 1 1 1 -1 1 -1 1 1 -1 -1 -1 -1 1 -1 -1]",
            kRays, [](const Vec3& p, const Vec3& n) {
                // The limit surface of a cube is convex around its centre.
                return glm::dot(n, p) >= 0 ? n : -n;
            });
        CHECK(double(s.selfWithOffset) < 1e-4 * double(s.rays));
        CHECK(s.blocked() == 0);
        CHECK(s.selfWithoutOffset > 5);
    }
}

TEST_CASE("real geometry just beyond the offset is still hit", "[trace]") {
    // A shell around a unit sphere, twice the sphere's offset out: every ray leaving the
    // sphere must meet it (no lost contact shadows), grazing ones too, whose stretched band
    // reaches the shell before their own coarse surface.
    std::vector<FrameScene> one = framesOf(sceneWith("Sphere 1 -1 1 360"));
    Camera camera1(one[0].options, one[0].worldToCamera);
    const float offset = TraceScene(one[0], camera1).offsetFor(one[0].primitives[0].context.get());
    const float gap = 2 * offset;
    char shell[128];
    std::snprintf(shell, sizeof shell, "Sphere %.6f %.6f %.6f 360", 1 + gap, -1 - gap, 1 + gap);
    std::vector<FrameScene> frames = framesOf(sceneWith("Sphere 1 -1 1 360\n" + std::string(shell)));
    FrameScene& frame = frames[0];
    Camera camera(frame.options, frame.worldToCamera);
    TraceScene coarse(frame, camera);
    REQUIRE(coarse.offsetFor(frame.primitives[0].context.get()) == Approx(offset));
    const uint32_t sphere = coarse.sourceFor(frame.primitives[0].context.get()).user;
    REQUIRE(sphere != raytrace::kNone);
    const float shellOffset = coarse.offsetFor(frame.primitives[1].context.get());
    TraceDicing fine = diceForTrace(frame.primitives[0], camera, frame.worldToCamera, 0.002f);
    std::mt19937 rng(777);
    std::uniform_int_distribution<size_t> pick(0, fine.P.size() - 1);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    size_t lost = 0, wrongDistance = 0;
    const size_t kRays = 100000;
    for (size_t i = 0; i < kRays; ++i) {
        const Vec3 p = fine.P[pick(rng)], n = glm::normalize(p);
        raytrace::Ray r;
        r.org = p;
        r.dir = cosineAround(n, unit(rng), unit(rng));
        r.offset = offset;
        r.normal = n;
        r.from = sphere;
        raytrace::Hit h = coarse.rays().intersect(r);
        if (!h.valid() || h.mesh != 1) {
            ++lost;
            continue;
        }
        // Where the true shell is along the ray, give or take the shell's coarse error, which
        // a ray at angle theta to the normal sees stretched by 1 / cos(theta) (the shell's
        // offset bounds it; grazing rays are left out of this check).
        const float cosine = glm::dot(r.dir, n);
        if (cosine < 0.3f) continue;
        float b = glm::dot(p, r.dir), c = glm::dot(p, p) - (1 + gap) * (1 + gap);
        float t = -b + std::sqrt(b * b - c);
        if (std::fabs(h.t - t) > shellOffset / cosine) ++wrongDistance;
    }
    std::printf("contact: shell %.5f beyond a sphere whose offset is %.5f: %zu of %zu rays lost\n",
                gap, offset, lost, kRays);
    CHECK(lost == 0);
    CHECK(wrongDistance == 0);
}

TEST_CASE("flat polygons lie on their coarse version: their offset is the rounding floor",
          "[trace]") {
    // Triangles and a planar quad that is no parallelogram (a trapezoid) in the plane z = 0,
    // as a polygon mesh, and beside them one quadrilateral whose fourth corner stands 0.4 out
    // of the plane of the other three. Flat pieces are their own coarse version (error 0), so
    // their rays need only the floor against rounding, 2e-5 of the primitive's size. The
    // twisted one is a bilinear surface: the diagonal splits of its diced pieces leave it
    // (by a quarter of each piece's twist), far more than the floor and less than a quarter
    // of the whole quad's twist (0.4).
    Traced t(
        "PointsPolygons [3 3 4] [0 1 2  1 3 2  4 5 6 7] \"P\" [-2 -1 0  -1 -1 0  -2 0 0  -1 0 0"
        "  0 -1 0  2 -1 0  1.5 0 0  0.5 0 0]\n"
        "PointsPolygons [4] [0 1 2 3] \"P\" [-1 0.5 0  1 0.5 0  1 1.5 0.4  -1 1.5 0]\n");
    REQUIRE(t.frames[0].primitives.size() == 2);
    const float flatDiagonal = std::sqrt(4.0f * 4.0f + 1.0f);  // its bound: [-2, 2] x [-1, 0]
    const float flat = t.ts.offsetFor(t.context(0));
    const float twisted = t.ts.offsetFor(t.context(1));
    std::printf("offsets: flat polygons %.3g (floor %.3g), twisted quad %.3g\n", flat,
                2e-5f * flatDiagonal, twisted);
    CHECK(flat == Approx(2e-5f * flatDiagonal).epsilon(0.01));
    const float twistedDiagonal = std::sqrt(2.0f * 2.0f + 1.0f + 0.4f * 0.4f);
    CHECK(twisted > 10 * 2e-5f * twistedDiagonal);
    CHECK(twisted < 1.25f * 0.25f * 0.4f);
}

TEST_CASE("instances become Embree instances, hit with their own transforms", "[trace]") {
    Traced t(
        "ObjectBegin 1\n  Sphere 1 -1 1 360\nObjectEnd\n"
        "AttributeBegin\n  Translate -3 0 0\n  ObjectInstance 1\nAttributeEnd\n"
        "AttributeBegin\n  Translate 3 0 0\n  Scale 2 2 2\n  ObjectInstance 1\nAttributeEnd\n");
    FrameScene& frame = t.frames[0];
    REQUIRE(frame.primitives.size() == 2);
    const TraceScene& ts = t.ts;
    CHECK(ts.counts().instances == 2);
    CHECK(ts.counts().triangles == 0);  // nothing but the instanced prototype
    CHECK(ts.counts().instancedTriangles > 1000);
    auto down = [&](float x) {
        raytrace::Ray r;
        r.org = Vec3(x, 10, 0);
        r.dir = Vec3(0, -1, 0);
        return r;
    };
    raytrace::Hit a = ts.rays().intersect(down(-3));
    raytrace::Hit b = ts.rays().intersect(down(3));
    REQUIRE(a.valid());
    REQUIRE(b.valid());
    CHECK(a.t == Approx(9.0f).margin(0.01));   // unit sphere at x = -3
    CHECK(b.t == Approx(8.0f).margin(0.02));   // radius 2 at x = 3
    CHECK_FALSE(ts.rays().intersect(down(0)).valid());
    // Each hit names its own primitive, and the offsets follow each instance's scale.
    CHECK(ts.primitive(ts.rays().surface(down(-3), a).user) == frame.primitives[0].context);
    CHECK(ts.primitive(ts.rays().surface(down(3), b).user) == frame.primitives[1].context);
    CHECK(ts.offsetFor(frame.primitives[1].context.get()) ==
          Approx(2 * ts.offsetFor(frame.primitives[0].context.get())));
    CHECK(glm::normalize(ts.rays().surface(down(3), b).N).y == Approx(1.0f).margin(0.01));
}

TEST_CASE("moving and deforming primitives move in the trace scene", "[trace]") {
    std::vector<FrameScene> frames = framesOf(
        "Format 64 64 1\nProjection \"perspective\" \"fov\" [40]\nShutter 0 1\n"
        "Translate 0 0 6\nWorldBegin\n"
        "AttributeBegin\n  MotionBegin [0 1]\n    Translate -3 0 0\n    Translate 3 0 0\n"
        "  MotionEnd\n  Sphere 1 -1 1 360\nAttributeEnd\n"
        "AttributeBegin\n  Translate 0 5 0\n  MotionBegin [0 0.5 1]\n"
        "    Polygon \"P\" [-1 -1 0  1 -1 0  1 1 0  -1 1 0]\n"
        "    Polygon \"P\" [4 -1 0  6 -1 0  6 1 0  4 1 0]\n"
        "    Polygon \"P\" [9 -1 0  11 -1 0  11 1 0  9 1 0]\n"
        "  MotionEnd\nAttributeEnd\nWorldEnd\n");
    FrameScene& frame = frames[0];
    Camera camera(frame.options, frame.worldToCamera);
    TraceScene ts(frame, camera);
    auto at = [&](Vec3 org, Vec3 dir, float time) {
        raytrace::Ray r;
        r.org = org;
        r.dir = dir;
        r.time = ts.rayTime(time);
        return ts.rays().occluded(r);
    };
    // The sphere from x = -3 to x = 3 over the shutter.
    CHECK(at({-3, 10, 0}, {0, -1, 0}, 0.0f));
    CHECK_FALSE(at({-3, 10, 0}, {0, -1, 0}, 1.0f));
    CHECK(at({0, 10, 0}, {0, -1, 0}, 0.5f));
    CHECK(at({3, 10, 0}, {0, -1, 0}, 1.0f));
    CHECK_FALSE(at({3, 10, 0}, {0, -1, 0}, 0.0f));
    // The polygon deforms through x = 0, 5, 10 at times 0, 0.5, 1.
    CHECK(at({0, 5, -5}, {0, 0, 1}, 0.0f));
    CHECK_FALSE(at({0, 5, -5}, {0, 0, 1}, 0.5f));
    CHECK(at({5, 5, -5}, {0, 0, 1}, 0.5f));
    CHECK(at({10, 5, -5}, {0, 0, 1}, 1.0f));
    CHECK_FALSE(at({10, 5, -5}, {0, 0, 1}, 0.25f));
}
