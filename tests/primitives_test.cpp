// Each primitive against an analytic answer: silhouette areas under an orthographic camera,
// depths of known limit points, watertightness of meshes.
#include <catch2/catch.hpp>
#include <random>

#include "reyes/geometry/teapot.h"
#include "tests/support/render.h"

using namespace reyes;
using namespace reyes::test;

namespace {

// Renders `geometry` with a constant shader through a 200 px orthographic camera over
// [-1, 1]^2 (100 px per unit) and returns the covered area in square units.
double coveredArea(const std::string& geometry, int spp = 4, Rendered* out = nullptr) {
    Rendered r = render(orthoCamera(200, spp) + "WorldBegin\nSurface \"constant\"\n" + geometry +
                        "\nWorldEnd\n");
    double area = r.sum(kA) / (100.0 * 100.0);
    if (out) *out = std::move(r);
    return area;
}

}  // namespace

TEST_CASE("quadrics: silhouette areas", "[primitives][quadrics]") {
    // Seen along z unless rotated; areas in square units.
    CHECK(coveredArea("Sphere 0.8 -0.8 0.8 360") == Approx(kPi * 0.64).epsilon(0.005));
    CHECK(coveredArea("Disk 0.3 0.7 360") == Approx(kPi * 0.49).epsilon(0.005));
    CHECK(coveredArea("Disk 0 0.7 180") == Approx(kPi * 0.49 / 2).epsilon(0.005));
    // Annulus of the torus from above: pi (R + r)^2 - pi (R - r)^2 = 4 pi R r
    CHECK(coveredArea("Torus 0.6 0.2 0 360 360") == Approx(4 * kPi * 0.6 * 0.2).epsilon(0.005));
    // Side views (rotated so z points up the image): rectangle, triangle.
    CHECK(coveredArea("Rotate -90 1 0 0 Cylinder 0.5 -0.6 0.6 360") == Approx(1.0 * 1.2).epsilon(0.005));
    CHECK(coveredArea("Rotate -90 1 0 0 Translate 0 0 -0.6 Cone 1.2 0.5 360") ==
          Approx(0.5 * 1.0 * 1.2).epsilon(0.005));
    // Paraboloid side view: the region under z = h (x / r)^2 inverted: area = 2 * (2/3) r h.
    CHECK(coveredArea("Rotate -90 1 0 0 Translate 0 0 -0.5 Paraboloid 0.6 0 1 360") ==
          Approx(4.0 / 3.0 * 0.6 * 1.0).epsilon(0.005));
    // Hyperboloid through (0.5, 0, -0.5) and (0, 0.5, 0.5) seen from above: an annulus
    // between the waist radius (0.5 / sqrt 2) and 0.5.
    CHECK(coveredArea("Hyperboloid 0.5 0 -0.5 0 0.5 0.5 360") ==
          Approx(kPi * (0.25 - 0.125)).epsilon(0.01));
}

TEST_CASE("polygons: convex, concave, holes, meshes", "[primitives][polygons]") {
    CHECK(coveredArea("Polygon \"P\" [-0.5 -0.5 0  0.5 -0.5 0  0.5 0.5 0  -0.5 0.5 0]") ==
          Approx(1.0).epsilon(0.002));
    // An L shape (concave): 3 unit quarters of a square of side 1.2.
    CHECK(coveredArea("Polygon \"P\" [-0.6 -0.6 0  0.6 -0.6 0  0.6 0 0  0 0 0  0 0.6 0  -0.6 0.6 0]") ==
          Approx(0.75 * 1.44).epsilon(0.003));
    // A square with a square hole.
    CHECK(coveredArea("GeneralPolygon [4 4] \"P\" [-0.8 -0.8 0  0.8 -0.8 0  0.8 0.8 0  -0.8 0.8 0"
                      "  -0.4 -0.4 0  -0.4 0.4 0  0.4 0.4 0  0.4 -0.4 0]") ==
          Approx(2.56 - 0.64).epsilon(0.003));
    CHECK(coveredArea("PointsGeneralPolygons [2] [4 3] [0 1 2 3 4 5 6] \"P\" [-0.8 -0.8 0  0.8 -0.8 0  0.8 0.8 0"
                      "  -0.8 0.8 0  -0.2 -0.2 0  0.2 -0.2 0  0 0.3 0]") ==
          Approx(2.56 - 0.5 * 0.4 * 0.5).epsilon(0.003));
}

