#include "bench/bench_scenes.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <vector>

namespace reyes::bench {

namespace {

// A small deterministic generator (the same scene on every platform).
struct Rng {
    uint64_t state;
    explicit Rng(uint64_t seed) : state(seed * 0x9e3779b97f4a7c15ull + 1) {}
    double next() {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        return double((state * 0x2545f4914f6cdd1dull) >> 11) * (1.0 / 9007199254740992.0);
    }
    double range(double a, double b) { return a + (b - a) * next(); }
};

constexpr double kTwoPi = 6.283185307179586;

void camera(std::ostringstream& o, int xres, int yres, int spp, float rate, const char* name) {
    o << "##RenderMan RIB\nversion 3.04\n"
      << "Format " << xres << " " << yres << " 1\n"
      << "PixelSamples " << spp << " " << spp << "\n"
      << "ShadingRate " << rate << "\n"
      << "PixelFilter \"gaussian\" 2 2\n"
      << "Shutter 0 1\n"
      << "Display \"" << name << "\" \"openexr\" \"rgba\"\n";
}

// A closed blob of revolution as a periodic b-spline patch mesh: 12 x 13 control points,
// 12 x 10 bicubic patches.
void blobPatchMesh(std::ostringstream& o, Rng& rng) {
    const int nu = 12, nv = 13;
    o << "PatchMesh \"bicubic\" " << nu << " \"periodic\" " << nv << " \"nonperiodic\" \"P\" [";
    double wobble = rng.range(0.05, 0.25);
    for (int j = 0; j < nv; ++j) {
        double v = double(j) / (nv - 1);
        double z = std::cos(v * kTwoPi / 2);
        double r = std::sin(v * kTwoPi / 2);
        if (j == 0 || j == nv - 1) r = 0;
        for (int i = 0; i < nu; ++i) {
            double a = kTwoPi * i / nu;
            double rr = r * (1 + wobble * std::sin(3 * a + 5 * v));
            char buf[96];
            std::snprintf(buf, sizeof buf, "%.4f %.4f %.4f ", rr * std::cos(a), rr * std::sin(a),
                          z);
            o << buf;
        }
    }
    o << "]\n";
}

// A cube of 6 x 4 x 4 quads under Catmull-Clark: a rounded box of 96 faces.
void roundedCube(std::ostringstream& o, Rng& rng) {
    const int n = 4;
    std::vector<double> P;
    std::vector<int> verts;
    // Vertices of the cube's surface grid, shared between faces by position.
    auto index = [&](int x, int y, int z) {
        for (size_t k = 0; k < P.size() / 3; ++k)
            if (P[3 * k] == x && P[3 * k + 1] == y && P[3 * k + 2] == z) return int(k);
        P.push_back(x);
        P.push_back(y);
        P.push_back(z);
        return int(P.size() / 3 - 1);
    };
    for (int face = 0; face < 6; ++face) {
        int axis = face / 2, side = face % 2 ? n : 0;
        for (int b = 0; b < n; ++b)
            for (int a = 0; a < n; ++a) {
                int corner[4][2] = {{a, b}, {a + 1, b}, {a + 1, b + 1}, {a, b + 1}};
                int q[4];
                for (int c = 0; c < 4; ++c) {
                    int p[3];
                    p[axis] = side;
                    p[(axis + 1) % 3] = corner[c][0];
                    p[(axis + 2) % 3] = corner[c][1];
                    q[c] = index(p[0], p[1], p[2]);
                }
                // Outward winding: flip on one side.
                if (face % 2) std::swap(q[1], q[3]);
                verts.insert(verts.end(), q, q + 4);
            }
    }
    o << "SubdivisionMesh \"catmull-clark\" [";
    for (size_t f = 0; f < verts.size() / 4; ++f) o << "4 ";
    o << "] [";
    for (int v : verts) o << v << " ";
    o << "] [\"interpolateboundary\"] [0 0] [] [] \"P\" [";
    double squash = rng.range(0.7, 1.3);
    for (size_t k = 0; k < P.size(); k += 3) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%.4f %.4f %.4f ", P[k] / n * 2 - 1,
                      (P[k + 1] / n * 2 - 1) * squash, P[k + 2] / n * 2 - 1);
        o << buf;
    }
    o << "]\n";
}

}  // namespace

