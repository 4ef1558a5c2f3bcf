// Irradiance caching on hair (book §3.2.4): hair is unseen by the cache's rays and takes no
// part in making it; its lookups are made at the roots, on the surface it grows from, and
// darkened towards the roots by the self-shadowing term.
#include <catch2/catch.hpp>
#include <cmath>
#include <sstream>

#include "tests/support/render.h"

using namespace reyes;
using namespace reyes::test;

namespace {

// A lawn of straight strands on the floor of the irradiance tests' box, leaning a little
// towards the camera so the whole strand shows: nx x nz strands, `height` tall, over
// x in [x0, x1] (the box's sphere touches the floor at x = -0.3, z = 0.2: beside it the
// light under the sphere changes too fast over the strands' spacing for any cache).
std::string lawn(int nx, int nz, float height, float x0 = -0.8f, float x1 = 0.8f,
                 float z0 = -0.6f, float z1 = 0.6f) {
    std::ostringstream s;
    std::ostringstream nv, P;
    int count = 0;
    for (int i = 0; i < nx; ++i)
        for (int k = 0; k < nz; ++k) {
            float x = x0 + (x1 - x0) * (i + 0.5f) / nx, z = z0 + (z1 - z0) * (k + 0.5f) / nz;
            P << x << " -1 " << z << "  " << x << " " << -1 + height << " " << z - 0.05f * height << "  ";
            ++count;
        }
    std::ostringstream up;
    for (int i = 0; i < count; ++i) nv << "2 ", up << "0 1 0 ";
    // The floor's normal at the roots (otherwise the strand's own direction).
    s << "Curves \"linear\" [" << nv.str() << "] \"nonperiodic\" \"P\" [" << P.str()
      << "] \"uniform normal Nroot\" [" << up.str() << "] \"constantwidth\" [0.04]\n";
    return s.str();
}

// The box lit by a point light, the walls through indirectonly.sl (their indirect light), the
// strands through a shader whose colour is its indirect light at the root: the cache's
// ("cached"), or a brute-force hemisphere of 1024 rays at the root ("reference": 0.002 off the
// floor, whose rays would otherwise start on it).
Rendered scene(const TempDir& dir, const std::string& strands, const std::string& hairSurface,
               const std::string& walls = "", int threads = 0) {
    std::string folder = shaderPath(dir);
    dir.write("rootlight.sl",
              "surface rootlight(float selfshadow = 0; float reference = 0;\n"
              "                  uniform point Proot = 0; uniform normal Nroot = 0) {\n"
              "    Oi = 1;\n"
              "    if (reference != 0)\n"
              "        Ci = indirectdiffuse(Proot + 0.002 * Nroot, Nroot, 1024, \"maxerror\", 0);\n"
              "    else\n"
              "        Ci = indirectdiffuse(P, Nroot, 256, \"hairroot\", Proot, \"hairnormal\", Nroot,\n"
              "                             \"selfshadow\", selfshadow);\n"
              "}\n");
    return render("Option \"searchpath\" \"shader\" [\"" + folder + ":@\"]\n" +
                      "Format 96 96 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n"
                      "Translate 0 0 3\nWorldBegin\n"
                      "LightSource \"pointlight\" 1 \"from\" [0.3 0.8 -0.2] \"intensity\" [0.6] "
                      "\"shadowname\" [\"raytrace\"]\n"
                      "Surface \"indirectonly\" \"samples\" [256]" +
                      walls + "\n" + boxWalls() + "AttributeBegin\nSurface " + hairSurface + "\n" +
                      strands + "AttributeEnd\nWorldEnd\n",
                  threads);
}

// Where the strands show: a white-on-black render of them, in front of `occluders` (black).
Rendered strandMask(const std::string& strands, const std::string& occluders = "") {
    return render(
        "Format 96 96 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n"
        "Translate 0 0 3\nWorldBegin\nAttributeBegin\nSurface \"matte\" \"Ka\" [0] \"Kd\" [0]\n" +
        occluders + "AttributeEnd\nSurface \"constant\"\nColor [1 1 1]\n" + strands + "WorldEnd\n");
}

// Mean of channel R over the pixels the strands cover (alpha of a strands-only render).
double meanOver(const Rendered& r, const Rendered& mask) {
    double sum = 0;
    int n = 0;
    for (int y = 0; y < 96; ++y)
        for (int x = 0; x < 96; ++x)
            if (mask.channel(0, x, y, kR) > 0.95f) {
                sum += r.channel(0, x, y, kR) + r.channel(0, x, y, kG) + r.channel(0, x, y, kB);
                ++n;
            }
    return n ? sum / n : 0.0;
}

// The strands' cached root light and a brute-force hemisphere at their roots, each averaged
// over where the strands show.
struct RootLight {
    Rendered cached, reference, mask;
    double c = 0, ref = 0;
};
RootLight rootLight(const TempDir& dir, const std::string& strands, bool occluded = false) {
    RootLight r;
    r.cached = scene(dir, strands, "\"rootlight\"");
    r.reference = scene(dir, strands, "\"rootlight\" \"reference\" [1]");
    r.mask = strandMask(strands, occluded ? boxWalls() : "");
    r.c = meanOver(r.cached, r.mask);
    r.ref = meanOver(r.reference, r.mask);
    return r;
}

// Fur on the box's sphere where the camera cannot see the skin: strands rooted just behind
// its silhouette, growing outwards, so that they show beyond its outline while their roots
// are hidden (where the frame's cache has no records).
std::string fringe(int around, int rows, float length) {
    const float cx = -0.3f, cy = -0.6f, cz = 0.2f, radius = 0.4f;
    std::ostringstream nv, P, N;
    for (int a = 0; a < around; ++a)
        for (int r = 0; r < rows; ++r) {
            const float phi = 6.2831853f * (a + 0.5f * (r % 2)) / around;
            const float tilt = 0.15f + 0.5f * float(r) / float(rows);  // radians behind the rim
            // The camera looks along +z: the rim lies in the xy plane, behind it is +z.
            const float dx = std::cos(tilt) * std::cos(phi), dy = std::cos(tilt) * std::sin(phi),
                        dz = std::sin(tilt);
            if (cy + radius * dy < -0.99f) continue;  // under the floor
            P << cx + radius * dx << " " << cy + radius * dy << " " << cz + radius * dz << "  "
              << cx + (radius + length) * dx << " " << cy + (radius + length) * dy << " "
              << cz + (radius + length) * dz << "  ";
            N << dx << " " << dy << " " << dz << " ";
            nv << "2 ";
        }
    return "Curves \"linear\" [" + nv.str() + "] \"nonperiodic\" \"P\" [" + P.str() +
           "] \"uniform normal Nroot\" [" + N.str() + "] \"constantwidth\" [0.04]\n";
}

}  // namespace