TEST_CASE("long thin triangles dice to about their area, whichever corner comes first",
          "[primitives][polygons]") {
    // A right-angled sliver 1.6 units long and 0.04 high (160 x 4 px): collapsing a corner of
    // its long side makes a grid of about 160 x 160 micropolygons, collapsing its sharp corner
    // about 4 x 160. The covered area must not change, nor depend on the order the vertices
    // come in. (A sliver whose apex lies mid-way along its long side has no good corner: it
    // would have to be split.)
    const char* orders[] = {"-0.8 0 0  0.8 0 0  0.8 0.04 0", "0.8 0.04 0  -0.8 0 0  0.8 0 0",
                            "0.8 0 0  0.8 0.04 0  -0.8 0 0"};
    for (const char* order : orders) {
        INFO(order);
        Rendered r;
        const double area = coveredArea(std::string("Polygon \"P\" [") + order + "]", 4, &r);
        CHECK(area == Approx(0.5 * 1.6 * 0.04).epsilon(0.02));
        // 320 px^2 of triangle: a grid of a few times that, not of 160^2.
        CHECK(r.stats->get("reyes.micropolygons") < 4 * 320);
    }
}

TEST_CASE("bilinear and bicubic patches and patch meshes", "[primitives][patches]") {
    // A flat bicubic Bezier patch whose control points span [-0.6, 0.6]^2 evenly covers it.
    std::string bezier = "Patch \"bicubic\" \"P\" [";
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i)
            bezier += std::to_string(-0.6 + 0.4 * i) + " " + std::to_string(-0.6 + 0.4 * j) + " 0 ";
    bezier += "]";
    CHECK(coveredArea(bezier) == Approx(1.44).epsilon(0.003));
    CHECK(coveredArea("Patch \"bilinear\" \"P\" [-0.5 -0.5 0  0.5 -0.5 0  -0.5 0.5 0  0.5 0.5 0]") ==
          Approx(1.0).epsilon(0.003));
    // A uniform B-spline patch mesh of a regular grid covers the middle of its control hull:
    // with 6 x 6 points spaced 0.3 from -0.75, the surface spans [-0.45, 0.45]^2.
    std::string grid = "Basis \"b-spline\" 1 \"b-spline\" 1 PatchMesh \"bicubic\" 6 \"nonperiodic\" 6 \"nonperiodic\" \"P\" [";
    for (int j = 0; j < 6; ++j)
        for (int i = 0; i < 6; ++i)
            grid += std::to_string(-0.75 + 0.3 * i) + " " + std::to_string(-0.75 + 0.3 * j) + " 0 ";
    grid += "]";
    CHECK(coveredArea(grid) == Approx(0.81).epsilon(0.003));
    // Periodic in u: a B-spline tube around z seen from the side is a rectangle.
    std::string tube = "Rotate -90 1 0 0 Basis \"b-spline\" 1 \"b-spline\" 1 PatchMesh \"bicubic\" 8 \"periodic\" 4 \"nonperiodic\" \"P\" [";
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 8; ++i) {
            double a = 2 * kPi * i / 8;
            tube += std::to_string(0.5 * std::cos(a)) + " " + std::to_string(0.5 * std::sin(a)) + " " +
                    std::to_string(-0.9 + 0.6 * j) + " ";
        }
    tube += "]";
    Rendered r;
    double area = coveredArea(tube, 4, &r);
    // Height: the middle segment's [-0.3, 0.3] span (B-spline of evenly spaced rows); width: the
    // diameter of the B-spline circle through 8 points of radius 0.5 at its widest.
    CHECK(area > 0.5 * 0.6);
    CHECK(area < 1.0 * 0.6);
    int holes = 0;
    for (int y = 1; y < 199; ++y)
        for (int x = 1; x < 199; ++x)
            if (r.channel(0, x, y, kA) < 1 && r.channel(0, x - 1, y, kA) == 1 && r.channel(0, x + 1, y, kA) == 1 &&
                r.channel(0, x, y - 1, kA) == 1 && r.channel(0, x, y + 1, kA) == 1)
                ++holes;
    CHECK(holes == 0);  // the periodic seam is closed
}

