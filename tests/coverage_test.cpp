// Geometry and visibility against analytic answers: coverage, motion blur, depth of field,
// and no cracks between the pieces of split surfaces.
#include <catch2/catch.hpp>
#include <random>

#include "tests/support/render.h"

using namespace reyes;
using namespace reyes::test;

namespace {

// Fraction of the pixel [x, x+1] x [y, y+1] inside the circle (cx, cy, r), by fine
// integration (the analytic reference).
double circleCoverage(double x, double y, double cx, double cy, double r) {
    const int n = 64;
    int in = 0;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            double px = x + (i + 0.5) / n, py = y + (j + 0.5) / n;
            if ((px - cx) * (px - cx) + (py - cy) * (py - cy) <= r * r) ++in;
        }
    return double(in) / (n * n);
}

}  // namespace

TEST_CASE("a disk of known projected area renders to the right summed alpha", "[render][coverage]") {
    // Orthographic, 200 px over [-1, 1]: radius 0.6 is 60 px, area pi * 3600 px^2.
    Rendered r = render(orthoCamera(200, 4) +
                        "WorldBegin\nSurface \"constant\"\nDisk 0 0.6 360\nWorldEnd\n");
    REQUIRE(r.frames.size() == 1);
    double expected = kPi * 60.0 * 60.0;
    double alpha = r.sum(kA);
    INFO("summed alpha " << alpha << ", expected " << expected);
    CHECK(std::fabs(alpha - expected) / expected < 0.005);
    // And per pixel, against the exact circle coverage.
    double se = 0;
    for (int y = 0; y < 200; ++y)
        for (int x = 0; x < 200; ++x) {
            double ref = circleCoverage(x, y, 100, 100, 60);
            double d = r.channel(0, x, y, kA) - ref;
            se += d * d;
        }
    CHECK(std::sqrt(se / (200 * 200)) < 0.01);
}

TEST_CASE("a square moving over the shutter gives the time-averaged coverage", "[render][motion]") {
    // A 0.4-wide square moving 0.8 to the right during the shutter, orthographic, 100 px.
    auto reference = [](double px, double py, auto xAt) {
        // Coverage of pixel (px, py) averaged over time: y is always inside rows 30..70.
        double yin = std::max(0.0, std::min(py + 1, 70.0) - std::max(py, 30.0));
        const int steps = 4000;
        double acc = 0;
        for (int k = 0; k < steps; ++k) {
            double t = (k + 0.5) / steps;
            double left = xAt(t);  // raster x of the square's left edge
            acc += std::max(0.0, std::min(px + 1, left + 20.0) - std::max(px, left));
        }
        return acc / steps * yin;
    };
    SECTION("linear motion") {
        Rendered r = render(orthoCamera(100, 8, "Shutter 0 1\n") +
                            "WorldBegin\nSurface \"constant\"\n"
                            "MotionBegin [0 1] Translate -0.6 0 0 Translate 0.2 0 0 MotionEnd\n"
                            "Polygon \"P\" [0 -0.4 0  0.4 -0.4 0  0.4 0.4 0  0 0.4 0]\nWorldEnd\n");
        double se = 0;
        for (int y = 0; y < 100; ++y)
            for (int x = 0; x < 100; ++x) {
                double ref = reference(x, y, [](double t) { return 20.0 + 40.0 * t; });
                double d = r.channel(0, x, y, kA) - ref;
                se += d * d;
            }
        CHECK(std::sqrt(se / 10000) < 0.01);
        CHECK(r.sum(kA) == Approx(20.0 * 40.0).epsilon(0.01));
    }
    SECTION("multi-segment motion follows the piecewise path") {
        Rendered r = render(orthoCamera(100, 8, "Shutter 0 1\n") +
                            "WorldBegin\nSurface \"constant\"\n"
                            "MotionBegin [0 0.25 1] Translate -0.6 0 0 Translate 0.2 0 0 "
                            "Translate -0.2 0 0 MotionEnd\n"
                            "Polygon \"P\" [0 -0.4 0  0.4 -0.4 0  0.4 0.4 0  0 0.4 0]\nWorldEnd\n");
        auto path = [](double t) {
            // raster left edge: x = 50 + 50 * tx, tx: -0.6 -> 0.2 (t 0..0.25) -> -0.2 (t ..1)
            double tx = t < 0.25 ? -0.6 + 0.8 * (t / 0.25) : 0.2 - 0.4 * ((t - 0.25) / 0.75);
            return 50.0 + 50.0 * tx;
        };
        double se = 0;
        for (int y = 0; y < 100; ++y)
            for (int x = 0; x < 100; ++x) {
                double d = r.channel(0, x, y, kA) - reference(x, y, path);
                se += d * d;
            }
        CHECK(std::sqrt(se / 10000) < 0.01);
    }
    SECTION("deformation blur moves the vertices") {
        Rendered r = render(orthoCamera(100, 8, "Shutter 0 1\n") +
                            "WorldBegin\nSurface \"constant\"\nMotionBegin [0 1]\n"
                            "Polygon \"P\" [-0.6 -0.4 0  -0.2 -0.4 0  -0.2 0.4 0  -0.6 0.4 0]\n"
                            "Polygon \"P\" [0.2 -0.4 0  0.6 -0.4 0  0.6 0.4 0  0.2 0.4 0]\n"
                            "MotionEnd\nWorldEnd\n");
        double se = 0;
        for (int y = 0; y < 100; ++y)
            for (int x = 0; x < 100; ++x) {
                double d = r.channel(0, x, y, kA) - reference(x, y, [](double t) { return 20.0 + 40.0 * t; });
                se += d * d;
            }
        CHECK(std::sqrt(se / 10000) < 0.01);
    }
}

