// Global illumination below the first bounce (book §4.3): emission at ray hits and bounces by
// path tracing, against furnaces whose answer is known in closed form.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "icache/photon_map.h"
#include "tests/support/render.h"

using reyes::test::render;
using reyes::test::supportShaders;

namespace {

// The camera at the centre of a closed cube whose inside is matte of albedo rho and glows
// with Ke (seen by rays through Attribute "irradiance" "color emission"): every point's
// radiance after n bounces is Ke (1 + rho + ... + rho^n), and Ke / (1 - rho) with all of them.
// (Flat walls: a curved one's coarse tessellation lets grazing rays slip out between it and
// the true surface, 2 error / radius of them, 0.4% for a unit sphere.) The camera sees the
// front wall; the others are seen by rays alone.
std::string furnace(float rho, float ke, int bounces, int pathtrace, const std::string& extra = "",
                    float maxerror = 0, const std::string& world = "") {
    char buf[2000];
    std::snprintf(buf, sizeof buf,
                  "Option \"searchpath\" \"shader\" [\"%s:@\"]\n%s"
                  "Format 16 16 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [60]\n"
                  "WorldBegin\n%s"
                  "Attribute \"irradiance\" \"color emission\" [%g %g %g]\n"
                  "Color [%g %g %g]\nSides 2\n"
                  "Surface \"glowmatte\" \"Ke\" [%g %g %g] \"samples\" [64] \"bounces\" [%d] "
                  "\"pathtrace\" [%d] \"maxerror\" [%g]\n"
                  "Polygon \"P\" [-1 -1 1  1 -1 1  1 1 1  -1 1 1]\n"
                  "Attribute \"visibility\" \"int camera\" [0]\n"
                  "Polygon \"P\" [-1 -1 -1  1 -1 -1  1 1 -1  -1 1 -1]\n"
                  "Polygon \"P\" [-1 -1 -1  -1 1 -1  -1 1 1  -1 -1 1]\n"
                  "Polygon \"P\" [1 -1 -1  1 1 -1  1 1 1  1 -1 1]\n"
                  "Polygon \"P\" [-1 -1 -1  1 -1 -1  1 -1 1  -1 -1 1]\n"
                  "Polygon \"P\" [-1 1 -1  1 1 -1  1 1 1  -1 1 1]\nWorldEnd\n",
                  supportShaders().c_str(), extra.c_str(), world.c_str(), ke, ke, ke, rho, rho, rho,
                  ke, ke, ke, bounces, pathtrace, maxerror);
    return buf;
}

double meanRed(const reyes::test::Rendered& r) {
    const auto& f = r.image();
    return r.sum(0) / double(f.width() * f.height());
}

}  // namespace

TEST_CASE("a glowing furnace's light by paths is the closed form's", "[gi]") {
    const float rho = 0.5f, ke = 0.2f;
    for (int bounces : {1, 3}) {
        // Exact: below the third bounce nothing is random in a furnace (every direction brings
        // the same light), so the truncated series comes out to rounding.
        auto r = render(furnace(rho, ke, bounces, 1));
        INFO(r.diagnostics);
        REQUIRE(r.errors == 0);
        double expected = 0;
        for (int k = 0; k <= bounces; ++k) expected += ke * std::pow(rho, k);
        std::printf("furnace by paths, %d bounces: %.5f (closed form %.5f)\n", bounces, meanRed(r),
                    expected);
        CHECK(std::fabs(meanRed(r) - expected) < 1e-3 * expected);
    }
    // Deep paths end by Russian roulette (each going on with probability rho): unbiased, so
    // the mean over the image is the series to within its noise.
    auto deep = render(furnace(rho, ke, 40, 1));
    REQUIRE(deep.errors == 0);
    const double all = ke / (1 - rho) * (1 - std::pow(rho, 41));
    std::printf("furnace by paths, 40 bounces: %.5f (closed form %.5f)\n", meanRed(deep), all);
    CHECK(std::fabs(meanRed(deep) - all) < 1e-3 * all);
}

