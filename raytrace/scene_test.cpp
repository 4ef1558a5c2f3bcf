// raytrace::Scene on scenes whose answers are known by construction: stacked quads for the
// offsetting rules, moving quads for time, instances for transforms.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "raytrace/scene.h"

using namespace raytrace;

namespace {

// A square of side 2 centred on (cx, cy) at height z, facing +z, with uv over its corners and
// one per-vertex variable "w" equal to x.
Mesh square(float z, float cx = 0, float cy = 0, float half = 1) {
    Mesh m;
    m.P.push_back({{cx - half, cy - half, z}, {cx + half, cy - half, z}, {cx - half, cy + half, z},
                   {cx + half, cy + half, z}});
    m.triangles = {0, 1, 3, 0, 3, 2};
    m.uv = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
    m.N = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}};
    MeshVar w;
    w.name = "w";
    for (const Vec3& p : m.P[0]) w.values.push_back(p.x);
    m.vars.push_back(w);
    return m;
}

Ray up(Vec3 org, float offset = 0, float tmax = 1e30f) {
    Ray r;
    r.org = org;
    r.dir = {0, 0, 1};
    r.offset = offset;
    r.tmax = tmax;
    return r;
}

}  // namespace

TEST_CASE("plain rays hit the nearest triangle and report where", "[raytrace]") {
    Scene s;
    for (int k = 1; k <= 5; ++k) s.add(square(float(k)));
    s.commit();
    Hit h = s.intersect(up({0.25f, -0.5f, 0}));
    REQUIRE(h.valid());
    CHECK(h.t == Approx(1.0f));
    CHECK(h.mesh == 0);
    SurfacePoint sp = s.surface(up({0.25f, -0.5f, 0}), h);
    CHECK(sp.P.z == Approx(1.0f));
    CHECK(sp.uv.x == Approx(0.625f));
    CHECK(sp.uv.y == Approx(0.25f));
    CHECK(glm::normalize(sp.Ng).z == Approx(1.0f).margin(1e-6));
    float w = 0;
    s.interpolate(h, 0, &w);
    CHECK(w == Approx(0.25f));
    CHECK_FALSE(s.intersect(up({5, 5, 0})).valid());
    CHECK(s.occluded(up({0, 0, 0}, 0, 1.5f)));
    CHECK_FALSE(s.occluded(up({0, 0, 0}, 0, 0.5f)));
}

TEST_CASE("offsetting: a surface within the offset moves the origin, the next one is hit",
          "[raytrace]") {
    Scene s;
    s.add(square(1.0f));   // the coarse version of the surface the ray leaves
    s.add(square(1.35f));  // real geometry just beyond the offset
    s.add(square(3.0f));
    s.commit();
    // Leaving from just above the coarse surface (it lies behind): its hit becomes the origin.
    Hit h = s.intersect(up({0, 0, 1.05f}, 0.2f));
    REQUIRE(h.valid());
    CHECK(h.mesh == 1);
    CHECK(h.t == Approx(0.30f));
    CHECK(h.originShift == Approx(-0.05f));
    // From just below it (the coarse surface is in front): it is skipped all the same.
    h = s.intersect(up({0, 0, 0.9f}, 0.2f));
    CHECK(h.mesh == 1);
    CHECK(h.originShift == Approx(0.1f));
    // Without offsetting the ray hits its own surface.
    CHECK(s.intersect(up({0, 0, 0.9f})).mesh == 0);
    // Both surfaces inside a wide band: the nearer becomes the origin and the other is the
    // next hit along the ray (step 4), not lost.
    h = s.intersect(up({0, 0, 1.02f}, 0.5f));
    CHECK(h.mesh == 1);
    CHECK(h.t == Approx(0.33f));
    // Shadow rays follow the same rules, and stop at tmax.
    CHECK(s.occluded(up({0, 0, 1.05f}, 0.2f, 0.5f)));
    CHECK_FALSE(s.occluded(up({0, 0, 1.05f}, 0.2f, 0.25f)));
    CHECK_FALSE(s.occluded(up({0, 0, 0.9f}, 0.2f, 0.4f)));
    CHECK(s.occluded(up({0, 0, 0.9f}, 0.0f, 0.4f)));
    // Nothing within the offset: the origin stays, and no band hit is invented.
    h = s.intersect(up({0, 0, 2.0f}, 0.2f));
    CHECK(h.mesh == 2);
    CHECK(h.t == Approx(1.0f));
    CHECK(h.originShift == 0.0f);
}

