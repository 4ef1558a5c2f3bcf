// Blobby implicit surfaces: the field of every opcode against a direct evaluation, silhouettes
// against the analytic ellipsoid and a ray-marched field, blended vertex values, motion blur,
// displacement, ray-traced shadows, and hostile input.
#include "reyes/geometry/blobby.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <sstream>

#include "tests/support/render.h"

using namespace reyes;
using namespace reyes::test;

namespace {

// The primitive field of the renderer's definition: (1 - r^2)^3 scaled to 0.5 at r = 1/2.
double blob(double r2) { return r2 < 1 ? 32.0 / 27.0 * std::pow(1 - r2, 3) : 0.0; }

// A RIB matrix (row vectors) scaling by s and moving to t.
std::vector<float> matrix(Vec3 s, Vec3 t) {
    return {s.x, 0, 0, 0, 0, s.y, 0, 0, 0, 0, s.z, 0, t.x, t.y, t.z, 1};
}
std::string ribMatrix(Vec3 s, Vec3 t) {
    std::ostringstream o;
    for (float f : matrix(s, t)) o << f << " ";
    return o.str();
}

BlobbyField field(const std::vector<int>& code, const std::vector<float>& floats,
                  std::vector<std::string>* warnings = nullptr) {
    return BlobbyField(code, floats, {""}, warnings);
}

double alphaSum(const Rendered& r) { return r.sum(kA); }

}  // namespace

TEST_CASE("every Blobby opcode gives the field of its definition", "[blobby]") {
    // Two ellipsoids: A scaled (2, 1, 1) at (1, 0, 0), B a unit blob at (0, 0.5, 0), and a
    // constant 0.25.
    std::vector<float> f = matrix({2, 1, 1}, {1, 0, 0});
    std::vector<float> b = matrix({1, 1, 1}, {0, 0.5f, 0});
    f.insert(f.end(), b.begin(), b.end());
    f.push_back(0.25f);  // at 32
    const Vec3 points[] = {{0.4f, 0.1f, 0.2f}, {1.2f, -0.3f, 0.1f}, {0.0f, 0.6f, 0.0f}, {5, 5, 5}};
    for (const Vec3& p : points) {
        const double a = blob(std::pow((p.x - 1) / 2, 2) + p.y * p.y + p.z * p.z);
        const double bb = blob(p.x * p.x + std::pow(p.y - 0.5, 2) + p.z * p.z);
        auto run = [&](std::vector<int> ops) {
            std::vector<int> code = {1001, 0, 1001, 16, 1000, 32};
            code.insert(code.end(), ops.begin(), ops.end());
            return double(field(code, f).value(p));
        };
        CAPTURE(p.x, p.y, p.z);
        CHECK(run({0, 3, 0, 1, 2}) == Approx(a + bb + 0.25).margin(1e-6));                 // add
        CHECK(run({1, 3, 0, 1, 2}) == Approx(a * bb * 0.25).margin(1e-6));                 // multiply
        CHECK(run({2, 3, 0, 1, 2}) == Approx(std::max({a, bb, 0.25})).margin(1e-6));       // maximum
        CHECK(run({3, 2, 0, 1}) == Approx(std::min(a, bb)).margin(1e-6));                  // minimum
        CHECK(run({4, 0, 1}) == Approx(a - bb).margin(1e-6));                              // subtract
        CHECK(run({5, 0, 2}) == Approx(a / 0.25).margin(1e-5));                            // divide
        CHECK(run({5, 0, 1}) == Approx(bb != 0 ? a / bb : 0.0).margin(1e-4));              // (by 0: 0)
        CHECK(run({6, 0}) == Approx(-a).margin(1e-6));                                     // negate
        CHECK(run({7, 1}) == Approx(bb).margin(1e-6));                                     // identity
        // Results are numbered in order: 3 is the constant... and the last one is the field.
        CHECK(run({0, 2, 0, 1, 6, 3}) == Approx(-(a + bb)).margin(1e-6));
    }
    SECTION("segment blob: distance to the segment in blob space over its radius") {
        std::vector<float> s = {0, 0, 0, 2, 0, 0, 0.5f};
        std::vector<float> m = matrix({1, 2, 1}, {0, 0, 1});
        s.insert(s.end(), m.begin(), m.end());
        BlobbyField seg = field({1002, 0}, s);
        // (1, 0.4, 1) in blob space is (1, 0.2, 0): 0.2 from the segment.
        CHECK(seg.value(Vec3(1, 0.4f, 1)) == Approx(blob(0.04 / 0.25)).margin(1e-6));
        // Beyond the end (3, 0, 0) in blob space: 1 from the end (2, 0, 0), outside radius 0.5.
        CHECK(seg.value(Vec3(3, 0, 1)) == 0.0f);
        CHECK(seg.value(Vec3(2.2f, 0, 1)) == Approx(blob(0.04 / 0.25)).margin(1e-6));
    }
    SECTION("repelling plane: the profile of the height below z = 0 of object space") {
        const float A = 0.4f, B = 0.01f, C = 0.3f, D = 0.08f;
        std::vector<std::string> warnings;
        BlobbyField plane({1003, 0, 0}, {A, B, C, D}, {"flat.zfile"}, &warnings);
        auto bump = [](double r) { return r <= 0 || r >= 2 ? 0.0 : (((6 - r) * r - 12) * r + 8) * r * r * r; };
        auto ease = [](double r) { return r <= 0 ? 0.0 : r >= 1 ? 1.0 : r * r * (3 - 2 * r); };
        for (double z : {0.05, 0.2, 0.35, 0.5}) {
            double expected = z >= A ? 0.0 : (D * bump(z / C) - B / z) * (1 - ease(z / A));
            CHECK(plane.value(Vec3(0.3f, 0.1f, float(-z))) == Approx(expected).margin(1e-5));
        }
        REQUIRE(warnings.size() == 1);
        CHECK(warnings[0].find("flat.zfile") != std::string::npos);
    }
    SECTION("user blobs (1004) and AIR's plug-in blobs (9000) are left out, with a warning") {
        std::vector<std::string> warnings;
        std::vector<float> fl = matrix({1, 1, 1}, {0, 0, 0});
        BlobbyField user = field({1001, 0, 1004, 0, 0, 0, 0, 0, 0, 2, 0, 1}, fl, &warnings);
        CHECK(user.value(Vec3(0.1f, 0, 0)) == Approx(blob(0.01)).margin(1e-6));
        CHECK(warnings.size() == 1);
    }
}