std::string fieldScene(const FieldScene& s) {
    std::ostringstream o;
    camera(o, s.xres, s.yres, s.pixelSamples, s.shadingRate, "field.exr");
    o << "Projection \"perspective\" \"fov\" [40]\n"
      << "Rotate -28 1 0 0\nTranslate 0 -14 30\n"
      << "WorldBegin\n"
      << "LightSource \"distantlight\" 1 \"from\" [1 3 -2] \"to\" [0 0 0] \"intensity\" [0.9]\n"
      << "LightSource \"ambientlight\" 2 \"intensity\" [0.15]\n"
      << "Surface \"plastic\"\n"
      << "AttributeBegin\nColor [0.5 0.5 0.5]\nPolygon \"P\" [-60 0 -40  60 0 -40  60 0 60  -60 0 "
         "60]\nAttributeEnd\n";
    Rng rng(7);
    // Rows of objects receding from the camera, wider further away to fill the frame.
    int rows = int(std::sqrt(double(s.objects) / 1.8));
    int placed = 0;
    for (int row = 0; placed < s.objects; ++row) {
        int perRow = (s.objects - placed) / std::max(1, rows - row);
        if (row >= rows - 1) perRow = s.objects - placed;
        double z = -20 + 50.0 * row / std::max(1, rows - 1);
        double halfWidth = 14 + 0.75 * (z + 20);
        for (int k = 0; k < perRow; ++k, ++placed) {
            double x = -halfWidth + 2 * halfWidth * (k + rng.range(0.2, 0.8)) / perRow;
            double size = rng.range(0.45, 0.8);
            bool moving = rng.next() < s.movingFraction;
            o << "AttributeBegin\n";
            o << "Color [" << rng.range(0.2, 1) << " " << rng.range(0.2, 1) << " "
              << rng.range(0.2, 1) << "]\n";
            o << "Translate " << x << " " << size << " " << z << "\n";
            if (moving) {
                double dx = rng.range(-0.25, 0.25), dy = rng.range(0, 0.2);
                o << "MotionBegin [0 1]\nTranslate 0 0 0\nTranslate " << dx << " " << dy
                  << " 0\nMotionEnd\n";
            }
            o << "Rotate " << rng.range(0, 360) << " 0 1 0\n";
            o << "Scale " << size << " " << size << " " << size << "\n";
            if (placed % 2 == 0) {
                o << "Rotate -90 1 0 0\n";
                blobPatchMesh(o, rng);
            } else {
                roundedCube(o, rng);
            }
            o << "AttributeEnd\n";
        }
    }
    o << "WorldEnd\n";
    return o.str();
}