TEST_CASE("caches and paths agree on a furnace's bounces", "[gi]") {
    // The deeper levels' caches (§4.3.2) against paths: the same three bounces.
    auto cached = render(furnace(0.5f, 0.2f, 3, 0, "", -1));
    auto paths = render(furnace(0.5f, 0.2f, 3, 1));
    REQUIRE(cached.errors == 0);
    REQUIRE(paths.errors == 0);
    CHECK(std::fabs(meanRed(cached) - meanRed(paths)) < 5e-3 * meanRed(paths));
    // Option "icache" "string secondary" ["pathtrace"] picks paths for calls that do not say.
    auto byOption = render(
        furnace(0.5f, 0.2f, 3, 1, "Option \"icache\" \"string secondary\" [\"pathtrace\"]\n"));
    REQUIRE(byOption.errors == 0);
    CHECK(meanRed(byOption) == Approx(meanRed(paths)).epsilon(1e-6));
}

TEST_CASE("a surface whose shader reads no light glows at ray hits", "[gi]") {
    // A plane inside a sphere shaded "constant" with Cs 0.3: its every hemisphere ray hits the
    // sphere, which sends its Ci (0.3) and reflects nothing, so E / pi = 0.3.
    const std::string rib =
        "Option \"searchpath\" \"shader\" [\"" + supportShaders() +
        ":@\"]\n"
        "Format 16 16 1\nProjection \"perspective\" \"fov\" [40]\nTranslate 0 0 3\n"
        "WorldBegin\n"
        "LightSource \"pointlight\" 1 \"from\" [0 0 -1] \"intensity\" [5]\n"
        "AttributeBegin\n  Color [0.3 0.3 0.3]\n  Sides 2\n  Surface \"constant\"\n"
        "  Sphere 20 -20 20 360\nAttributeEnd\n"
        "Color [1 1 1]\nSurface \"indirectonly\" \"samples\" [64] \"maxerror\" [0]\n"
        "Polygon \"P\" [-5 -5 0  5 -5 0  5 5 0  -5 5 0]\nWorldEnd\n";
    auto r = render(rib);
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    std::printf("plane in a constant sphere: %.5f (0.3)\n", meanRed(r));
    CHECK(std::fabs(meanRed(r) - 0.3) < 1e-3);
}