TEST_CASE("a ray through a shared edge of the surface it leaves does not hit it twice",
          "[raytrace]") {
    Scene s;
    s.add(square(1.0f));
    s.commit();
    // (0.3, 0.3) lies on the diagonal both triangles share.
    CHECK_FALSE(s.intersect(up({0.3f, 0.3f, 1.001f}, 0.01f)).valid());
    CHECK_FALSE(s.occluded(up({0.3f, 0.3f, 0.999f}, 0.01f)));
}

TEST_CASE("a moving occluder blocks a ray only while it passes", "[raytrace]") {
    Scene s;
    // Side 2, from x = -10 at shutter open to x = +10 at close: over x = 0 while t in
    // [0.45, 0.55].
    Mesh m = square(1.0f, -10.0f);
    std::vector<Vec3> later = m.P[0];
    for (Vec3& p : later) p.x += 20.0f;
    m.P.push_back(later);
    s.add(std::move(m));
    // Three keys over half the shutter: x = -10, 0, 10 at times 0.5, 0.75, 1.
    Mesh m3 = square(2.0f, -10.0f);
    std::vector<Vec3> k1 = m3.P[0], k2 = m3.P[0];
    for (Vec3& p : k1) p.x += 10.0f;
    for (Vec3& p : k2) p.x += 20.0f;
    m3.P.push_back(k1);
    m3.P.push_back(k2);
    m3.timeBegin = 0.5f;
    m3.timeEnd = 1.0f;
    m3.user = 7;
    s.add(std::move(m3));
    s.commit();
    auto at = [&](float time, float tmax) {
        Ray r = up({0, 0, 0}, 0, tmax);
        r.time = time;
        return r;
    };
    CHECK_FALSE(s.occluded(at(0.0f, 1.5f)));
    CHECK_FALSE(s.occluded(at(0.40f, 1.5f)));
    CHECK(s.occluded(at(0.47f, 1.5f)));
    CHECK(s.occluded(at(0.53f, 1.5f)));
    CHECK_FALSE(s.occluded(at(0.60f, 1.5f)));
    CHECK_FALSE(s.occluded(at(1.0f, 1.5f)));
    // The second only near its middle key, t = 0.75 (x within 1: t in [0.725, 0.775]).
    Hit h = s.intersect(at(0.75f, 10.0f));
    CHECK(h.valid());
    CHECK(h.t == Approx(2.0f));
    CHECK(s.surface(at(0.75f, 10.0f), h).user == 7);
    CHECK_FALSE(s.intersect(at(0.70f, 10.0f)).valid());
    CHECK(s.intersect(at(0.76f, 10.0f)).valid());
    CHECK_FALSE(s.intersect(at(0.80f, 10.0f)).valid());
}