TEST_CASE("depth of field: an out-of-focus point blurs to the circle of confusion", "[render][dof]") {
    // Perspective fov 90 at 200 px: focal scale 100 px per unit of x/z. A small sphere at z = 10
    // with focus at z = 5: lens radius = focallength / (2 fstop) = 0.5 / (2 * 0.5) = 0.5 camera
    // units, so the blur radius is 100 * 0.5 * |1/5 - 1/10| = 5 pixels. The sphere itself is
    // 100 * 0.1 / 10 = 1 pixel in radius: the image is the 5-pixel disk convolved with it.
    std::string camera = "Format 200 200 1\nPixelSamples 16 16\nPixelFilter \"box\" 1 1\n"
                         "Projection \"perspective\" \"fov\" 90\n";
    std::string world = "WorldBegin\nSurface \"constant\"\nTranslate 0 0 10\n"
                        "Sphere 0.1 -0.1 0.1 360\nWorldEnd\n";
    Rendered r = render(camera + "DepthOfField 0.5 0.5 5\n" + world);
    Rendered sharp = render(camera + world);
    // For a uniform disk of radius R, the mean squared distance from the centre is R^2 / 2; for
    // the convolution of two disks the second moments add.
    double m = 0, mx = 0, my = 0, w = 0;
    const FrameBuffer& f = r.image();
    for (int y = 0; y < 200; ++y)
        for (int x = 0; x < 200; ++x) {
            double a = f.pixel(x, y)[kA];
            mx += a * (x + 0.5);
            my += a * (y + 0.5);
            w += a;
        }
    REQUIRE(w > 0);
    mx /= w;
    my /= w;
    for (int y = 0; y < 200; ++y)
        for (int x = 0; x < 200; ++x) {
            double a = f.pixel(x, y)[kA];
            m += a * ((x + 0.5 - mx) * (x + 0.5 - mx) + (y + 0.5 - my) * (y + 0.5 - my));
        }
    const double sphereRadius = 1.0;
    double radius = std::sqrt(2 * m / w - sphereRadius * sphereRadius);
    INFO("measured blur radius " << radius << " px, centre " << mx << ", " << my);
    CHECK(radius == Approx(5.0).epsilon(0.03));
    CHECK(mx == Approx(100).margin(0.2));
    CHECK(my == Approx(100).margin(0.2));
    // Energy is conserved: the blurred point covers as much as the sharp one.
    CHECK(w == Approx(sharp.sum(kA)).epsilon(0.05));
    // And in focus it stays within its own 1-pixel radius.
    double near = 0;
    for (int y = 98; y < 102; ++y)
        for (int x = 98; x < 102; ++x) near += sharp.channel(0, x, y, kA);
    CHECK(near == Approx(sharp.sum(kA)).epsilon(1e-6));
}