namespace {

// The caustic of a glass sphere (index 1.5) on a floor under a point light, by tracing photons
// through the exact sphere: flux per bin of a histogram over the floor, and the total.
struct CausticHistogram {
    static constexpr int kBins = 150;
    static constexpr float kLo = -1.5f, kSize = 0.02f;
    std::vector<double> flux = std::vector<double>(kBins * kBins, 0.0);
    double total = 0;
    void add(float x, float z, double power) {
        total += power;
        const int i = int(std::floor((x - kLo) / kSize)), j = int(std::floor((z - kLo) / kSize));
        if (i >= 0 && j >= 0 && i < kBins && j < kBins) flux[size_t(j * kBins + i)] += power;
    }
    // The centre of the 3x3 block of bins with the most flux.
    void peak(float& x, float& z) const {
        double best = -1;
        for (int j = 1; j + 1 < kBins; ++j)
            for (int i = 1; i + 1 < kBins; ++i) {
                double s = 0;
                for (int dj = -1; dj <= 1; ++dj)
                    for (int di = -1; di <= 1; ++di) s += flux[size_t((j + dj) * kBins + i + di)];
                if (s > best) {
                    best = s;
                    x = kLo + (float(i) + 0.5f) * kSize;
                    z = kLo + (float(j) + 0.5f) * kSize;
                }
            }
    }
};

CausticHistogram analyticCaustic(const glm::vec3& light, float intensity, const glm::vec3& centre,
                                 float radius, int photons) {
    CausticHistogram h;
    const float kPi = 3.14159265f;
    const glm::vec3 axis = glm::normalize(centre - light);
    const float dist = glm::length(centre - light);
    const float cosMax = std::sqrt(1 - radius * radius / (dist * dist));
    // Only the cone that meets the sphere: its share of a point light's 4 pi I.
    const double each = 4 * kPi * intensity * (1 - cosMax) / 2 / photons;
    glm::vec3 t = std::fabs(axis.x) < 0.9f ? glm::vec3(1, 0, 0) : glm::vec3(0, 1, 0);
    t = glm::normalize(glm::cross(axis, t));
    const glm::vec3 b = glm::cross(axis, t);
    uint32_t state = 12345;
    auto rnd = [&] {
        state = state * 1664525u + 1013904223u;
        return float(state >> 8) / 16777216.0f;
    };
    for (int p = 0; p < photons; ++p) {
        const float c = 1 - rnd() * (1 - cosMax), s = std::sqrt(1 - c * c), phi = 2 * kPi * rnd();
        glm::vec3 o = light, d = s * std::cos(phi) * t + s * std::sin(phi) * b + c * axis;
        bool inside = false, interacted = false;
        for (int k = 0; k < 32; ++k) {
            // The sphere: the near root from outside, the far one from inside.
            const glm::vec3 oc = o - centre;
            const float bq = glm::dot(oc, d), cq = glm::dot(oc, oc) - radius * radius;
            const float disc = bq * bq - cq;
            float tHit = -1;
            if (disc > 0) {
                const float r = std::sqrt(disc);
                tHit = inside ? -bq + r : (-bq - r > 1e-5f ? -bq - r : -1);
            }
            if (tHit <= 1e-5f) break;
            const glm::vec3 P = o + tHit * d, n = glm::normalize(P - centre);
            const glm::vec3 f = inside ? -n : n;  // facing the photon
            const float eta = inside ? 1.5f : 1 / 1.5f, cosi = -glm::dot(d, f);
            const float sin2t = eta * eta * (1 - cosi * cosi);
            interacted = true;
            const glm::vec3 reflected = d + 2 * cosi * f;
            if (sin2t >= 1) {
                d = reflected;
            } else {
                const float cost = std::sqrt(1 - sin2t);
                const float rs = (eta * cosi - cost) / (eta * cosi + cost);
                const float rp = (cosi - eta * cost) / (cosi + eta * cost);
                if (rnd() < 0.5f * (rs * rs + rp * rp)) {
                    d = reflected;
                } else {
                    d = eta * d + (eta * cosi - cost) * f;
                    inside = !inside;
                }
            }
            o = P;
            if (!inside) {
                // Leaving the sphere: the floor (y = 0) if it goes down.
                if (d.y < 0 && interacted) {
                    const float tf = -o.y / d.y;
                    h.add(o.x + tf * d.x, o.z + tf * d.z, each);
                }
                break;
            }
        }
    }
    return h;
}

std::string causticScene(const std::string& map, const std::string& model) {
    return "Format 32 32 1\nProjection \"perspective\" \"fov\" [40]\nTranslate 0 -0.5 4\n"
           "Hider \"photon\" \"int emit\" [500000]\nWorldBegin\n"
           "LightSource \"pointlight\" 1 \"from\" [0.6 1.6 0] \"intensity\" [1]\n"
           "Attribute \"photon\" \"string causticmap\" [\"" +
           map +
           "\"]\n"
           "Polygon \"P\" [-4 0 -4  -4 0 4  4 0 4  4 0 -4]\n"
           "AttributeBegin\nAttribute \"photon\" \"string shadingmodel\" [\"" +
           model +
           "\"]\n"
           "Translate 0 0.6 0\nSphere 0.4 -0.4 0.4 360\nAttributeEnd\nWorldEnd\n";
}

}  // namespace