std::string bikeScene() {
    std::ostringstream o;
    camera(o, 1920, 1080, 3, 1, "bike.exr");
    o << "Projection \"perspective\" \"fov\" [30]\nTranslate 0 0 9\nRotate -15 1 0 0\nRotate 30 0 "
         "1 0\n"
      << "WorldBegin\n"
      << "LightSource \"distantlight\" 1 \"from\" [1 2 -2] \"to\" [0 0 0]\n"
      << "LightSource \"ambientlight\" 2 \"intensity\" [0.2]\n"
      << "Surface \"plastic\"\nBasis \"bezier\" 3 \"bezier\" 3\n";
    Rng rng(11);
    // Tubes: bicubic Bezier patches around a bent axis; wheels: tori of patches; ~10K in all.
    auto tube = [&](double x0, double y0, double x1, double y1, double r, int segments) {
        for (int s = 0; s < segments; ++s)
            for (int q = 0; q < 4; ++q) {
                o << "Patch \"bicubic\" \"P\" [";
                for (int j = 0; j < 4; ++j) {
                    double t = (s + j / 3.0) / segments;
                    double cx = x0 + (x1 - x0) * t, cy = y0 + (y1 - y0) * t;
                    for (int i = 0; i < 4; ++i) {
                        double a = kTwoPi * (q + i / 3.0) / 4;
                        // Bezier circle quarter: control points on the tangent lines (k = 0.5523).
                        double k = (i == 1 || i == 2) ? 1.0 / std::cos(kTwoPi / 8 / 1.5) : 1.0;
                        o << cx << " " << cy + r * k * std::cos(a) << " " << r * k * std::sin(a)
                          << " ";
                    }
                }
                o << "]\n";
            }
    };
    for (int frame = 0; frame < 3; ++frame) {
        o << "AttributeBegin\nColor [0.8 0.1 0.1]\nTranslate 0 0 " << (frame - 1) * 0.15 << "\n";
        tube(-1.2, 0, 0.8, 0.1, 0.05, 160);
        tube(-1.2, 0, -0.4, 1.0, 0.045, 160);
        tube(0.8, 0.1, 0.5, 1.1, 0.045, 160);
        tube(-0.4, 1.0, 0.5, 1.1, 0.04, 160);
        o << "AttributeEnd\n";
    }
    for (int w = 0; w < 2; ++w) {
        o << "AttributeBegin\nColor [0.1 0.1 0.1]\nTranslate " << (w ? 1.6 : -1.8) << " 0 0\n";
        // Tyre: 64 x 8 patches on a torus; spokes: thin tubes.
        for (int s = 0; s < 64; ++s)
            for (int q = 0; q < 8; ++q) {
                o << "Patch \"bicubic\" \"P\" [";
                for (int j = 0; j < 4; ++j) {
                    double a = kTwoPi * (s + j / 3.0) / 64;
                    for (int i = 0; i < 4; ++i) {
                        double b = kTwoPi * (q + i / 3.0) / 8;
                        double R = 0.9 + 0.07 * std::cos(b);
                        o << R * std::cos(a) << " " << R * std::sin(a) << " " << 0.07 * std::sin(b)
                          << " ";
                    }
                }
                o << "]\n";
            }
        for (int sp = 0; sp < 36; ++sp) {
            double a = kTwoPi * sp / 36;
            tube(0, 0, 0.85 * std::cos(a), 0.85 * std::sin(a), 0.008, 16);
        }
        o << "AttributeEnd\n";
    }
    (void)rng;
    o << "WorldEnd\n";
    return o.str();
}

std::string zooScene() {
    std::ostringstream o;
    camera(o, 1920, 1080, 4, 1, "zoo.exr");
    o << "Projection \"perspective\" \"fov\" [40]\nTranslate 0 0 14\n"
      << "WorldBegin\n"
      << "LightSource \"distantlight\" 1 \"from\" [1 1 -1] \"to\" [0 0 0]\n"
      << "LightSource \"ambientlight\" 2 \"intensity\" [0.15]\nSurface \"plastic\"\n";
    Rng rng(3);
    const char* shapes[] = {"Sphere 0.8 -0.8 0.8 360",
                            "Cone 1.2 0.6 360",
                            "Cylinder 0.5 -0.6 0.6 360",
                            "Torus 0.6 0.2 0 360 360",
                            "Paraboloid 0.6 0 1 360",
                            "Hyperboloid 0.3 -0.5 -0.6 0.5 0.3 0.6 360",
                            "Disk 0 0.7 360"};
    for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 10; ++x) {
            int k = (x + y * 10) % 9;
            o << "AttributeBegin\nColor [" << rng.range(0.3, 1) << " " << rng.range(0.3, 1) << " "
              << rng.range(0.3, 1) << "]\nTranslate " << (x - 4.5) * 1.9 << " " << (y - 2.5) * 1.9
              << " 0\nRotate " << rng.range(0, 90) << " 1 1 0\n";
            // Deformation blur: the primitive itself in a motion block.
            double g = rng.range(1.05, 1.3);
            if (k < 7) {
                o << "MotionBegin [0 1]\n" << shapes[k] << "\n";
                std::string s = shapes[k];
                // The second key: the same quadric, grown (its first size argument scaled).
                size_t sp = s.find(' ');
                size_t sp2 = s.find(' ', sp + 1);
                double first = std::atof(s.substr(sp + 1, sp2 - sp - 1).c_str());
                if (k == 6) {  // Disk: height radius
                    size_t sp3 = s.find(' ', sp2 + 1);
                    double radius = std::atof(s.substr(sp2 + 1, sp3 - sp2 - 1).c_str());
                    o << "Disk 0 " << radius * g << " 360\n";
                } else {
                    o << s.substr(0, sp) << " " << first * g << s.substr(sp2) << "\n";
                }
                o << "MotionEnd\n";
            } else if (k == 7) {
                o << "MotionBegin [0 1]\n";
                for (double sc : {1.0, g}) {
                    o << "PatchMesh \"bicubic\" 4 \"nonperiodic\" 4 \"nonperiodic\" \"P\" [";
                    for (int j = 0; j < 4; ++j)
                        for (int i = 0; i < 4; ++i)
                            o << (i - 1.5) * 0.5 * sc << " " << (j - 1.5) * 0.5 << " "
                              << ((i + j) % 3 - 1) * 0.3 << " ";
                    o << "]\n";
                }
                o << "MotionEnd\n";
            } else {
                o << "MotionBegin [0 1]\n";
                for (double sc : {1.0, g}) {
                    o << "SubdivisionMesh \"catmull-clark\" [4 4 4 4 4 4] [0 1 3 2 2 3 5 4 4 5 7 6 "
                         "6 7 1 0 1 7 5 3 6 0 2 4]"
                         " [\"interpolateboundary\"] [0 0] [] [] \"P\" [";
                    const double corners[8][3] = {{-1, -1, 1},  {1, -1, 1},  {-1, 1, 1},
                                                  {1, 1, 1},    {-1, 1, -1}, {1, 1, -1},
                                                  {-1, -1, -1}, {1, -1, -1}};
                    for (const auto& c : corners)
                        o << 0.5 * sc * c[0] << " " << 0.5 * c[1] << " " << 0.5 * c[2] << " ";
                    o << "]\n";
                }
                o << "MotionEnd\n";
            }
            o << "AttributeEnd\n";
        }
    o << "WorldEnd\n";
    return o.str();
}