TEST_CASE("instances are hit with their own transforms, moving or not", "[raytrace]") {
    Scene s;
    std::vector<Mesh> proto;
    proto.push_back(square(0.0f));
    proto.back().user = 3;
    uint32_t p = s.addPrototype(std::move(proto));
    // One lifted to z = 5; one turned to face +x at x = 2 (rotation about y), far off in y.
    Mat4 lift = glm::translate(Mat4(1.0f), Vec3(0, 0, 5));
    uint32_t i0 = s.addInstance(p, {lift});
    Mat4 turned = glm::translate(Mat4(1.0f), Vec3(2, 20, 0)) *
                  glm::rotate(Mat4(1.0f), glm::radians(90.0f), Vec3(0, 1, 0));
    uint32_t i1 = s.addInstance(p, {turned}, 0, 1, kAllRays, 11);
    // One moving from y = 40 to y = 60 at z = 1 over the shutter.
    uint32_t i2 = s.addInstance(p,
                                {glm::translate(Mat4(1.0f), Vec3(0, 40, 1)),
                                 glm::translate(Mat4(1.0f), Vec3(0, 60, 1))});
    s.commit();
    CHECK(s.stats().instances == 3);
    Hit h = s.intersect(up({0.5f, 0, 0}));
    REQUIRE(h.valid());
    CHECK(h.instance == i0);
    CHECK(h.t == Approx(5.0f));
    CHECK(s.surface(up({0.5f, 0, 0}), h).user == 3);
    CHECK(s.surface(up({0.5f, 0, 0}), h).uv.x == Approx(0.75f));

    Ray side;
    side.org = {0, 20.5f, 0.25f};
    side.dir = {1, 0, 0};
    h = s.intersect(side);
    REQUIRE(h.valid());
    CHECK(h.instance == i1);
    CHECK(h.t == Approx(2.0f));
    SurfacePoint sp = s.surface(side, h);
    CHECK(sp.user == 11);
    CHECK(std::fabs(glm::normalize(sp.Ng).x) == Approx(1.0f).margin(1e-5));
    CHECK(glm::normalize(sp.N).x == Approx(1.0f).margin(1e-5));

    Ray moving = up({0, 50, 0});
    moving.time = 0.5f;
    h = s.intersect(moving);
    CHECK(h.instance == i2);
    CHECK(h.t == Approx(1.0f));
    moving.time = 0.0f;
    CHECK_FALSE(s.intersect(moving).valid());
}

TEST_CASE("masks select what rays see, and bad rays find nothing", "[raytrace]") {
    Scene s;
    Mesh shadowOnly = square(1.0f);
    shadowOnly.mask = kTransmissionRays;
    s.add(std::move(shadowOnly));
    Mesh traceOnly = square(2.0f);
    traceOnly.mask = kTraceRays;
    s.add(std::move(traceOnly));
    s.commit();
    Ray r = up({0, 0, 0});
    r.mask = kTraceRays;
    CHECK(s.intersect(r).t == Approx(2.0f));
    r.mask = kTransmissionRays;
    CHECK(s.intersect(r).t == Approx(1.0f));
    Ray bad = up({std::nanf(""), 0, 0});
    CHECK_FALSE(s.intersect(bad).valid());
    CHECK_FALSE(s.occluded(bad));
    Ray zero = up({0, 0, 0});
    zero.dir = Vec3(0.0f);
    CHECK_FALSE(s.intersect(zero).valid());
}

TEST_CASE("an empty scene answers every ray with a miss", "[raytrace]") {
    Scene s;
    s.commit();
    CHECK(s.empty());
    CHECK_FALSE(s.intersect(up({0, 0, 0}, 0.1f)).valid());
    CHECK_FALSE(s.occluded(up({0, 0, 0}, 0.1f)));
}

TEST_CASE("a ray that names its surface takes the origin only from that surface",
          "[raytrace]") {
    // The ray leaves z = 1 upward with an offset of 0.1. Its own coarse surface (user 7) lies
    // behind at z = 0.96, or beyond the band at z = 0.85; another surface (user 8) crosses the
    // band ahead at z = 1.03. The nearest band hit is that neighbour: taken as the origin it
    // would hide itself, and the ray would escape.
    for (float ownZ : {0.96f, 0.85f}) {
        INFO("own coarse surface at z = " << ownZ);
        Scene s;
        Mesh own = square(ownZ), other = square(1.03f);
        own.user = 7;
        other.user = 8;
        s.add(own);
        s.add(other);
        s.commit();
        Ray r = up({0, 0, 1.0f}, 0.1f);
        CHECK_FALSE(s.intersect(r).valid());  // not named: the book's rule
        CHECK_FALSE(s.occluded(r));
        r.from = 7;
        Hit h = s.intersect(r);
        REQUIRE(h.valid());
        CHECK(h.mesh == 1);
        CHECK(h.t == Approx(0.03f));
        CHECK(h.originShift == Approx(ownZ == 0.96f ? -0.04f : 0.0f));
        CHECK(s.occluded(r));
        std::vector<uint8_t> blocked(3, 0);
        std::vector<Ray> three(3, r);
        s.occluded(three.data(), blocked.data(), three.size());
        CHECK(blocked == std::vector<uint8_t>(3, 1));
        CHECK(s.transmittance(r) == Vec3(0.0f));
        // Named as the neighbour, the ray leaves that one: it moves there and escapes.
        r.from = 8;
        CHECK_FALSE(s.intersect(r).valid());
    }
}