TEST_CASE("a glass sphere's caustic lands where and as bright as exact tracing says",
          "[gi][photon]") {
    reyes::test::TempDir dir("gi_caustic");
    const std::string map = (dir.path / "caustic.cpm").string();
    auto pass = render(causticScene(map, "glass"));
    INFO(pass.diagnostics);
    REQUIRE(pass.errors == 0);
    icache::PhotonMap photons;
    std::string why;
    REQUIRE(photons.load(map, &why));
    CausticHistogram ours;
    for (size_t i = 0; i < photons.size(); ++i)
        ours.add(photons.photon(i).P.x, photons.photon(i).P.z, photons.photon(i).power.x);
    const CausticHistogram exact =
        analyticCaustic(glm::vec3(0.6f, 1.6f, 0), 1, glm::vec3(0, 0.6f, 0), 0.4f, 400000);
    float ox = 0, oz = 0, ex = 0, ez = 0;
    ours.peak(ox, oz);
    exact.peak(ex, ez);
    // The peak's place along the light's foot -> caustic line, to 5% of its distance.
    const float reach = std::hypot(ex - 0.6f, ez);
    std::printf(
        "caustic: %zu photons, flux %.4f (exact %.4f, %+.1f%%), peak (%.3f, %.3f) (exact "
        "(%.3f, %.3f), %.1f%% of %.3f)\n",
        photons.size(), ours.total, exact.total, 100 * (ours.total / exact.total - 1), ox, oz, ex,
        ez, 100 * std::hypot(ox - ex, oz - ez) / reach, reach);
    CHECK(photons.size() > 5000);
    CHECK(std::fabs(ours.total / exact.total - 1) < 0.05);
    CHECK(std::hypot(ox - ex, oz - ez) < 0.05 * reach);
    // A matte sphere focuses nothing: the caustic map is written, and empty.
    auto matte = render(causticScene(map, "matte"));
    REQUIRE(matte.errors == 0);
    REQUIRE(photons.load(map, &why));
    CHECK(photons.size() == 0);
}

TEST_CASE("a glowing furnace's light through a photon map and final gathering", "[gi][photon]") {
    // The furnace's walls glow (Attribute "irradiance" "color emission"), so they send
    // photons; final gathering reads the global map at its rays' hits, the photons of as many
    // bounces as are left below the hit: after n bounces Ke (1 + ... + rho^n) again.
    reyes::test::TempDir dir("gi_photon_furnace");
    const std::string map = (dir.path / "furnace.gpm").string();
    const std::string attr = "Attribute \"photon\" \"string globalmap\" [\"" + map + "\"]\n";
    auto pass = render("Hider \"photon\" \"int emit\" [400000]\n" +
                       furnace(0.5f, 0.2f, 3, 0, "", -1, attr));
    INFO(pass.diagnostics);
    REQUIRE(pass.errors == 0);
    CHECK(pass.stats->get("photon.global_stored") > 360000);
    // The map shown directly (photonmatte: Cs times the estimate at the camera's points):
    // every bounce of the glow, rho Ke / (1 - rho) = 0.2.
    {
        std::string shown = furnace(0.5f, 0.2f, 3, 0, "", -1, attr);
        const size_t at = shown.find("Surface \"glowmatte\"");
        shown.replace(at, shown.find('\n', at) - at, "Surface \"photonmatte\"");
        auto r = render(shown);
        REQUIRE(r.errors == 0);
        std::printf("furnace's photon map shown directly: %.5f (closed form 0.2)\n", meanRed(r));
        CHECK(std::fabs(meanRed(r) - 0.2) < 0.01 * 0.2);
    }
    // (One bounce: the hits' light would be baked on the lattice, but the map's estimate
    // depends on each ray, so surfaces with a global map are shaded at every hit.)
    for (int bounces : {1, 3, 5}) {
        auto r = render(furnace(0.5f, 0.2f, bounces, 0, "", -1, attr));
        REQUIRE(r.errors == 0);
        double expected = 0;
        for (int k = 0; k <= bounces; ++k) expected += 0.2 * std::pow(0.5, k);
        std::printf(
            "furnace by photons and final gathering, %d bounces: %.5f (closed form %.5f), "
            "%g estimates, %g cached\n",
            bounces, meanRed(r), expected, r.stats->get("photon.estimates"),
            r.stats->get("photon.estimates_cached"));
        CHECK(r.stats->get("photon.estimates") > 0);
        CHECK(std::fabs(meanRed(r) - expected) < 0.01 * expected);
        // Nothing baked (80,640 lattice points took the map's estimate before).
        if (bounces == 1) CHECK(r.stats->get("irradiance.hitlight_baked") == 0);
    }
}