TEST_CASE("the Blobby field's gradient and range agree with its values", "[blobby]") {
    std::vector<float> f = matrix({0.8f, 0.6f, 0.7f}, {0.2f, 0, 0});
    std::vector<float> b = matrix({0.5f, 0.9f, 0.5f}, {-0.3f, 0.2f, 0.1f});
    f.insert(f.end(), b.begin(), b.end());
    // (A + B) * max(A, B) - min(A, B): every kind of operator's derivative.
    BlobbyField fl = field({1001, 0, 1001, 16, 0, 2, 0, 1, 2, 2, 0, 1, 1, 2, 2, 3, 3, 2, 0, 1, 4, 4, 5}, f);
    const float h = 1e-3f;
    for (Vec3 p : {Vec3(0.1f, 0.1f, 0.05f), Vec3(-0.2f, 0.3f, -0.1f), Vec3(0.4f, -0.2f, 0.2f)}) {
        Vec3 g;
        float v = fl.value(p, g);
        CHECK(v == Approx(fl.value(p)).margin(1e-6));
        for (int a = 0; a < 3; ++a) {
            Vec3 dp(0.0f);
            dp[a] = h;
            double numeric = (fl.value(p + dp) - fl.value(p - dp)) / (2 * h);
            CHECK(g[a] == Approx(numeric).margin(2e-3));
        }
    }
    // The range over a box holds every value sampled inside it.
    Bound3 box(Vec3(-0.2f, -0.1f, -0.1f), Vec3(0.1f, 0.2f, 0.15f));
    BlobbyField::Interval r = fl.range(box);
    for (int i = 0; i <= 10; ++i)
        for (int j = 0; j <= 10; ++j)
            for (int k = 0; k <= 10; ++k) {
                Vec3 p = box.min + (box.max - box.min) * Vec3(i / 10.0f, j / 10.0f, k / 10.0f);
                float v = fl.value(p);
                CHECK((v >= r.lo && v <= r.hi));
            }
}