TEST_CASE("hair whose roots no record reaches takes its roots' light from records of its own",
          "[irradiance][hair]") {
    // Records are made where the camera may see the surface; these roots are hidden, so the
    // hair makes its own records there, which the frame's cache does not get. Reading the
    // frame's records from 4-16 times their reach instead (the other side of the sphere) was
    // 5-7% dark here, and fur.rib's hair 4-5% dark.
    TempDir dir("hairfringe");
    const std::string strands = fringe(32, 3, 0.3f);
    const RootLight light = rootLight(dir, strands, true);
    const Rendered bare = scene(dir, "", "\"rootlight\"");
    REQUIRE(light.cached.errors == 0);
    REQUIRE(light.reference.errors == 0);
    int covered = 0;
    for (int y = 0; y < 96; ++y)
        for (int x = 0; x < 96; ++x) covered += light.mask.channel(0, x, y, kR) > 0.95f;
    CAPTURE(covered, light.c, light.ref);
    REQUIRE(covered > 150);
    CHECK(light.ref > 0.01);
    CHECK(light.c == Approx(light.ref).epsilon(0.03));
    // Its records are its own: the frame's cache is the bare box's.
    const double hairRecords = light.cached.stats->get("irradiance.hair_records");
    CAPTURE(hairRecords);
    CHECK(hairRecords > 0);
    CHECK(light.cached.stats->get("irradiance.prepass_records") ==
          bare.stats->get("irradiance.prepass_records"));
    CHECK(light.cached.stats->get("irradiance.records") <= bare.stats->get("irradiance.records"));
    CHECK(bare.stats->get("irradiance.hair_records") == 0);
    // Made in the final pass, whose buckets run on both threads: the same image on one.
    const Rendered single = scene(dir, strands, "\"rootlight\"", "", 1);
    REQUIRE(single.errors == 0);
    int differing = 0;
    for (int y = 0; y < 96; ++y)
        for (int x = 0; x < 96; ++x)
            for (int c = 0; c < 4; ++c)
                differing += single.channel(0, x, y, c) != light.cached.channel(0, x, y, c);
    CHECK(differing == 0);
}