TEST_CASE("shadow rays through translucent meshes carry what their opacities let through",
          "[raytrace]") {
    Scene s;
    s.add(square(1.0f));  // the surface the ray leaves: opaque, within the offset
    Mesh half = square(2.0f);
    half.opacity = Vec3(0.5f);
    s.add(std::move(half));
    Mesh tinted = square(3.0f);
    tinted.opacity = Vec3(0.25f, 0.5f, 0.75f);
    s.add(std::move(tinted));
    Mesh wall = square(5.0f);
    s.add(std::move(wall));
    s.commit();
    REQUIRE(s.hasTranslucency());
    auto through = [&](float tmax) { return s.transmittance(up({0, 0, 1.02f}, 0.1f, tmax)); };
    CHECK(through(0.5f) == Vec3(1.0f));
    Vec3 t = through(1.5f);
    CHECK(t.x == Approx(0.5f));
    CHECK(t.z == Approx(0.5f));
    t = through(3.0f);
    CHECK(t.x == Approx(0.5f * 0.75f));
    CHECK(t.y == Approx(0.5f * 0.5f));
    CHECK(t.z == Approx(0.5f * 0.25f));
    CHECK(through(10.0f) == Vec3(0.0f));  // the opaque wall
    // A translucent surface within the band past the effective origin counts too.
    Vec3 near = s.transmittance(up({0, 0, 1.02f}, 1.5f, 1.5f));
    CHECK(near.x == Approx(0.5f));
}

TEST_CASE("a ray leaving a floor beside a concave crease is blocked by the wall there",
          "[raytrace][crease]") {
    // A floor (z = 0, x in [0, 2]) and a wall (x = 0, z in [0, 2]) meeting along the y axis,
    // one mesh sharing the crease edge; behind the wall a far plane catches rays that leak.
    // Rays leave the floor a hair from the crease (an origin on the crease itself cannot be
    // told from one on the wall: the renderer steps grid borders inward): toward the wall
    // they meet it, within the offset band or beyond it; away from it they meet nothing.
    Mesh m;
    m.P.push_back({{0, -1, 0}, {2, -1, 0}, {0, 1, 0}, {2, 1, 0}, {0, -1, 2}, {0, 1, 2}});
    m.triangles = {0, 1, 3, 0, 3, 2, 0, 2, 5, 0, 5, 4};
    Mesh behind;
    behind.P.push_back({{-5, -5, -5}, {-5, 5, -5}, {-5, -5, 5}, {-5, 5, 5}});
    behind.triangles = {0, 1, 3, 0, 3, 2};
    Scene s;
    s.add(m);
    s.add(behind);
    s.commit();
    for (float offset : {0.0f, 1e-3f})
        for (float inside : {1e-4f, 1e-2f})
            for (float y : {0.0f, 0.3f, -0.7f}) {
                INFO("offset " << offset << " inside " << inside << " y " << y);
                Ray into;
                into.org = {inside, y, 0};
                into.dir = glm::normalize(Vec3(-1, 0.1f, 1));
                into.offset = offset;
                into.normal = {0, 0, 1};
                Hit h = s.intersect(into);
                REQUIRE(h.valid());
                CHECK(h.mesh == 0);
                CHECK(h.t == Approx(inside * std::sqrt(2.01f)).epsilon(1e-3));
                CHECK(s.occluded(into));
                Ray away = into;
                away.dir = glm::normalize(Vec3(1, 0.1f, 1));
                CHECK_FALSE(s.intersect(away).valid());
            }
    // From the crease itself (a lattice point, a vertex, a shadow ray from a grid's border)
    // rays into the room are free, shadow rays included, at any distance from the origin
    // (float rounding of the two crossings there grows with the coordinates).
    for (float shift : {0.0f, 30.0f, 1000.0f}) {
        Scene far;
        Mesh moved = m, back = behind;
        for (Vec3& p : moved.P[0]) p += Vec3(0, shift, 0);
        for (Vec3& p : back.P[0]) p += Vec3(0, shift, 0);
        far.add(moved);
        far.add(back);
        far.commit();
        for (float y : {0.0f, 0.3f, -0.7f})
            for (Vec3 dir : {Vec3(1, 0.1f, 1), Vec3(0.2f, -0.3f, 1), Vec3(1, 0.2f, 0.05f)}) {
                INFO("shift " << shift << " y " << y << " dir " << dir.x << " " << dir.y << " " << dir.z);
                Ray free;
                free.org = {0, y + shift, 0};
                free.dir = glm::normalize(dir);
                free.offset = 1e-3f;
                free.normal = {0, 0, 1};
                CHECK_FALSE(far.occluded(free));
                CHECK_FALSE(far.intersect(free).valid());
            }
    }
}