std::string shotScene() {
    std::ostringstream o;
    camera(o, 1920, 1080, 6, 1, "shot.exr");
    o << "Projection \"perspective\" \"fov\" [35]\nDepthOfField 1.4 0.085 9\n"
      << "Translate 0 -1 10\nRotate -10 1 0 0\n"
      << "WorldBegin\n"
      << "LightSource \"distantlight\" 1 \"from\" [-1 2 -1] \"to\" [0 0 0]\n"
      << "LightSource \"ambientlight\" 2 \"intensity\" [0.2]\nSurface \"plastic\"\n"
      << "AttributeBegin\nColor [0.6 0.55 0.5]\nPolygon \"P\" [-20 0 -10  20 0 -10  20 0 30  -20 0 "
         "30]\nAttributeEnd\n";
    Rng rng(5);
    // Exported-mesh style: many polygon meshes (PointsPolygons) of a few hundred quads, some
    // moving.
    for (int k = 0; k < 160; ++k) {
        double x = rng.range(-9, 9), z = rng.range(-6, 20), s = rng.range(0.3, 0.9);
        o << "AttributeBegin\nColor [" << rng.range(0.2, 1) << " " << rng.range(0.2, 1) << " "
          << rng.range(0.2, 1) << "]\nTranslate " << x << " " << s << " " << z << "\n";
        if (k % 3 == 0)
            o << "MotionBegin [0 1]\nTranslate 0 0 0\nTranslate " << rng.range(-0.12, 0.12) << " 0 "
              << rng.range(-0.3, 0.3) << "\nMotionEnd\n";
        o << "Scale " << s << " " << s << " " << s << "\n";
        // A faceted sphere as a 16 x 12 quad mesh.
        const int nu = 16, nv = 12;
        o << "PointsPolygons [";
        for (int f = 0; f < nu * nv; ++f) o << "4 ";
        o << "] [";
        for (int j = 0; j < nv; ++j)
            for (int i = 0; i < nu; ++i) {
                int a = j * nu + i, b = j * nu + (i + 1) % nu;
                o << a << " " << b << " " << b + nu << " " << a + nu << " ";
            }
        o << "] \"P\" [";
        for (int j = 0; j <= nv; ++j) {
            double v = kTwoPi / 2 * j / nv;
            for (int i = 0; i < nu; ++i) {
                double u = kTwoPi * i / nu;
                o << std::sin(v) * std::cos(u) << " " << std::cos(v) << " "
                  << std::sin(v) * std::sin(u) << " ";
            }
        }
        o << "]\nAttributeEnd\n";
    }
    o << "WorldEnd\n";
    return o.str();
}

}  // namespace reyes::bench