TEST_CASE("subdivision surfaces: the limit of a cube", "[primitives][subdiv]") {
    // Catmull-Clark limit of a +-0.5 cube: the face centre sits at 34/81 of the half-width from
    // the centre (0.41975...). Seen head on, the depth at the image centre is 5 - 34/81.
    std::string cube =
        "SubdivisionMesh \"catmull-clark\" [4 4 4 4 4 4] [0 1 3 2  2 3 5 4  4 5 7 6  6 7 1 0  1 7 5 3  6 0 2 4]"
        " \"P\" [-0.5 -0.5 0.5  0.5 -0.5 0.5  -0.5 0.5 0.5  0.5 0.5 0.5  -0.5 0.5 -0.5  0.5 0.5 -0.5"
        "  -0.5 -0.5 -0.5  0.5 -0.5 -0.5]";
    Rendered r;
    coveredArea(cube, 2, &r);
    CHECK(r.channel(0, 100, 100, kZ) == Approx(5.0 - 34.0 / 81.0).epsilon(1e-4));
    // A closed mesh: no pinholes from any side.
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> angle(0, 360);
    for (int trial = 0; trial < 4; ++trial) {
        std::ostringstream g;
        g << "ShadingRate " << (trial + 1) * 0.7 << " Rotate " << angle(rng) << " 1 0 0 Rotate " << angle(rng)
          << " 0 1 0 Scale 1.5 1.5 1.5 " << cube;
        Rendered t;
        coveredArea(g.str(), 3, &t);
        int holes = 0;
        for (int y = 1; y < 199; ++y)
            for (int x = 1; x < 199; ++x) {
                if (t.channel(0, x, y, kA) >= 1) continue;
                bool surrounded = true;
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx)
                        if ((dx || dy) && t.channel(0, x + dx, y + dy, kA) < 1) surrounded = false;
                holes += surrounded;
            }
        INFO(g.str());
        CHECK(holes == 0);
    }
    // Loop scheme on a tetrahedron and an open mesh with interpolated boundary.
    CHECK(coveredArea("SubdivisionMesh \"loop\" [3 3 3 3] [0 1 2  0 2 3  0 3 1  1 3 2]"
                      " \"P\" [0 0.8 0  -0.7 -0.4 0.4  0.7 -0.4 0.4  0 -0.4 -0.8]") > 0.05);
    // A flat quad mesh with interpolateboundary reaches its corners: it covers the square.
    CHECK(coveredArea("SubdivisionMesh \"catmull-clark\" [4 4 4 4] [0 1 4 3  1 2 5 4  3 4 7 6  4 5 8 7]"
                      " [\"interpolateboundary\"] [0 0] [] []"
                      " \"P\" [-0.6 -0.6 0  0 -0.6 0  0.6 -0.6 0  -0.6 0 0  0 0 0  0.6 0 0  -0.6 0.6 0  0 0.6 0  0.6 0.6 0]") ==
          Approx(1.44).epsilon(0.01));
}