TEST_CASE("a lone ellipsoid blob's silhouette is the half-size ellipsoid of its matrix",
          "[blobby][render]") {
    // Semi-axes 0.8 x 0.5 on screen (the matrix scales the unit sphere by 1.6 and 1.0): area
    // pi * 0.8 * 0.5 units^2, at 100 pixels a unit.
    for (float angle : {0.0f, 30.0f}) {
        Rendered r = render(orthoCamera(200, 4) + "WorldBegin\nRotate " + std::to_string(angle) +
                            " 0 0 1\nSurface \"constant\"\nBlobby 1 [1001 0] [" +
                            ribMatrix({1.6f, 1.0f, 1.2f}, {0, 0, 0}) + "] [\"\"]\nWorldEnd\n");
        REQUIRE(r.errors == 0);
        const double analytic = kPi * 0.8 * 0.5 * 100 * 100;
        CAPTURE(angle);
        CHECK(alphaSum(r) == Approx(analytic).epsilon(0.01));
    }
}

TEST_CASE("two blobs merge as the ray-marched field says", "[blobby][render]") {
    // Two unit blobs 0.9 apart: their sum's 0.5 surface has a neck between them. Reference:
    // per pixel, 4 x 4 sub-pixel rays along z marched through the field in steps of 0.002.
    const int res = 96;
    std::vector<float> f = matrix({1, 1, 1}, {-0.45f, 0, 0});
    std::vector<float> b = matrix({1, 1, 1}, {0.45f, 0.05f, 0});
    f.insert(f.end(), b.begin(), b.end());
    BlobbyField fl = field({1001, 0, 1001, 16, 0, 2, 0, 1}, f);
    Rendered r = render(orthoCamera(res, 4) + "WorldBegin\nSurface \"constant\"\nBlobby 2 [1001 0 1001 16 0 2 0 1] [" +
                        ribMatrix({1, 1, 1}, {-0.45f, 0, 0}) + ribMatrix({1, 1, 1}, {0.45f, 0.05f, 0}) +
                        "] [\"\"]\nWorldEnd\n");
    REQUIRE(r.errors == 0);
    double se = 0, refArea = 0, ourArea = 0;
    for (int y = 0; y < res; ++y)
        for (int x = 0; x < res; ++x) {
            int hits = 0;
            for (int sy = 0; sy < 4; ++sy)
                for (int sx = 0; sx < 4; ++sx) {
                    float wx = -1 + 2 * (x + (sx + 0.5f) / 4) / res;
                    float wy = 1 - 2 * (y + (sy + 0.5f) / 4) / res;
                    bool inside = false;
                    for (float z = -0.6f; z <= 0.6f && !inside; z += 0.002f)
                        inside = fl.value(Vec3(wx, wy, z)) > BlobbyField::kThreshold;
                    hits += inside;
                }
            double ref = hits / 16.0, ours = r.channel(0, x, y, kA);
            se += (ref - ours) * (ref - ours);
            refArea += ref;
            ourArea += ours;
        }
    const double rmse = std::sqrt(se / (res * res));
    CHECK(rmse < 0.03);
    CHECK(ourArea == Approx(refArea).epsilon(0.01));
    // The neck is there: the pixel between the blobs is covered.
    CHECK(r.channel(0, res / 2, res / 2 - 1, kA) > 0.99f);
}

TEST_CASE("a Blobby's vertex values blend by its blobs' fields", "[blobby][render]") {
    Rendered r = render(orthoCamera(100, 2) + "WorldBegin\nSurface \"constant\"\nBlobby 2 [1001 0 1001 16 0 2 0 1] [" +
                        ribMatrix({1, 1, 1}, {-0.4f, 0, 0}) + ribMatrix({1, 1, 1}, {0.4f, 0, 0}) +
                        "] [\"\"] \"vertex color Cs\" [1 0 0  0 0 1]\nWorldEnd\n");
    REQUIRE(r.errors == 0);
    // Far sides: each blob's own colour; the middle: half and half.
    const int row = 50;
    CHECK(r.channel(0, 10, row, kR) > 0.9f);
    CHECK(r.channel(0, 10, row, kB) < 0.1f);
    CHECK(r.channel(0, 89, row, kB) > 0.9f);
    CHECK(r.channel(0, 50, row, kR) == Approx(r.channel(0, 50, row, kB)).margin(0.05));
    CHECK(r.channel(0, 50, row, kR) + r.channel(0, 50, row, kB) == Approx(1).margin(0.02));
}