TEST_CASE("shadow rays in packets get what each gets alone", "[raytrace][packets]") {
    // A floor (a grid of quads, the surface rays leave) under a slab with holes, rays from
    // points on the floor and a hair off it toward lights above, with and without offsets,
    // in batches that are not multiples of the packet width, some rays invalid: the packet
    // path must block exactly the rays the single-ray path blocks.
    Mesh floor;
    floor.P.emplace_back();
    const int n = 8;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) floor.P[0].push_back({-2 + 4.0f * i / n, -2 + 4.0f * j / n, 0});
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
            floor.triangles.insert(floor.triangles.end(), {a, b, d, a, d, c});
        }
    Mesh slab;  // squares at z = 1 in a checker pattern
    slab.P.emplace_back();
    for (int j = 0; j < 6; ++j)
        for (int i = 0; i < 6; ++i) {
            if ((i + j) % 2) continue;
            const float x = -1.5f + 0.5f * i, y = -1.5f + 0.5f * j;
            const uint32_t base = uint32_t(slab.P[0].size());
            slab.P[0].insert(slab.P[0].end(), {{x, y, 1}, {x + 0.5f, y, 1}, {x, y + 0.5f, 1}, {x + 0.5f, y + 0.5f, 1}});
            slab.triangles.insert(slab.triangles.end(), {base, base + 1, base + 3, base, base + 3, base + 2});
        }
    Scene s;
    s.add(floor);
    s.add(slab);
    s.commit();
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1.8f, 1.8f);
    for (int trial = 0; trial < 40; ++trial) {
        const Vec3 light(u(rng), u(rng), 2.5f);
        std::vector<Ray> rays(size_t(1 + trial * 3));
        for (size_t k = 0; k < rays.size(); ++k) {
            Ray& r = rays[k];
            r.org = {u(rng), u(rng), k % 3 == 0 ? 0.0f : 1e-4f};
            r.dir = light - r.org;
            r.tmax = 0.999f;
            r.offset = k % 2 ? 1e-3f : 0.0f;
            r.normal = k % 4 ? Vec3(0, 0, 1) : Vec3(0.0f);
            if (k % 17 == 5) r.dir = Vec3(0.0f);  // invalid: never blocked
        }
        std::vector<uint8_t> blocked(rays.size(), 2);
        s.occluded(rays.data(), blocked.data(), rays.size());
        int some = 0;
        for (size_t k = 0; k < rays.size(); ++k) {
            INFO("trial " << trial << " ray " << k);
            CHECK(blocked[k] == (s.occluded(rays[k]) ? 1 : 0));
            some += blocked[k];
        }
        if (rays.size() > 40) CHECK(some > 0);
        if (rays.size() > 40) CHECK(some < int(rays.size()));
    }
}