TEST_CASE("NURBS patches: rational, any order, trimmed", "[primitives][nurbs]") {
    // A flat bilinear NURBS patch over [-0.6, 0.6]^2.
    CHECK(coveredArea("NuPatch 2 2 [0 0 1 1] 0 1 2 2 [0 0 1 1] 0 1 \"P\" [-0.6 -0.6 0  0.6 -0.6 0  -0.6 0.6 0  0.6 0.6 0]") ==
          Approx(1.44).epsilon(0.003));
    // A disk of radius 0.7 as a rational quadratic NURBS (a full circle of 9 control points,
    // weights 1 and sqrt(2)/2) in u, collapsing to the centre in v (order 2).
    const double h = std::sqrt(0.5);
    double cx[9] = {1, 1, 0, -1, -1, -1, 0, 1, 1}, cy[9] = {0, 1, 1, 1, 0, -1, -1, -1, 0};
    double w[9] = {1, h, 1, h, 1, h, 1, h, 1};
    std::ostringstream disk;
    disk << "NuPatch 9 3 [0 0 0 0.25 0.25 0.5 0.5 0.75 0.75 1 1 1] 0 1 2 2 [0 0 1 1] 0 1 \"Pw\" [";
    for (int ring = 0; ring < 2; ++ring)
        for (int i = 0; i < 9; ++i) {
            double r = ring == 0 ? 0.7 : 0.0;
            disk << cx[i] * r * w[i] << " " << cy[i] * r * w[i] << " 0 " << w[i] << " ";
        }
    disk << "]";
    CHECK(coveredArea(disk.str()) == Approx(kPi * 0.49).epsilon(0.005));
    // A square loop of side 0.4 (in the patch's (u, v), which spans 1.2 units): its inside is
    // kept (the default sense, "inside", as PRMan and Aqsis keep it), or cut out ("outside").
    std::string trimmed = "TrimCurve [1] [2] [0 0 1 2 3 4 4] [0] [4] [5] [0.3 0.7 0.7 0.3 0.3] "
                          "[0.3 0.3 0.7 0.7 0.3] [1 1 1 1 1] "
                          "NuPatch 2 2 [0 0 1 1] 0 1 2 2 [0 0 1 1] 0 1 \"P\" [-0.6 -0.6 0  0.6 -0.6 0  -0.6 0.6 0  0.6 0.6 0]";
    CHECK(coveredArea(trimmed) == Approx(1.44 * 0.16).epsilon(0.01));
    CHECK(coveredArea("Attribute \"trimcurve\" \"sense\" \"inside\" " + trimmed) ==
          Approx(1.44 * 0.16).epsilon(0.01));
    CHECK(coveredArea("Attribute \"trimcurve\" \"sense\" \"outside\" " + trimmed) ==
          Approx(1.44 * (1 - 0.16)).epsilon(0.003));
    // A circle of radius 0.3 in (u, v) (a rational quadratic NURBS curve of 9 points) on the
    // patch: the disc stays, of radius 0.36 units.
    std::ostringstream circle;
    circle << "TrimCurve [1] [3] [0 0 0 0.25 0.25 0.5 0.5 0.75 0.75 1 1 1] [0] [1] [9] [";
    for (int i = 0; i < 9; ++i) circle << (0.5 + 0.3 * cx[i]) * w[i] << " ";
    circle << "] [";
    for (int i = 0; i < 9; ++i) circle << (0.5 + 0.3 * cy[i]) * w[i] << " ";
    circle << "] [";
    for (int i = 0; i < 9; ++i) circle << w[i] << " ";
    circle << "] NuPatch 2 2 [0 0 1 1] 0 1 2 2 [0 0 1 1] 0 1 \"P\" [-0.6 -0.6 0  0.6 -0.6 0  -0.6 0.6 0  0.6 0.6 0]";
    Rendered disc;
    CHECK(coveredArea(circle.str(), 4, &disc) == Approx(kPi * 0.36 * 0.36).epsilon(0.01));
    CHECK(disc.channel(0, 100, 100, kA) == 1.0f);  // the centre
    CHECK(disc.channel(0, 130, 70, kA) == 0.0f);   // a corner of the square, 0.42 out
    // Order 5 (degree 4) in both directions, flat: still covers its square.
    std::ostringstream quartic;
    quartic << "NuPatch 5 5 [0 0 0 0 0 1 1 1 1 1] 0 1 5 5 [0 0 0 0 0 1 1 1 1 1] 0 1 \"P\" [";
    for (int j = 0; j < 5; ++j)
        for (int i = 0; i < 5; ++i) quartic << -0.5 + 0.25 * i << " " << -0.5 + 0.25 * j << " 0 ";
    quartic << "]";
    CHECK(coveredArea(quartic.str()) == Approx(1.0).epsilon(0.003));
}