TEST_CASE("a Blobby moves with motion blur and takes displacement", "[blobby][render]") {
    const std::string m = ribMatrix({0.8f, 0.8f, 0.8f}, {0, 0, 0});
    const std::string code = "[1001 0] [";
    Rendered still = render(orthoCamera(100, 4) + "WorldBegin\nSurface \"constant\"\nBlobby 1 " + code + m +
                            "] [\"\"]\nWorldEnd\n");
    // The blob's floats move it from x = -0.3 to 0.3 over the shutter.
    Rendered moving = render("Shutter 0 1\n" + orthoCamera(100, 8) + "WorldBegin\nSurface \"constant\"\n"
                             "MotionBegin [0 1]\nBlobby 1 " + code + ribMatrix({0.8f, 0.8f, 0.8f}, {-0.3f, 0, 0}) +
                             "] [\"\"]\nBlobby 1 " + code + ribMatrix({0.8f, 0.8f, 0.8f}, {0.3f, 0, 0}) +
                             "] [\"\"]\nMotionEnd\nWorldEnd\n");
    REQUIRE(still.errors == 0);
    REQUIRE(moving.errors == 0);
    // Radius 0.4 (20 pixels at 50 a unit). Moving, each instant covers the same area, so the
    // alpha sums agree; a point 0.55 left of centre is covered while the centre is left of
    // -0.15 (a quarter of the shutter), one 0.75 left never, the centre always.
    const double disk = kPi * 20 * 20;
    CHECK(alphaSum(still) == Approx(disk).epsilon(0.01));
    CHECK(alphaSum(moving) == Approx(disk).epsilon(0.01));
    CHECK(moving.channel(0, 22, 50, kA) == Approx(0.25).margin(0.08));
    CHECK(moving.channel(0, 12, 50, kA) < 0.02f);
    CHECK(moving.channel(0, 50, 50, kA) > 0.99f);
    CHECK(still.channel(0, 22, 50, kA) == 0.0f);

    // Displacement 0.1 along the normal: radius 0.5.
    TempDir dir("blobby");
    dir.write("pushout.sl", "displacement pushout(float amount = 0.1) {\n"
                            "    P += amount * normalize(N);\n    N = calculatenormal(P);\n}\n");
    Rendered displaced = render("Option \"searchpath\" \"shader\" [\"" + dir.path.string() + ":@\"]\n" +
                                orthoCamera(100, 4) + "WorldBegin\nSurface \"constant\"\n"
                                "Attribute \"displacementbound\" \"sphere\" [0.15]\n"
                                "Displacement \"pushout\"\n"
                                "Blobby 1 " + code + m + "] [\"\"]\nWorldEnd\n");
    REQUIRE(displaced.errors == 0);
    CHECK(alphaSum(displaced) == Approx(kPi * 25 * 25).epsilon(0.01));
}

TEST_CASE("a Blobby casts ray-traced shadows", "[blobby][render][trace]") {
    // Looking down at a floor (y = -0.5) under a flat black blob over x in [0.1, 0.9], lit at
    // 45 degrees from +x: the blob's shadow falls 0.5 to its left, on floor the camera sees.
    Rendered r = render("Format 64 64 1\nPixelSamples 2 2\nScreenWindow -1 1 -1 1\n"
                        "Projection \"orthographic\"\nTranslate 0 0 5\nRotate -90 1 0 0\n"
                        "WorldBegin\nLightSource \"distantlight\" 1 \"from\" [1 1 0] \"to\" [0 0 0] "
                        "\"shadowname\" [\"raytrace\"]\nSurface \"matte\" \"Ka\" [0]\n"
                        "Polygon \"P\" [-1 -0.5 -1  -1 -0.5 1  1 -0.5 1  1 -0.5 -1]\n"
                        "Surface \"constant\"\nColor [0 0 0]\nBlobby 1 [1001 0] [" +
                        ribMatrix({0.8f, 0.3f, 0.8f}, {0.5f, 0, 0}) + "] [\"\"]\nWorldEnd\n");
    REQUIRE(r.errors == 0);
    CHECK(r.channel(0, 6, 32, kR) == Approx(std::sqrt(0.5)).margin(0.03));  // x = -0.8: lit
    CHECK(r.channel(0, 25, 32, kR) < 0.02f);                              // x = -0.2: shadowed
    CHECK(r.channel(0, 48, 32, kR) < 0.02f);                              // the blob itself
}