namespace {

// Pixels with alpha below 1 whose eight neighbours all have alpha 1: pinholes (cracks).
int pinholes(const FrameBuffer& f) {
    int holes = 0;
    for (int y = 1; y + 1 < f.height(); ++y)
        for (int x = 1; x + 1 < f.width(); ++x) {
            if (f.pixel(x, y)[kA] >= 1.0f) continue;
            bool surrounded = true;
            for (int dy = -1; dy <= 1 && surrounded; ++dy)
                for (int dx = -1; dx <= 1 && surrounded; ++dx)
                    if ((dx || dy) && f.pixel(x + dx, y + dy)[kA] < 1.0f) surrounded = false;
            holes += surrounded;
        }
    return holes;
}

}  // namespace

TEST_CASE("no cracks: split surfaces at random orientations and shading rates are watertight",
          "[render][cracks]") {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> angle(0, 360), rate(0.3f, 8.0f);
    const char* shapes[] = {
        "Sphere 0.8 -0.8 0.8 360",
        "Torus 0.6 0.25 0 360 360",
        // A patch mesh and a polygon mesh with shared edges between faces.
        "PointsPolygons [4 4 4 4] [0 1 4 3  1 2 5 4  3 4 7 6  4 5 8 7]"
        " \"P\" [-0.8 -0.8 0  0 -0.8 0.3  0.8 -0.8 0  -0.8 0 0.3  0 0 0.6  0.8 0 0.3"
        "  -0.8 0.8 0  0 0.8 0.3  0.8 0.8 0]",
    };
    for (const char* shape : shapes) {
        for (int trial = 0; trial < 6; ++trial) {
            std::ostringstream rib;
            rib << orthoCamera(160, 3) << "WorldBegin\nSurface \"constant\"\nShadingRate "
                << rate(rng) << "\nRotate " << angle(rng) << " 1 0 0\nRotate " << angle(rng)
                << " 0 1 0\nRotate " << angle(rng) << " 0 0 1\n" << shape << "\nWorldEnd\n";
            Rendered r = render(rib.str());
            INFO(rib.str());
            CHECK(pinholes(r.image()) == 0);
            CHECK(r.sum(kA) > 1000);
        }
    }
}

TEST_CASE("a sphere is exactly opaque inside its silhouette", "[render][cracks]") {
    for (float rate : {0.25f, 1.0f, 4.0f, 16.0f}) {
        std::ostringstream rib;
        rib << orthoCamera(128, 4) << "WorldBegin\nShadingRate " << rate
            << "\nSurface \"constant\"\nRotate 37 1 1 0\nSphere 0.9 -0.9 0.9 360\nWorldEnd\n";
        Rendered r = render(rib.str());
        int bad = 0;
        for (int y = 0; y < 128; ++y)
            for (int x = 0; x < 128; ++x) {
                // Pixels whose farthest corner is inside the projected circle (radius 57.6 px).
                double fx = std::max(std::fabs(x - 64.0), std::fabs(x + 1 - 64.0));
                double fy = std::max(std::fabs(y - 64.0), std::fabs(y + 1 - 64.0));
                // The silhouette of a diced sphere is a polygon inside the circle: allow for
                // the chord sag of micropolygons (half a pixel).
                if (std::sqrt(fx * fx + fy * fy) < 57.6 - 0.75 && r.channel(0, x, y, kA) != 1.0f) ++bad;
            }
        INFO("shading rate " << rate);
        CHECK(bad == 0);
    }
}
