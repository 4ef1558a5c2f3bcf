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
               const std::string& walls = "") {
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
                  "Surface \"indirectonly\" \"samples\" [256]" + walls + "\n" +
                  boxWalls() + "AttributeBegin\nSurface " + hairSurface + "\n" + strands +
                  "AttributeEnd\nWorldEnd\n");
}

// Where the strands are: a white-on-black render of them alone.
Rendered strandMask(const std::string& strands) {
    return render(
        "Format 96 96 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n"
        "Translate 0 0 3\nWorldBegin\nSurface \"constant\"\nColor [1 1 1]\n" +
        strands + "WorldEnd\n");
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
RootLight rootLight(const TempDir& dir, const std::string& strands) {
    RootLight r;
    r.cached = scene(dir, strands, "\"rootlight\"");
    r.reference = scene(dir, strands, "\"rootlight\" \"reference\" [1]");
    r.mask = strandMask(strands);
    r.c = meanOver(r.cached, r.mask);
    r.ref = meanOver(r.reference, r.mask);
    return r;
}

}  // namespace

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