namespace {

// The irradiance tests' open box under its point light, indirect light alone (glowmatte with
// Ke 0, 4 bounces unless `surface`, the call's settings, says): `world` before the walls.
std::string giBox(const std::string& surface, const std::string& world,
                  const std::string& options = "") {
    return "Option \"searchpath\" \"shader\" [\"" + supportShaders() + ":@\"]\n" + options +
           "Format 48 48 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n"
           "Translate 0 0 3\nWorldBegin\n" +
           world +
           "LightSource \"pointlight\" 1 \"from\" [0.3 0.8 -0.2] \"intensity\" [0.6] "
           "\"shadowname\" [\"raytrace\"]\n"
           "Surface \"glowmatte\" " +
           surface + "\n" + reyes::test::boxWalls() + "WorldEnd\n";
}

// Relative RMSE of a against b after 4x4 blocks (red, green and blue alike), and a's mean
// over b's.
void compareBlocks(const reyes::FrameBuffer& a, const reyes::FrameBuffer& b, double& rmse,
                   double& ratio) {
    double sum2 = 0, sa = 0, sb = 0;
    int blocks = 0;
    for (int by = 0; by + 4 <= b.height(); by += 4)
        for (int bx = 0; bx + 4 <= b.width(); bx += 4)
            for (int c = 0; c < 3; ++c) {
                double ma = 0, mb = 0;
                for (int y = by; y < by + 4; ++y)
                    for (int x = bx; x < bx + 4; ++x) {
                        ma += a.pixel(x, y)[c] / 16.0;
                        mb += b.pixel(x, y)[c] / 16.0;
                    }
                sum2 += (ma - mb) * (ma - mb);
                sa += ma;
                sb += mb;
                ++blocks;
            }
    rmse = std::sqrt(sum2 / blocks) / (sb / blocks);
    ratio = sa / sb;
}

}  // namespace

TEST_CASE("four bounces by final gathering, by caches and by paths agree on a box",
          "[gi][photon]") {
    reyes::test::TempDir dir("gi_box");
    const std::string map = (dir.path / "box.gpm").string();
    const std::string attr = "Attribute \"photon\" \"string globalmap\" [\"" + map + "\"]\n";
    auto pass = render(giBox("\"bounces\" [4]", attr, "Hider \"photon\" \"int emit\" [100000]\n"));
    INFO(pass.diagnostics);
    REQUIRE(pass.errors == 0);
    auto gathered = render(giBox("\"samples\" [256] \"maxerror\" [-1] \"bounces\" [4]", attr));
    auto cached =
        render(giBox("\"samples\" [256] \"maxerror\" [-1] \"bounces\" [4] \"pathtrace\" [0]", ""));
    // The reference: every point its own 512 rays, paths below.
    auto paths =
        render(giBox("\"samples\" [512] \"maxerror\" [0] \"bounces\" [4] \"pathtrace\" [1]", ""));
    REQUIRE(gathered.errors == 0);
    REQUIRE(cached.errors == 0);
    REQUIRE(paths.errors == 0);
    double rmse = 0, ratio = 0, rmseCached = 0, ratioCached = 0;
    compareBlocks(gathered.image(), paths.image(), rmse, ratio);
    compareBlocks(cached.image(), paths.image(), rmseCached, ratioCached);
    std::printf(
        "box, 4 bounces: final gathering %.2f%% after 4x4 blocks, mean %+.2f%%; recursive "
        "caches %.2f%%, %+.2f%% (against paths, 512 rays a point)\n",
        100 * rmse, 100 * (ratio - 1), 100 * rmseCached, 100 * (ratioCached - 1));
    CHECK(gathered.stats->get("photon.estimates_cached") > gathered.stats->get("photon.estimates"));
    CHECK(std::fabs(ratio - 1) < 0.03);
    CHECK(rmse < 0.08);
    CHECK(std::fabs(ratioCached - 1) < 0.03);
    // The same maps and images whatever the threads: photons gathered in chunk order, cached
    // estimates seen by bucket tags.
    std::string bytes2;
    {
        std::ifstream in(map, std::ios::binary);
        bytes2.assign(std::istreambuf_iterator<char>(in), {});
    }
    auto passOne =
        render(giBox("\"bounces\" [4]", attr, "Hider \"photon\" \"int emit\" [100000]\n"), 1);
    REQUIRE(passOne.errors == 0);
    std::string bytes1;
    {
        std::ifstream in(map, std::ios::binary);
        bytes1.assign(std::istreambuf_iterator<char>(in), {});
    }
    CHECK(bytes1 == bytes2);
    auto gatheredOne =
        render(giBox("\"samples\" [256] \"maxerror\" [-1] \"bounces\" [4]", attr), 1);
    CHECK(reyes::test::differingValues(gathered.image(), gatheredOne.image()) == 0);
    // One bounce is far from four here: the test tells bounces apart.
    auto one = render(giBox("\"samples\" [256] \"maxerror\" [-1] \"bounces\" [1]", attr));
    double rmseOne = 0, ratioOne = 0;
    compareBlocks(one.image(), paths.image(), rmseOne, ratioOne);
    CHECK(ratioOne < 0.9);
}