TEST_CASE("curves and points", "[primitives][curves]") {
    // A straight linear curve 1.2 long and 0.1 wide facing the camera: a 1.2 x 0.1 ribbon.
    CHECK(coveredArea("Curves \"linear\" [2] \"nonperiodic\" \"P\" [-0.6 0 0  0.6 0 0] \"constantwidth\" [0.1]") ==
          Approx(0.12).epsilon(0.01));
    // Width tapering linearly from 0.2 to 0: a triangle.
    CHECK(coveredArea("Curves \"linear\" [2] \"nonperiodic\" \"P\" [0 -0.6 0  0 0.6 0] \"width\" [0.2 0]") ==
          Approx(0.5 * 0.2 * 1.2).epsilon(0.01));
    // A straight uniform cubic B-spline of 4 points at x = -0.9, -0.3, 0.3, 0.9 runs from
    // (P0 + 4 P1 + P2) / 6 = -0.3 to (P1 + 4 P2 + P3) / 6 = 0.3.
    CHECK(coveredArea("Basis \"bezier\" 3 \"b-spline\" 1 Curves \"cubic\" [4] \"nonperiodic\" "
                      "\"P\" [-0.9 0 0  -0.3 0 0  0.3 0 0  0.9 0 0] \"constantwidth\" [0.05]") ==
          Approx(0.6 * 0.05).epsilon(0.01));
    // Disks: pi r^2 each.
    CHECK(coveredArea("Points \"P\" [-0.5 0 0  0.5 0 0  0 0.5 0] \"width\" [0.2 0.3 0.4]") ==
          Approx(kPi * (0.01 + 0.0225 + 0.04)).epsilon(0.01));
    CHECK(coveredArea("Points \"P\" [0 0 0] \"constantwidth\" [0.6]") == Approx(kPi * 0.09).epsilon(0.005));
}

namespace {

// The RMS difference over colour and alpha between `a` and `b` flipped left to right.
double mirroredRms(const FrameBuffer& a, const FrameBuffer& b) {
    double sum2 = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x)
            for (int c = 0; c < 4; ++c) {
                double d = a.pixel(x, y)[c] - b.pixel(a.width() - 1 - x, y)[c];
                sum2 += d * d;
            }
    return std::sqrt(sum2 / (4.0 * a.width() * a.height()));
}

}  // namespace