TEST_CASE("hostile Blobby input is refused or drawn without a crash", "[blobby][errors]") {
    const std::string m = ribMatrix({1, 1, 1}, {0, 0, 0});
    // Reads past the floats.
    Rendered past = render(orthoCamera(16, 1) + "WorldBegin\nBlobby 1 [1001 8] [" + m + "] [\"\"]\nWorldEnd\n");
    CHECK(past.errors == 1);
    CHECK(past.diagnostics.find("reads floats") != std::string::npos);
    // An operator naming a result not made yet.
    Rendered ahead = render(orthoCamera(16, 1) + "WorldBegin\nBlobby 1 [1001 0 0 2 0 5] [" + m + "] [\"\"]\nWorldEnd\n");
    CHECK(ahead.errors == 1);
    // A million blobs announced, one given.
    Rendered million = render(orthoCamera(16, 1) + "WorldBegin\nBlobby 1000000 [1001 0] [" + m + "] [\"\"]\nWorldEnd\n");
    CHECK(million.errors == 1);
    CHECK(million.diagnostics.find("nleaf is 1000000") != std::string::npos);
    // A blob divided by a zero constant: a zero field, nothing drawn, no error.
    Rendered byZero = render(orthoCamera(16, 1) + "WorldBegin\nBlobby 1 [1001 0 1000 16 5 0 1] [" + m +
                             " 0] [\"\"]\nWorldEnd\n");
    CHECK(byZero.errors == 0);
    CHECK(alphaSum(byZero) == 0.0);
    // A flat (degenerate) matrix: nothing to draw, no crash.
    Rendered flat = render(orthoCamera(16, 1) + "WorldBegin\nBlobby 1 [1001 0] [" +
                           ribMatrix({1, 1, 0}, {0, 0, 0}) + "] [\"\"]\nWorldEnd\n");
    CHECK(flat.errors == 0);
    // Many small blobs in a row render in one piece (the leaf grid).
    std::ostringstream code, floats;
    const int n = 400;
    for (int i = 0; i < n; ++i) {
        code << "1001 " << 16 * i << " ";
        floats << ribMatrix({0.05f, 0.05f, 0.05f}, {-0.9f + 1.8f * float(i) / (n - 1), 0, 0});
    }
    code << "0 " << n;
    for (int i = 0; i < n; ++i) code << " " << i;
    Rendered row = render(orthoCamera(200, 2) + "WorldBegin\nSurface \"constant\"\nBlobby " + std::to_string(n) +
                          " [" + code.str() + "] [" + floats.str() + "] [\"\"]\nWorldEnd\n");
    CHECK(row.errors == 0);
    for (int x = 15; x < 185; ++x) CHECK(row.channel(0, x, 100, kA) > 0.99f);  // one tube
}

TEST_CASE("a Blobby's mpoint values carry points into each blob's coordinate system",
          "[blobby][render]") {
    // PRMan's "vertex mpoint Pref": each blob's value is a matrix; Pref is the point taken
    // from the blob's space into it. Blob at (0.3, 0, 0), its Pref system 0.25 further along x
    // than the blob's own: Pref - P = (0.25, 0, 0) in object space everywhere on it.
    TempDir dir("blobby");
    dir.write("prefshift.sl",
              "surface prefshift(varying point Pref = 0) {\n"
              "    point d = transform(\"object\", Pref) - transform(\"object\", P);\n"
              "    Ci = color(xcomp(d), ycomp(d), zcomp(d));\n    Oi = 1;\n}\n");
    Rendered r = render("Option \"searchpath\" \"shader\" [\"" + dir.path.string() + ":@\"]\n" +
                        orthoCamera(64, 1) + "WorldBegin\nSurface \"prefshift\"\nBlobby 1 [1001 0] [" +
                        ribMatrix({1, 1, 1}, {0.3f, 0, 0}) + "] [\"\"] \"vertex mpoint Pref\" [" +
                        ribMatrix({1, 1, 1}, {0.55f, 0, 0}) + "]\nWorldEnd\n");
    REQUIRE(r.errors == 0);
    CHECK(r.channel(0, 41, 32, kR) == Approx(0.25).margin(1e-3));
    CHECK(r.channel(0, 41, 32, kG) == Approx(0).margin(1e-3));
    // Off-centre, Pref is interpolated across faces whose points move onto the surface.
    CHECK(r.channel(0, 48, 26, kR) == Approx(0.25).margin(4e-3));
}