TEST_CASE("photons of every kind of light land as bright as its light shader says",
          "[gi][photon]") {
    // A floor under one light, seen from above: photonmatte (its global map shown directly:
    // photons straight from the light, none come back) against matte with Kd 1, which is
    // diffuse(): the flux each light emits is in the light shaders' units.
    reyes::test::TempDir dir("gi_lights");
    const std::string map = (dir.path / "floor.gpm").string();
    const std::vector<std::pair<std::string, std::string>> lights = {
        {"point", "LightSource \"pointlight\" 1 \"from\" [0.3 1 0.2] \"intensity\" [0.5]\n"},
        {"spot",
         "LightSource \"spotlight\" 1 \"from\" [0 1.5 0] \"to\" [0.2 0 0] \"intensity\" [2] "
         "\"coneangle\" [0.5] \"conedeltaangle\" [0.1]\n"},
        {"distant",
         "LightSource \"distantlight\" 1 \"from\" [0 1 0] \"to\" [0.3 0 0.2] \"intensity\" "
         "[0.7]\n"},
        {"area",
         "AttributeBegin\nAttribute \"visibility\" \"int camera\" [0]\n"
         // (photons the floor sends back up stop at its shape: direct light alone)
         "Attribute \"photon\" \"string shadingmodel\" [\"absorbing\"]\n"
         "AreaLightSource \"arealight\" 1 \"intensity\" [1.5]\n"
         "Polygon \"P\" [-0.3 1 -0.3  0.3 1 -0.3  0.3 1 0.3  -0.3 1 0.3]\nAttributeEnd\n"
         "Illuminate 1 1\n"},  // (the light list is an attribute: on again for the floor)
    };
    for (const auto& [kind, light] : lights) {
        auto scene = [&, light = light](const std::string& surface, const std::string& hider) {
            return "Option \"searchpath\" \"shader\" [\"@\"]\n" + hider +
                   "Format 48 48 1\nPixelSamples 2 2\nScreenWindow -1 1 -1 1\n"
                   "Projection \"orthographic\"\nRotate -90 1 0 0\nTranslate 0 -3 0\nWorldBegin\n" +
                   light + "Attribute \"photon\" \"string globalmap\" [\"" + map + "\"]\n" +
                   surface +
                   "\nColor [1 1 1]\nPolygon \"P\" [-1.5 0 -1.5  -1.5 0 1.5  1.5 0 1.5  1.5 0 "
                   "-1.5]\nWorldEnd\n";
        };
        auto pass = render(scene("Surface \"matte\"", "Hider \"photon\" \"int emit\" [300000]\n"));
        INFO(kind << "\n" << pass.diagnostics);
        REQUIRE(pass.errors == 0);
        auto shown = render(scene("Surface \"photonmatte\" \"estimator\" [200]", ""));
        auto lit = render(scene("Surface \"matte\" \"Ka\" [0] \"Kd\" [1]", ""));
        REQUIRE(shown.errors == 0);
        REQUIRE(lit.errors == 0);
        const double ratio = shown.sum(0) / lit.sum(0);
        std::printf("%s light: photons %.4f, diffuse() %.4f (%+.1f%%)\n", kind.c_str(),
                    shown.sum(0) / (48 * 48), lit.sum(0) / (48 * 48), 100 * (ratio - 1));
        CHECK(lit.sum(0) > 0);
        CHECK(std::fabs(ratio - 1) < 0.03);
    }
}