TEST_CASE("hair reads the irradiance cache at its roots and adds no records", "[irradiance][hair]") {
    TempDir dir("hair");
    const std::string strands = lawn(8, 6, 0.35f, 0.2f, 0.7f, -0.6f, -0.25f);
    Rendered bare = scene(dir, "", "\"rootlight\"");
    const RootLight light = rootLight(dir, strands);
    const Rendered& cached = light.cached;
    REQUIRE(bare.errors == 0);
    REQUIRE(cached.errors == 0);
    REQUIRE(light.reference.errors == 0);
    int covered = 0;
    for (int y = 0; y < 96; ++y)
        for (int x = 0; x < 96; ++x) covered += light.mask.channel(0, x, y, kR) > 0.95f;
    REQUIRE(covered > 300);

    // The hair adds no records: the prepass makes the bare box's cache, and the frame (whose
    // floor the strands partly hide, so it fills fewer gaps) no more than the bare one.
    // (Hair's shadows fall on what the camera sees, not on what the cache's rays hit.)
    const double records = bare.stats->get("irradiance.records");
    CHECK(records > 20);
    CHECK(cached.stats->get("irradiance.prepass_records") == bare.stats->get("irradiance.prepass_records"));
    CHECK(cached.stats->get("irradiance.records") <= records);
    // Its light is the root's: within 5% of a brute-force hemisphere at the roots (the strands
    // are unseen by those rays: the same as without them); 2.7% above here (3.1% before the
    // records' hemispheres were super-sampled).
    CHECK(light.ref > 0.01);
    CAPTURE(records, cached.stats->get("irradiance.interpolated"));
    CHECK(light.c == Approx(light.ref).epsilon(0.05));
}

TEST_CASE("hair over the whole floor takes its roots' light within 5%", "[irradiance][hair]") {
    // 108 strands over the whole floor, roots where the sphere touches it and at the walls'
    // feet, where the light changes faster than the records are spaced: 3.2% above the brute
    // force (8.7% before super-sampling: the cache's own noise, not the root approximation).
    TempDir dir("hairfloor");
    const RootLight light = rootLight(dir, lawn(12, 9, 0.35f));
    REQUIRE(light.cached.errors == 0);
    REQUIRE(light.reference.errors == 0);
    CHECK(light.ref > 0.01);
    CHECK(light.c == Approx(light.ref).epsilon(0.05));
}

TEST_CASE("hair's self-shadowing darkens the roots and leaves the tips", "[irradiance][hair]") {
    TempDir dir("hair");
    // Strands seen from the side: rows near the floor are roots, rows near the top tips.
    const std::string strands = lawn(16, 1, 0.5f);
    Rendered plain = scene(dir, strands, "\"rootlight\"");
    Rendered shadowed = scene(dir, strands, "\"rootlight\" \"selfshadow\" [0.8]");
    REQUIRE(plain.errors == 0);
    REQUIRE(shadowed.errors == 0);
    Rendered mask = strandMask(strands);
    // Mean over the lowest and the highest fifth of the strands' rows.
    int top = 96, bottom = -1;
    for (int y = 0; y < 96; ++y)
        for (int x = 0; x < 96; ++x)
            if (mask.channel(0, x, y, kR) > 0.95f) top = std::min(top, y), bottom = std::max(bottom, y);
    REQUIRE(bottom - top > 10);
    const int band = (bottom - top) / 5;
    auto mean = [&](const Rendered& r, int y0, int y1) {
        double s = 0;
        int n = 0;
        for (int y = y0; y <= y1; ++y)
            for (int x = 0; x < 96; ++x)
                if (mask.channel(0, x, y, kR) > 0.95f) s += r.channel(0, x, y, kR), ++n;
        return n ? s / n : 0.0;
    };
    const double plainRoots = mean(plain, bottom - band, bottom), plainTips = mean(plain, top, top + band);
    const double roots = mean(shadowed, bottom - band, bottom), tips = mean(shadowed, top, top + band);
    // Without the term the roots are brighter than with it (the term is 1 - 0.8 (1 - v): 0.2
    // at the root, the band's pixels filtered with the rows above them); the tips change by
    // less.
    CAPTURE(plainRoots, plainTips, roots, tips, top, bottom);
    CHECK(plainRoots > 0);
    CHECK(roots < 0.7 * plainRoots);
    CHECK(tips > 0.8 * plainTips);
    CHECK(roots / tips < 0.7 * plainRoots / plainTips);
}