TEST_CASE("a mirroring camera mirrors the image: visible sides and normals stay", "[primitives][orientation]") {
    // RISpec 3.2 Orientation: a transformation with negative determinant toggles the handedness
    // of the current space, so a mirrored scene keeps its outsides out. Object-space colours
    // (red x, green z) tell which side of a Sides 1 surface shows; blue says N faces the eye.
    TempDir dir("orientation");
    dir.write("showside.sl",
              "surface showside() {\n"
              "    point Po = transform(\"object\", P);\n"
              "    Ci = color(0.5 + xcomp(Po), 0.5 + zcomp(Po), normalize(N) . normalize(I) < 0 ? 1 : 0);\n"
              "    Oi = 1;\n"
              "}\n");
    dir.write("grow.sl",
              "displacement grow(float amount = 0.1) {\n"
              "    P += amount * normalize(N);\n"
              "    N = calculatenormal(P);\n"
              "}\n");
    std::string cube =
        "SubdivisionMesh \"catmull-clark\" [4 4 4 4 4 4] [0 1 3 2  2 3 5 4  4 5 7 6  6 7 1 0  1 7 5 3  6 0 2 4] "
        "[\"interpolateboundary\"] [0 0] [] [] \"P\" [-0.5 -0.5 0.5  0.5 -0.5 0.5  -0.5 0.5 0.5  0.5 0.5 0.5  "
        "-0.5 0.5 -0.5  0.5 0.5 -0.5  -0.5 -0.5 -0.5  0.5 -0.5 -0.5]";
    std::string dome = "Patch \"bicubic\" \"P\" [";
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i)
            dome += std::to_string(-0.6 + 0.4 * i) + " " + std::to_string(-0.6 + 0.4 * j) + " " +
                    ((i == 1 || i == 2) && (j == 1 || j == 2) ? "0.5 " : "0 ");
    dome += "]";
    // Each case: both windings (or orientations) side by side, one of them facing the eye.
    const std::pair<const char*, std::string> cases[] = {
        {"polygons", "Polygon \"P\" [-0.9 -0.4 0  -0.9 0.4 0  -0.1 0.4 0  -0.1 -0.4 0]\n"
                     "Polygon \"P\" [0.1 -0.4 0  0.9 -0.4 0  0.9 0.4 0  0.1 0.4 0]\n"
                     "Polygon \"P\" [-0.3 0.5 0  0 0.9 0  0.2 0.5 0]\n"},
        {"sphere", "Translate 0.2 0.1 0\nRotate 30 0 1 0\nSphere 0.6 -0.6 0.4 300\n"},
        {"bilinear", "Patch \"bilinear\" \"P\" [-0.9 -0.5 0.2  -0.1 -0.5 -0.2  -0.9 0.5 -0.2  -0.1 0.5 0.2]\n"
                     "ReverseOrientation\n"
                     "Patch \"bilinear\" \"P\" [0.1 -0.3 0.2  0.9 -0.3 -0.2  0.1 0.7 -0.2  0.9 0.7 0.2]\n"},
        {"bicubic", "Translate -0.3 0 0\nRotate 200 1 1 0\n" + dome + "\n"},
        {"subdivision", "Translate 0.2 0 0\nRotate 30 1 1 0\nRotate 20 0 1 0\n" + cube + "\n"},
        {"displaced sphere", "Displacement \"grow\"\nAttribute \"displacementbound\" \"sphere\" [0.1]\n"
                             "Translate -0.2 0 0\nRotate 30 1 0 0\nSphere 0.5 -0.5 0.5 360\n"},
    };
    for (const auto& [name, geometry] : cases) {
        INFO(name);
        auto scene = [&](const std::string& camera, const std::string& world) {
            return "Option \"searchpath\" \"shader\" [\"" + dir.path.string() + ":@\"]\n" +
                   orthoCamera(64, 4, camera) + "WorldBegin\n" + world + "Sides 1\nSurface \"showside\"\n" +
                   geometry + "WorldEnd\n";
        };
        // The mirror in the camera, or in the world (the same, as it commutes with the
        // camera's Translate 0 0 5).
        Rendered plain = render(scene("", "")), mirrored = render(scene("Scale -1 1 1\n", "")),
                 mirroredWorld = render(scene("", "Scale -1 1 1\n"));
        INFO(plain.diagnostics << mirrored.diagnostics << mirroredWorld.diagnostics);
        REQUIRE(plain.errors == 0);
        REQUIRE(mirrored.errors == 0);
        REQUIRE(mirroredWorld.errors == 0);
        CHECK(mirroredRms(plain.image(), mirroredWorld.image()) < 0.03);
        const double covered = plain.sum(kA) / (64.0 * 64.0), facing = plain.sum(kB) / (64.0 * 64.0);
        const double rms = mirroredRms(plain.image(), mirrored.image());
        std::printf("orientation, %s: covers %.3f of the image, N faces the eye on %.3f; "
                    "RMS from the mirror image %.4f\n",
                    name, covered, facing, rms);
        CHECK(covered > 0.05);
        CHECK(facing > 0.9 * covered);  // N faces the eye wherever Sides 1 shows the surface
        CHECK(rms < 0.03);
        CHECK(mirrored.sum(kB) == Approx(plain.sum(kB)).epsilon(0.03));
    }
}