TEST_CASE("Option \"photon\" \"emit\" makes the frame's maps in memory", "[gi][photon]") {
    // 3Delight's automatic photon maps: the frame traces its photons first and keeps the maps
    // under the names its surfaces give them; no file is written, and the image is the one a
    // photon pass's files give. (Also Pixie's undeclared Hider "photon" "emit".)
    reyes::test::TempDir dir("gi_automatic");
    const std::string map = (dir.path / "auto.gpm").string();
    auto scene = [&](const std::string& options) {
        return "Option \"searchpath\" \"shader\" [\"@\"]\n" + options +
               "Format 24 24 1\nPixelSamples 2 2\nScreenWindow -1 1 -1 1\nProjection "
               "\"orthographic\"\n"
               "Rotate -90 1 0 0\nTranslate 0 -3 0\nWorldBegin\n"
               "LightSource \"pointlight\" 1 \"from\" [0.3 1 0.2] \"intensity\" [0.5]\n"
               "Attribute \"photon\" \"globalmap\" [\"" +
               map +
               "\"]\nSurface \"photonmatte\"\n"
               "Polygon \"P\" [-1.5 0 -1.5  -1.5 0 1.5  1.5 0 1.5  1.5 0 -1.5]\nWorldEnd\n";
    };
    auto automatic = render(scene("Option \"photon\" \"integer emit\" [20000]\n"));
    INFO(automatic.diagnostics);
    REQUIRE(automatic.errors == 0);
    CHECK(automatic.diagnostics.find("not supported") == std::string::npos);
    CHECK_FALSE(std::filesystem::exists(map));
    CHECK(automatic.stats->get("photon.emitted") == 20000);
    auto pass = render(scene("Hider \"photon\" \"emit\" [20000]\n"));
    REQUIRE(pass.errors == 0);
    CHECK(pass.stats->get("photon.emitted") == 20000);
    REQUIRE(std::filesystem::exists(map));
    auto fromFile = render(scene(""));
    REQUIRE(fromFile.errors == 0);
    CHECK(automatic.sum(0) > 0);
    CHECK(reyes::test::differingValues(automatic.image(), fromFile.image()) == 0);
    // Option "photon" "maxdiffusedepth" [0]: photons stop at their first diffuse landing.
    const std::string ceiling = "Attribute \"photon\" \"globalmap\" [\"" + map +
                                "\"]\n"
                                "Polygon \"P\" [-1.5 2 -1.5  1.5 2 -1.5  1.5 2 1.5  -1.5 2 1.5]\n";
    for (int limit : {0, 32}) {
        std::string rib =
            scene("Hider \"photon\" \"emit\" [20000]\nOption \"photon\" \"maxdiffusedepth\" [" +
                  std::to_string(limit) + "]\n");
        rib.insert(rib.find("WorldEnd"), ceiling);
        REQUIRE(render(rib).errors == 0);
        icache::PhotonMap photons;
        REQUIRE(photons.load(map));
        size_t bounced = 0;
        for (size_t i = 0; i < photons.size(); ++i) bounced += photons.photon(i).bounces > 0;
        CHECK((limit == 0 ? bounced == 0 : bounced > 1000));
    }
}