TEST_CASE("Geometry \"teapot\": Newell's teapot as its Bezier patches", "[primitives][teapot]") {
    // The silhouette seen from the front (object z up the image, the spout to the right) spans
    // what the patches span: their extremes, evaluated here from the data.
    float xmin = 1e9f, xmax = -1e9f, zmin = 1e9f, zmax = -1e9f;
    auto bernstein = [](int i, float t) {
        const float s = 1 - t, c[4] = {s * s * s, 3 * s * s * t, 3 * s * t * t, t * t * t};
        return c[i];
    };
    for (const auto& patch : kTeapotPatches)
        for (int a = 0; a <= 64; ++a)
            for (int b = 0; b <= 64; ++b) {
                float x = 0, z = 0;
                for (int j = 0; j < 4; ++j)
                    for (int i = 0; i < 4; ++i) {
                        const float w = bernstein(i, a / 64.0f) * bernstein(j, b / 64.0f);
                        x += w * kTeapotPoints[patch[4 * j + i]][0];
                        z += w * kTeapotPoints[patch[4 * j + i]][2];
                    }
                xmin = std::min(xmin, x), xmax = std::max(xmax, x);
                zmin = std::min(zmin, z), zmax = std::max(zmax, z);
            }
    Rendered r = render(orthoCamera(256, 2) + "WorldBegin\nSurface \"constant\"\nSides 1\n"
                        "Translate 0 -0.4 0\nScale 0.25 0.25 0.25\nRotate -90 1 0 0\n"
                        "Geometry \"teapot\"\nGeometry \"bunny\"\nWorldEnd\n");
    REQUIRE(r.errors == 0);
    CHECK(r.diagnostics.find("Geometry \"bunny\": not known") != std::string::npos);
    int x0 = 256, x1 = -1, y0 = 256, y1 = -1;
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 256; ++x)
            if (r.channel(0, x, y, kA) > 0.5f) {
                x0 = std::min(x0, x), x1 = std::max(x1, x);
                y0 = std::min(y0, y), y1 = std::max(y1, y);
            }
    // Pixel edges in object units: 128 pixels per unit of the view, 4 object units per unit.
    auto objectX = [](double px) { return (px / 128.0 - 1) * 4; };
    auto objectZ = [](double py) { return ((1 - py / 128.0) + 0.4) * 4; };
    std::printf("teapot: x %.3f to %.3f (patches %.3f to %.3f), z %.3f to %.3f (patches %.3f to %.3f), "
                "covers %.3f square units\n",
                objectX(x0), objectX(x1 + 1), xmin, xmax, objectZ(y1 + 1), objectZ(y0), zmin, zmax,
                r.sum(kA) / (128.0 * 128.0) * 16);
    const double pixel = 4 / 128.0;
    CHECK(objectX(x0) == Approx(xmin).margin(pixel));
    CHECK(objectX(x1 + 1) == Approx(xmax).margin(pixel));
    CHECK(objectZ(y1 + 1) == Approx(zmin).margin(pixel));
    CHECK(objectZ(y0) == Approx(zmax).margin(pixel));
    CHECK(r.sum(kA) / (128.0 * 128.0) * 16 > 8);  // the body alone is some 4 x 2.4
}
