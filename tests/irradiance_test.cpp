// The irradiance cache inside REYES renders: against brute-force hemisphere sampling at every
// point, and independent of the number of threads.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "icache/cache.h"
#include "tests/support/image_metrics.h"
#include "tests/support/render.h"

using namespace reyes;
using reyes::test::render;
using reyes::test::TempDir;
using reyes::test::boxScene;

namespace {

// The box scene with `before` inserted ahead of its Surface line, and that line replaced by
// `surface` when given.
std::string boxSceneWith(const std::string& folder, const std::string& before,
                         const std::string& surface = "") {
    std::string s = boxScene(folder, 128, -1, 48);
    size_t at = s.find("Surface \"indirectonly\"");
    if (!surface.empty()) s.replace(at, s.find('\n', at) - at, surface);
    s.insert(at, before);
    return s;
}

std::string writeShader(const TempDir& dir) {
    return reyes::test::shaderPath(dir);
}

// A scene rendered in two passes and as the frame alone (no prepass).
struct TwoWays {
    reyes::test::Rendered twoPass, frameOnly;
};
TwoWays withAndWithoutPrepass(const std::string& scene) {
    TwoWays r{render(scene), render("Option \"icache\" \"int prepass\" [0]\n" + scene)};
    INFO(r.twoPass.diagnostics << r.frameOnly.diagnostics);
    REQUIRE(r.twoPass.errors == 0);
    REQUIRE(r.frameOnly.errors == 0);
    return r;
}

}  // namespace

TEST_CASE("cached indirect light matches brute force", "[irradiance]") {
    TempDir dir("irradiance");
    const std::string folder = writeShader(dir);
    auto brute = render(boxScene(folder, 1024, 0, 96));
    auto cached = render(boxScene(folder, 1024, -1, 96));
    INFO(brute.diagnostics << cached.diagnostics);
    REQUIRE(brute.errors == 0);
    REQUIRE(cached.errors == 0);
    const FrameBuffer &a = brute.image(), &b = cached.image();
    double sum2 = 0, sum = 0;
    int n = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x)
            for (int c = 0; c < 3; ++c) {
                double d = b.pixel(x, y)[c] - a.pixel(x, y)[c];
                sum2 += d * d;
                sum += a.pixel(x, y)[c];
                ++n;
            }
    double rms = std::sqrt(sum2 / n), mean = sum / n;
    const double records = cached.stats->get("irradiance.records");
    const double points = cached.stats->get("irradiance.interpolated") + records;
    std::printf("irradiance cache vs brute force: RMS %.4f of a mean %.4f (%.1f%%), %g records "
                "for %g shading points\n",
                rms, mean, 100 * rms / mean, records, points);
    CHECK(mean > 0.02);
    CHECK(rms < 0.05 * mean);
    CHECK(records < 0.25 * points);
    // Two passes: the prepass made nearly all of them, the frame read them smoothed.
    CHECK(cached.stats->get("irradiance.prepass_records") > 0.95 * records);
    // Where making records went: the rays and their hits' light are parts of the whole, and
    // brute force made none.
    const double total = cached.stats->get("time.irradiance_records_thread_s"),
                 rays = cached.stats->get("time.irradiance_record_rays_thread_s"),
                 hits = cached.stats->get("time.irradiance_record_hitlight_thread_s");
    std::printf("making records: %.3f thread-s, rays %.3f, light at hits %.3f\n", total, rays, hits);
    CHECK(rays > 0);
    CHECK(hits > 0);
    CHECK(rays + hits <= total);
    CHECK(brute.stats->get("time.irradiance_records_thread_s") == 0);
}

TEST_CASE("cached indirect light does not depend on the number of threads", "[irradiance][threads]") {
    TempDir dir("irradiance_threads");
    const std::string folder = writeShader(dir);
    const std::string rib = boxScene(folder, 256, -1, 40);
    auto one = render(rib, 1), two = render(rib, 2);
    REQUIRE(one.errors == 0);
    const size_t differ = reyes::test::differingValues(one.image(), two.image());
    CHECK(differ == 0);
    CHECK(one.stats->get("irradiance.records") == two.stats->get("irradiance.records"));
}

TEST_CASE(
    "no records on a sphere's far side where its front hides it; a dome round the camera keeps its "
    "own",
    "[irradiance]") {
    // REYES shades a grid beyond the silhouette; the visibility pass's 3 x 3 pixels there see
    // the wall behind, so the far side's points passed for visible. Their normals, turned to
    // the camera, put their hemispheres inside the sphere: records of nothing, most of the
    // sphere's (64% of them at 512x512), whose tiny R shrank the visible side's by clamping.
    TempDir dir("irradiance_farside");
    const std::string folder = writeShader(dir);
    const std::string file = (dir.path / "scene.icache").string();
    auto records = [&](const std::string& rib) {
        auto r = render("Option \"icache\" \"string file\" [\"" + file +
                        "\"] \"string mode\" [\"w\"]\n" + rib);
        INFO(r.diagnostics);
        REQUIRE(r.errors == 0);
        auto cache = std::make_unique<icache::Cache>(icache::Settings());
        REQUIRE(cache->load(file));
        return cache;
    };
    {
        const auto cache = records(boxScene(folder, 64, -1, 128));
        const icache::Vec3 centre(-0.3f, -0.6f, 0.2f),
            eye(0, 0, -3);  // boxWalls(), Translate 0 0 3
        size_t onSphere = 0, farSide = 0;
        for (uint32_t k = 0; k < cache->size(); ++k) {
            const icache::Record& r = cache->record(k);
            const float d = glm::length(r.P - centre);
            if (std::fabs(d - 0.4f) > 0.02f) continue;
            ++onSphere;
            // Beyond the few degrees next to the silhouette where the coarse sphere cannot tell.
            if (glm::dot((r.P - centre) / d, glm::normalize(r.P - eye)) > 0.15f) ++farSide;
        }
        INFO(farSide << " of the sphere's " << onSphere << " records on its far side");
        CHECK(onSphere > 50);
        CHECK(farSide < 0.03 * double(onSphere));
    }
    // Seen from inside, a dome turns its back to the camera everywhere (Ng . I > 0): it is its
    // own front that must not hide it. Its records do not depend on which way it is oriented.
    auto dome = [&](bool reversed) {
        return "Option \"searchpath\" \"shader\" [\"" + folder +
               ":@\"]\nOption \"icache\" \"float maxpixels\" [4]\nFormat 48 48 1\nPixelSamples 2 "
               "2\nProjection \"perspective\" \"fov\" [60]\n"
               "Translate 0 0 3\nWorldBegin\nLightSource \"pointlight\" 1 \"from\" [0 0.5 0] "
               "\"intensity\" [2]\n"
               "Surface \"indirectonly\" \"samples\" [64]\n"
               "Polygon \"P\" [-2 -1 2  2 -1 2  2 -1 -2  -2 -1 -2]\n"
               "AttributeBegin\n" +
               std::string(reversed ? "  ReverseOrientation\n" : "") +
               "  Rotate 90 1 0 0\n  Sphere 6 -6 6 360\nAttributeEnd\nWorldEnd\n";
    };
    auto onDome = [](const icache::Cache& cache) {
        size_t n = 0;
        for (uint32_t k = 0; k < cache.size(); ++k) n += glm::length(cache.record(k).P) > 5.9f;
        return n;
    };
    const size_t outward = onDome(*records(dome(false))), inward = onDome(*records(dome(true)));
    INFO("dome records: " << outward << " with its normals outward, " << inward << " inward");
    CHECK(inward > 100);
    CHECK(double(outward) > 0.9 * double(inward));
}

TEST_CASE("cache files carry the records to the next render", "[irradiance][file]") {
    TempDir dir("irradiance_file");
    const std::string folder = writeShader(dir);
    const std::string file = (dir.path / "box.icache").string();
    auto scene = [&](const char* mode) {
        return "Option \"icache\" \"string file\" [\"" + file + "\"] \"string mode\" [\"" + mode +
               "\"]\n" + boxScene(folder, 256, -1, 40);
    };
    auto first = render(scene("w"));
    REQUIRE(first.errors == 0);
    const double made = first.stats->get("irradiance.records_made");
    REQUIRE(made > 50);
    // Read back: the same view, nothing left to compute.
    auto second = render(scene("r"));
    INFO(second.diagnostics);
    REQUIRE(second.errors == 0);
    CHECK(second.stats->get("irradiance.loaded_records") == made);
    // A few: where neighbour clamping shrank a record after the first render had read it
    // (28 of 799 records), and the two grids sharing a border vertex query it a quarter of a
    // micropolygon inside each.
    CHECK(second.stats->get("irradiance.records_made") < 0.04 * made);
    const double diff = reyes::test::absoluteDifference(second.image(), first.image());
    const double sum = first.sum(0);
    CHECK(diff < 0.02 * sum);
    // A damaged file is reported and ignored: the render computes the cache again.
    {
        std::fstream f(file, std::ios::binary | std::ios::in | std::ios::out);
        f.seekp(200);
        f.write("garbage!", 8);
    }
    auto third = render(scene("r"));
    CHECK(third.errors == 0);
    CHECK(third.diagnostics.find("checksum") != std::string::npos);
    CHECK(third.stats->get("irradiance.records_made") == made);
}

TEST_CASE("a cache file written for another scene is refused; the same scene seen anew reads it",
          "[irradiance][file]") {
    TempDir dir("irradiance_other_scene");
    const std::string folder = writeShader(dir);
    const std::string file = (dir.path / "shot.icache").string();
    auto withFile = [&](const char* mode, const std::string& scene) {
        return "Option \"icache\" \"string file\" [\"" + file + "\"] \"string mode\" [\"" + mode + "\"]\n" +
               scene;
    };
    const std::string box = boxScene(folder, 256, -1, 40);
    auto first = render(withFile("w", box));
    REQUIRE(first.errors == 0);
    const double made = first.stats->get("irradiance.records_made");
    REQUIRE(made > 50);
    // The box with one piece of its RIB text replaced.
    auto edited = [&](const std::string& from, const std::string& to) {
        std::string s = box;
        const size_t at = s.find(from);
        REQUIRE(at != std::string::npos);
        return s.replace(at, from.size(), to);
    };
    // Another world: the sphere moved inside the world block. Its records would give the
    // sphere's old shadow to the floor: refused, made anew.
    auto second = render(withFile("r", edited("Translate -0.3 -0.6 0.2", "Translate 0.3 0.2 0.2")));
    INFO(second.diagnostics);
    CHECK(second.errors == 0);
    CHECK(second.diagnostics.find("different scene") != std::string::npos);
    CHECK(second.stats->get("irradiance.loaded_records") == 0);
    CHECK(second.stats->get("irradiance.records_made") > 0.8 * made);
    // The same world seen from elsewhere (the camera moved, outside the world block): read.
    auto third = render(withFile("r", edited("Translate 0 0 3", "Translate 0.1 0 3")));
    INFO(third.diagnostics);
    CHECK(third.errors == 0);
    CHECK(third.diagnostics.find("different scene") == std::string::npos);
    CHECK(third.stats->get("irradiance.loaded_records") == made);
}

TEST_CASE("cached occlusion matches every point's own", "[irradiance][occlusion]") {
    // The floor of the box scene's kind under a sphere, ambient occlusion only.
    auto scene = [](float maxerror) {
        char buf[1024];
        std::snprintf(buf, sizeof buf,
                      "Format 64 64 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n"
                      "Translate 0 0 3\nRotate -30 1 0 0\nWorldBegin\n"
                      "LightSource \"ambientlight\" 1 \"intensity\" [1]\n"
                      "Surface \"occlusionmatte\" \"Kd\" [0] \"samples\" [512] \"maxerror\" [%g]\n"
                      "Polygon \"P\" [-2 -0.5 2  2 -0.5 2  2 -0.5 -2  -2 -0.5 -2]\n"
                      "Sphere 0.5 -0.5 0.5 360\nWorldEnd\n",
                      maxerror);
        return std::string(buf);
    };
    auto brute = render(scene(0)), cached = render(scene(-1));
    REQUIRE(brute.errors == 0);
    REQUIRE(cached.errors == 0);
    double sum2 = 0, sum = 0;
    int n = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            double a = brute.channel(0, x, y, 0), b = cached.channel(0, x, y, 0);
            sum2 += (a - b) * (a - b);
            sum += a;
            ++n;
        }
    double rms = std::sqrt(sum2 / n), mean = sum / n;
    const double records = cached.stats->get("occlusion.records");
    std::printf("occlusion cache vs every point: RMS %.4f of a mean %.4f (%.1f%%), %g records\n",
                rms, mean, 100 * rms / mean, records);
    CHECK(mean > 0.2);
    CHECK(rms < 0.03 * mean);
    CHECK(records > 10);
    CHECK(records < 2000);
}

TEST_CASE("the prepass's shaders see no lights: its direct light would be thrown away", "[irradiance][occlusion]") {
    // Occlusion records cast no shadow rays, so every shadow ray is a shaded point's
    // diffuse(): the two-pass render casts no more of them than the frame alone (which
    // shades at least the grids the two-pass frame does), where lit prepass shaders doubled
    // them. The image is the same but for the records.
    const std::string scene =
        "Format 48 48 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n"
        "Translate 0 0 3\nRotate -30 1 0 0\nWorldBegin\n"
        "LightSource \"pointlight\" 1 \"from\" [0.5 2 -0.5] \"intensity\" [3] \"shadowname\" [\"raytrace\"]\n"
        "Surface \"occlusionmatte\" \"Ka\" [0] \"samples\" [64]\n"
        "Polygon \"P\" [-2 -0.5 2  2 -0.5 2  2 -0.5 -2  -2 -0.5 -2]\n"
        "Sphere 0.5 -0.5 0.5 360\nWorldEnd\n";
    const TwoWays r = withAndWithoutPrepass(scene);
    const double withPrepass = r.twoPass.stats->get("trace.shadow_rays"),
                 frameOnly = r.frameOnly.stats->get("trace.shadow_rays");
    std::printf("shadow rays: two-pass %g, frame alone %g\n", withPrepass, frameOnly);
    CHECK(frameOnly > 1000);
    CHECK(withPrepass <= frameOnly);
    CHECK(r.twoPass.sum(0) == Approx(r.frameOnly.sum(0)).epsilon(0.01));
}

TEST_CASE("brute force traces each point's hemisphere once: not again in the prepass",
          "[irradiance][occlusion]") {
    // "maxerror" 0 makes no records, so the prepass has nothing to fill; it traced every
    // point's hemisphere anyway (twice the rays of the frame alone) for an image it throws
    // away. Now the two-pass render casts as many rays as the frame alone, and gives the
    // same image to the bit (hemisphere seeds come from the point).
    TempDir dir("irradiance_brute_once");
    const std::string folder = writeShader(dir);
    const std::string indirect = "Surface \"indirectonly\" \"samples\" [32] \"maxerror\" [0]\n";
    const std::string occlusion = "Surface \"occlusionmatte\" \"samples\" [32] \"maxerror\" [0]\n";
    for (const std::string& surface : {indirect, occlusion}) {
        const std::string scene =
            "Option \"searchpath\" \"shader\" [\"" + folder + ":@\"]\n"
            "Format 32 32 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n"
            "Translate 0 0 3\nRotate -30 1 0 0\nWorldBegin\n"
            "LightSource \"ambientlight\" 1 \"intensity\" [1]\n" + surface +
            "Polygon \"P\" [-2 -0.5 2  2 -0.5 2  2 -0.5 -2  -2 -0.5 -2]\n"
            "Sphere 0.5 -0.5 0.5 360\nWorldEnd\n";
        INFO(surface);
        const TwoWays r = withAndWithoutPrepass(scene);
        const double withPrepass = r.twoPass.stats->get("trace.occlusion_rays"),
                     frameOnly = r.frameOnly.stats->get("trace.occlusion_rays");
        std::printf("hemisphere rays, brute force: two-pass %g, frame alone %g\n", withPrepass, frameOnly);
        CHECK(frameOnly > 10000);
        CHECK(withPrepass == frameOnly);
        CHECK(reyes::test::differingValues(r.twoPass.image(), r.frameOnly.image()) == 0);
    }
}

TEST_CASE("bump-mapped normals extrapolate from the surface's records (§3.2.2)", "[irradiance]") {
    // The box, its walls bumped hard: records are made and found with the geometric normal,
    // so the bumps cost no more records than the flat walls.
    TempDir dir("irradiance_bump");
    dir.write("bumpyindirect.sl",
              "surface bumpyindirect(float amount = 0) {\n"
              "    normal Nf = faceforward(normalize(N), I);\n"
              "    vector b = vector(sin(60 * s), cos(53 * t), sin(47 * (s + t)));\n"
              "    normal Nb = normalize(Nf + amount * (b - (b . Nf) * Nf));\n"
              "    Oi = 1;\n"
              "    Ci = Cs * indirectdiffuse(P, Nb, 128);\n"
              "}\n");
    auto scene = [&](float amount) {
        return boxSceneWith(dir.path.string(), "",
                            "Surface \"bumpyindirect\" \"amount\" [" + std::to_string(amount) + "]");
    };
    auto flat = render(scene(0)), bumpy = render(scene(0.6f));
    INFO(bumpy.diagnostics);
    REQUIRE(bumpy.errors == 0);
    const double a = flat.stats->get("irradiance.records"), b = bumpy.stats->get("irradiance.records");
    std::printf("bump mapping: %g records flat, %g bumped\n", a, b);
    CHECK(b < 1.2 * a);
    // And the bumps show: the images differ.
    const double diff = reyes::test::absoluteDifference(flat.image(), bumpy.image());
    CHECK(diff > 0.5);
}

TEST_CASE("irradiancecache(\"query\") reads what indirectdiffuse put in the cache", "[irradiance]") {
    TempDir dir("irradiance_query");
    dir.write("querytest.sl",
              "surface querytest() {\n"
              "    normal Nf = faceforward(normalize(N), I);\n"
              "    color ind = indirectdiffuse(P, Nf, 64);\n"
              "    color E = 0;\n"
              "    vector d = 0;\n"
              "    float ok = irradiancecache(\"query\", P, Nf, E, d);\n"
              "    Oi = 1;\n"
              "    Ci = color(ok, comp(E, 0) / PI, d . Nf);\n"
              "}\n");
    auto r = render("Option \"searchpath\" \"shader\" [\"" + dir.path.string() + ":@\"]\n"
                    "Option \"icache\" \"color background\" [0.3 0.3 0.3]\n"
                    "Format 16 16 1\nProjection \"perspective\" \"fov\" [40]\nTranslate 0 0 3\n"
                    "WorldBegin\nSurface \"querytest\"\n"
                    "Polygon \"P\" [-5 -5 0  5 -5 0  5 5 0  -5 5 0]\nWorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    for (int y = 0; y < 16; y += 5)
        for (int x = 0; x < 16; x += 5) {
            CHECK(r.channel(0, x, y, 0) == Approx(1.0f));              // answered
            CHECK(r.channel(0, x, y, 1) == Approx(0.3f).epsilon(1e-4)); // E = pi 0.3
            CHECK(r.channel(0, x, y, 2) == Approx(1.0f).epsilon(0.01));  // a uniform sky: along N
        }
}

TEST_CASE("more bounces add light, through a cache per level (§4.3.2)", "[irradiance][bounces]") {
    TempDir dir("irradiance_bounces");
    const std::string folder = writeShader(dir);
    auto scene = [&](int bounces) {
        return "Option \"icache\" \"int bounces\" [" + std::to_string(bounces) + "]\n" +
               boxScene(folder, 128, -1, 32);
    };
    auto one = render(scene(1)), two = render(scene(2)), twoAgain = render(scene(2), 1);
    INFO(two.diagnostics);
    REQUIRE(two.errors == 0);
    double a = one.sum(0) + one.sum(1) + one.sum(2), b = two.sum(0) + two.sum(1) + two.sum(2);
    std::printf("bounces: indirect light x %.3f with a second bounce\n", b / a);
    // The walls reflect 0.1-0.8 of what reaches them: a second bounce adds a good part more.
    CHECK(b > 1.15 * a);
    CHECK(b < 2.0 * a);
    // Still independent of the threads.
    const size_t differ = reyes::test::differingValues(two.image(), twoAgain.image());
    CHECK(differ == 0);
}

TEST_CASE("a second bounce sees surfaces the camera does not, in the prepass too", "[irradiance][bounces]") {
    // The camera looks at the floor of a closed box from close by: most of what the floor's
    // rays hit (the walls around, the ceiling) is out of view. The two-pass render's records
    // come from its prepass, whose camera-visibility test once reached the second bounce's
    // points too and left them dark there: the second bounce added nothing (x 1.000, against
    // x 1.95). It must match the single pass (every record made in the frame, no visibility
    // test).
    TempDir dir("irradiance_bounces_hidden");
    const std::string folder = writeShader(dir);
    auto scene = [&](int bounces, bool prepass) {
        return "Option \"icache\" \"int bounces\" [" + std::to_string(bounces) + "] \"float prepass\" [" +
               (prepass ? "1" : "0") + "]\n"
               "Option \"searchpath\" \"shader\" [\"" + folder + ":@\"]\n"
               "Format 32 32 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [30]\n"
               "Rotate 90 1 0 0\nTranslate 0 0.5 0\nWorldBegin\n"
               "LightSource \"pointlight\" 1 \"from\" [0 0.6 0] \"intensity\" [0.5] \"shadowname\" [\"raytrace\"]\n"
               "Surface \"indirectonly\" \"samples\" [128]\nColor [0.8 0.8 0.8]\n"
               "Polygon \"P\" [-1 -1 1  1 -1 1  1 -1 -1  -1 -1 -1]\n"   // floor, in view
               "Polygon \"P\" [-1 1 -1  1 1 -1  1 1 1  -1 1 1]\n"       // ceiling, behind the camera
               "Polygon \"P\" [-1 -1 1  -1 1 1  1 1 1  1 -1 1]\n"
               "Polygon \"P\" [-1 -1 -1  1 -1 -1  1 1 -1  -1 1 -1]\n"
               "Polygon \"P\" [-1 -1 -1  -1 1 -1  -1 1 1  -1 -1 1]\n"
               "Polygon \"P\" [1 -1 1  1 1 1  1 1 -1  1 -1 -1]\nWorldEnd\n";
    };
    auto one = render(scene(1, true)), twoPass = render(scene(2, true)), onePass = render(scene(2, false));
    INFO(twoPass.diagnostics);
    REQUIRE(twoPass.errors == 0);
    const double a = one.sum(0), b = twoPass.sum(0), c = onePass.sum(0);
    REQUIRE(a > 0);
    std::printf("second bounce out of view: x %.3f two-pass, x %.3f single pass\n", b / a, c / a);
    CHECK(c > 1.3 * a);
    CHECK((b - a) == Approx(c - a).epsilon(0.1));
}

TEST_CASE("displaced surfaces keep their records on the undisplaced one (§3.2.3)", "[irradiance]") {
    TempDir dir("irradiance_displace");
    dir.write("ripples.sl",
              "displacement ripples(float amp = 0) {\n"
              "    P += amp * sin(50 * s) * sin(43 * t) * normalize(N);\n"
              "    N = calculatenormal(P);\n"
              "}\n");
    auto scene = [&](float amp) {
        return boxSceneWith(writeShader(dir),
                            "Attribute \"displacementbound\" \"sphere\" [0.05]\n"
                            "Displacement \"ripples\" \"amp\" [" +
                                std::to_string(amp) + "]\n");
    };
    auto flat = render(scene(0)), rippled = render(scene(0.03f));
    INFO(rippled.diagnostics);
    REQUIRE(rippled.errors == 0);
    const double a = flat.stats->get("irradiance.records"), b = rippled.stats->get("irradiance.records");
    std::printf("displacement: %g records flat, %g displaced\n", a, b);
    CHECK(b < 1.3 * a);
    const double diff = reyes::test::absoluteDifference(flat.image(), rippled.image());
    CHECK(diff > 0.2);  // the ripples show (rays leave the displaced surface, bumps extrapolated)
}

TEST_CASE("Option \"icache\" \"string distance\": the minimum ray length packs records closer",
          "[irradiance][options]") {
    // R_i by eq. 2.14 (the shortest ray, near-tangent ones left out) is never more than the
    // harmonic mean (eq. 2.13): smaller validity radii, more records, the same light.
    TempDir dir("irradiance_distance");
    const std::string folder = writeShader(dir);
    const std::string scene = boxSceneWith(folder, "");
    auto harmonic = render("Option \"icache\" \"string distance\" [\"harmonic\"]\n" + scene);
    auto minimum = render("Option \"icache\" \"string distance\" [\"minimum\"]\n" + scene);
    auto plain = render(scene);
    INFO(minimum.diagnostics);
    REQUIRE(minimum.errors == 0);
    const double h = harmonic.stats->get("irradiance.records"), m = minimum.stats->get("irradiance.records");
    CHECK(plain.stats->get("irradiance.records") == h);  // the default
    CHECK(m > 1.05 * h);
    CHECK(minimum.sum(0) == Approx(harmonic.sum(0)).epsilon(0.05));
}

namespace {

// A lat-long environment map (2:1) whose columns s in [0.25, 0.75] (the directions towards -z,
// at the middle of environment()'s layout) are `front` and the rest `back`.
void writeFrontBackMap(const std::string& path, const float front[3], const float back[3]) {
    const int w = 64, h = 32;
    Imf::Header header(w, h);
    for (const char* c : {"R", "G", "B"}) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
    std::vector<float> px[3];
    for (int c = 0; c < 3; ++c) px[c].resize(size_t(w * h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float s = (float(x) + 0.5f) / float(w);
            for (int c = 0; c < 3; ++c) px[c][size_t(y * w + x)] = s > 0.25f && s < 0.75f ? front[c] : back[c];
        }
    Imf::FrameBuffer fb;
    const char* names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c)
        fb.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(px[c].data()), sizeof(float),
                                       sizeof(float) * size_t(w)));
    Imf::OutputFile out(path.c_str(), header);
    out.setFrameBuffer(fb);
    out.writePixels(h);
}

}  // namespace

TEST_CASE("indirectdiffuse's own \"environmentmap\", \"environmentspace\" and \"environmentcolor\"",
          "[irradiance][options]") {
    // A lone plane facing the camera (-z): every ray escapes towards -z, where the map is
    // `front`; in a space turned half round about y it looks at `back`. E / pi is what the
    // rays bring, through the cache and without it.
    TempDir dir("irradiance_environment");
    const float front[3] = {0.6f, 0.3f, 0.1f}, back[3] = {0.05f, 0.2f, 0.9f};
    writeFrontBackMap((dir.path / "sky.exr").string(), front, back);
    dir.write("sky.sl",
              "surface sky(string map = \"\"; string space = \"world\"; color bg = 0;\n"
              "            float maxerror = -1) {\n"
              "    normal Nf = faceforward(normalize(N), I);\n"
              "    Oi = 1;\n"
              "    if (map != \"\")\n"
              "        Ci = indirectdiffuse(P, Nf, 256, \"maxerror\", maxerror, \"environmentmap\", map,\n"
              "                             \"environmentspace\", space);\n"
              "    else\n"
              "        Ci = indirectdiffuse(P, Nf, 64, \"maxerror\", maxerror, \"environmentcolor\", bg);\n"
              "}\n");
    const std::string map = (dir.path / "sky.tex").string();
    auto scene = [&](const std::string& params) {
        return render("Option \"searchpath\" \"shader\" [\"" + dir.path.string() + ":@\"]\n"
                      "MakeLatLongEnvironment \"" + (dir.path / "sky.exr").string() + "\" \"" + map +
                      "\" \"box\" 1 1\n"
                      "Format 16 16 1\nProjection \"perspective\" \"fov\" [40]\nTranslate 0 0 3\n"
                      "WorldBegin\nAttributeBegin\n  Rotate 180 0 1 0\n  CoordinateSystem \"turned\"\n"
                      "AttributeEnd\nSurface \"sky\" " + params +
                      "\nPolygon \"P\" [-5 -5 0  5 -5 0  5 5 0  -5 5 0]\nWorldEnd\n");
    };
    for (const char* maxerror : {"-1", "0"}) {
        const std::string me = std::string(" \"maxerror\" [") + maxerror + "]";
        auto world = scene("\"map\" [\"" + map + "\"]" + me),
             turned = scene("\"map\" [\"" + map + "\"] \"space\" [\"turned\"]" + me),
             colour = scene("\"bg\" [0.4 0.5 0.6]" + me);
        INFO(world.diagnostics << turned.diagnostics);
        REQUIRE(world.errors == 0);
        REQUIRE(turned.errors == 0);
        for (int c = 0; c < 3; ++c) {
            // (The horizon's few rays blend the two halves a little.)
            CHECK(world.channel(0, 8, 8, c) == Approx(front[c]).epsilon(0.03));
            CHECK(turned.channel(0, 8, 8, c) == Approx(back[c]).epsilon(0.03));
            CHECK(colour.channel(0, 8, 8, c) == Approx(0.4f + 0.1f * float(c)).epsilon(1e-4));
        }
    }
}

TEST_CASE("indirectdiffuse's own \"maxerror\", \"minpixeldist\" and \"weight\" fill caches of their own",
          "[irradiance][options]") {
    TempDir dir("irradiance_callcache");
    const std::string folder = writeShader(dir);
    dir.write("callopts.sl",
              "surface callopts(float maxerror = -1; float minpixeldist = -1; string weight = \"\") {\n"
              "    normal Nf = faceforward(normalize(N), I);\n"
              "    Oi = 1;\n"
              "    Ci = Cs * indirectdiffuse(P, Nf, 128, \"maxerror\", maxerror,\n"
              "                              \"minpixeldist\", minpixeldist, \"weight\", weight);\n"
              "}\n");
    auto with = [&](const std::string& params) {
        return render(boxSceneWith(folder, "", "Surface \"callopts\" " + params));
    };
    auto plain = with(""), fine = with("\"maxerror\" [0.1]"), coarse = with("\"maxerror\" [0.4]"),
         spaced = with("\"minpixeldist\" [6]"), tabellion = with("\"weight\" [\"tabellion\"]"),
         brute = with("\"maxerror\" [0]");
    INFO(plain.diagnostics << tabellion.diagnostics);
    REQUIRE(plain.errors == 0);
    REQUIRE(tabellion.errors == 0);
    auto records = [](const reyes::test::Rendered& r) {
        return r.stats->get("irradiance.records") + r.stats->get("irradiance.call_records");
    };
    // No settings of its own: the frame's cache; each of the others: a cache of its own.
    CHECK(plain.stats->get("irradiance.call_caches") == 0);
    CHECK(fine.stats->get("irradiance.call_caches") == 1);
    CHECK(fine.stats->get("irradiance.records") == 0);
    CHECK(records(fine) > 2 * records(coarse));
    CHECK(records(spaced) < 0.7 * records(plain));
    CHECK(tabellion.stats->get("irradiance.call_records") > 0);
    // The light stays what brute force says.
    const double truth = brute.sum(0);
    for (const auto* r : {&plain, &fine, &coarse, &spaced, &tabellion}) CHECK(r->sum(0) == Approx(truth).epsilon(0.05));
}

TEST_CASE("indirectdiffuse's own \"bounces\" is the Option's, call by call", "[irradiance][bounces][options]") {
    TempDir dir("irradiance_callbounces");
    const std::string folder = writeShader(dir);
    dir.write("bounced.sl",
              "surface bounced(float bounces = 0) {\n"
              "    normal Nf = faceforward(normalize(N), I);\n"
              "    Oi = 1;\n"
              "    Ci = Cs * indirectdiffuse(P, Nf, 128, \"bounces\", bounces);\n"
              "}\n");
    const std::string scene = boxScene(folder, 128, -1, 32);
    auto with = [&](const std::string& option, const std::string& params) {
        std::string s = scene;
        const size_t at = s.find("Surface \"indirectonly\"");
        s.replace(at, s.find('\n', at) - at, "Surface \"bounced\" " + params);
        return render(option + s);
    };
    auto option2 = with("Option \"icache\" \"int bounces\" [2]\n", ""),
         call2 = with("", "\"bounces\" [2]"), one = with("", ""),
         callOverOption = with("Option \"icache\" \"int bounces\" [3]\n", "\"bounces\" [2]");
    INFO(call2.diagnostics);
    REQUIRE(call2.errors == 0);
    // The same caches and rays: the same image.
    CHECK(reyes::test::differingValues(option2.image(), call2.image()) == 0);
    CHECK(reyes::test::differingValues(option2.image(), callOverOption.image()) == 0);
    CHECK(call2.sum(0) > 1.15 * one.sum(0));
}

TEST_CASE("\"coordsystem\": records kept in a moving room's own space stay valid in the next frame",
          "[irradiance][options][file]") {
    // The same room, light and camera, moved 5 units along x in the second frame: world-space
    // records no longer sit on the walls; records in the room's CoordinateSystem do.
    TempDir dir("irradiance_coordsystem");
    const std::string folder = writeShader(dir);
    dir.write("roomlight.sl",
              "surface roomlight(string cs = \"world\") {\n"
              "    normal Nf = faceforward(normalize(N), I);\n"
              "    Oi = 1;\n"
              "    Ci = Cs * indirectdiffuse(P, Nf, 128, \"coordsystem\", cs);\n"
              "}\n");
    auto frame = [&](const std::string& cs, float dx) {
        char buf[512];
        std::snprintf(buf, sizeof buf,
                      "Option \"searchpath\" \"shader\" [\"%s:@\"]\n"
                      "Option \"icache\" \"string file\" [\"%s\"] \"string mode\" [\"rw\"]\n"
                      "Format 48 48 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n"
                      "Translate 0 0 3\nTranslate %g 0 0\nWorldBegin\nAttributeBegin\n"
                      "Translate %g 0 0\nCoordinateSystem \"room\"\n"
                      "LightSource \"pointlight\" 1 \"from\" [0.3 0.8 -0.2] \"intensity\" [0.6] "
                      "\"shadowname\" [\"raytrace\"]\n",
                      folder.c_str(), (dir.path / ("shot_" + cs + ".icache")).string().c_str(), -dx, dx);
        return render(std::string(buf) + "Surface \"roomlight\" \"cs\" [\"" + cs + "\"]\n" +
                      reyes::test::boxWalls() + "AttributeEnd\nWorldEnd\n");
    };
    auto made = [](const reyes::test::Rendered& r) { return r.stats->get("irradiance.records_made"); };
    auto room1 = frame("room", 0), room2 = frame("room", 5);
    auto world1 = frame("world", 0), world2 = frame("world", 5);
    INFO(room1.diagnostics << room2.diagnostics);
    REQUIRE(room1.errors == 0);
    REQUIRE(room2.errors == 0);
    CHECK(made(room1) > 100);
    CHECK(room2.stats->get("irradiance.loaded_call_records") == made(room1));
    CHECK(made(room2) < 0.05 * made(room1));
    // World-space records are not read for the moved room (its world changed): the second
    // frame makes them all again.
    CHECK(world2.stats->get("irradiance.loaded_records") == 0);
    CHECK(world2.diagnostics.find("different scene") != std::string::npos);
    CHECK(made(world2) > 0.8 * made(world1));
    // And the room looks the same in both frames.
    double sum2 = 0, sum = 0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 48; ++x) {
            const double a = room1.channel(0, x, y, 0), b = room2.channel(0, x, y, 0);
            sum2 += (a - b) * (a - b);
            sum += a;
        }
    CHECK(std::sqrt(sum2 / (48 * 48)) < 0.03 * sum / (48 * 48));
}

TEST_CASE("Option \"icache\" \"string hitlight\" [\"vertex\"]: hits take the light baked at the "
          "trace scene's vertices", "[irradiance][options]") {
    TempDir dir("irradiance_hitlight");
    const std::string folder = writeShader(dir);
    const std::string scene = boxScene(folder, 256, -1, 48);
    auto shaded = render("Option \"icache\" \"string hitlight\" [\"shaded\"]\n" + scene),
         vertex = render("Option \"icache\" \"string hitlight\" [\"vertex\"]\n" + scene),
         vertexOne = render("Option \"icache\" \"string hitlight\" [\"vertex\"]\n" + scene, 1);
    INFO(vertex.diagnostics);
    REQUIRE(vertex.errors == 0);
    // No shadow ray per hit (the vertices' own few remain)...
    const double a = shaded.stats->get("trace.shadow_rays"), b = vertex.stats->get("trace.shadow_rays");
    std::printf("hitlight vertex: %g shadow rays against %g\n", b, a);
    CHECK(b < 0.2 * a);
    // ...much the same light in this finely diced box...
    CHECK(vertex.sum(0) == Approx(shaded.sum(0)).epsilon(0.03));
    CHECK(vertex.sum(1) == Approx(shaded.sum(1)).epsilon(0.03));
    // ...and still the same image on any number of threads.
    CHECK(reyes::test::differingValues(vertex.image(), vertexOne.image()) == 0);
}

TEST_CASE("the passes cull what the pass before found hidden, without changing a pixel",
          "[irradiance][hidden]") {
    // A wall across the whole view with spheres far behind it, lit between them: the prepass
    // and the frame skip the spheres (the visibility pass and the prepass saw them hidden),
    // and the image is the one rendered with every pass shading them. Behind a half-
    // transparent wall (a shader that keeps Os) the frame must shade them: the visibility
    // pass takes every surface as opaque, and the frame culls by its depths only where the
    // prepass found every surface opaque.
    TempDir dir("irradiance_cull");
    const std::string folder = writeShader(dir);
    dir.write("seethrough.sl",
              "surface seethrough(float samples = 64) {\n"
              "    normal Nf = faceforward(normalize(N), I);\n"
              "    Oi = Os;\n"
              "    Ci = Os * Cs * indirectdiffuse(P, Nf, samples);\n"
              "}\n");
    auto scene = [&](bool cull, const char* wallOpacity) {
        std::string spheres;
        for (int i = 0; i < 9; ++i)
            spheres += "AttributeBegin\nTranslate " + std::to_string(0.6 * (i % 3) - 0.6) + " " +
                       std::to_string(0.6 * (i / 3) - 0.6) + " 3\nSphere 0.25 -0.25 0.25 360\nAttributeEnd\n";
        return "Option \"searchpath\" \"shader\" [\"" + folder + ":@\"]\n" +
               "Option \"icache\" \"float passculling\" [" + (cull ? "1" : "0") + "]\n" +
               "Format 48 48 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n"
               "Translate 0 0 2\nWorldBegin\n"
               "LightSource \"pointlight\" 1 \"from\" [0 0 1.5] \"intensity\" [20] \"shadowname\" [\"raytrace\"]\n"
               "AttributeBegin\nSurface \"seethrough\"\nOpacity " + wallOpacity + "\n"
               "Polygon \"P\" [-3 -3 0  3 -3 0  3 3 0  -3 3 0]\nAttributeEnd\n"
               "Surface \"indirectonly\" \"samples\" [64]\n" +
               spheres + "Polygon \"P\" [-3 -3 5  -3 3 5  3 3 5  3 -3 5]\nWorldEnd\n";
    };
    for (const char* opacity : {"[1 1 1]", "[0.5 0.5 0.5]"}) {
        INFO("wall opacity " << opacity);
        auto culled = render(scene(true, opacity)), shaded = render(scene(false, opacity));
        INFO(culled.diagnostics << shaded.diagnostics);
        REQUIRE(culled.errors == 0);
        REQUIRE(shaded.errors == 0);
        const bool opaque = opacity[1] == '1';
        const double extra = culled.stats->get("reyes.hidden_surfaces") -
                             shaded.stats->get("reyes.hidden_surfaces");
        if (opaque) CHECK(extra > 10);  // the spheres and the far wall in two passes
        CHECK(culled.stats->get("reyes.micropolygons") < shaded.stats->get("reyes.micropolygons"));
        CHECK(reyes::test::differingValues(culled.image(), shaded.image()) == 0);
        CHECK(culled.stats->get("irradiance.records") == shaded.stats->get("irradiance.records"));
        // Half-transparent: the spheres and the wall behind them show through, lit.
        std::printf("half-transparent wall: red sum %g\n", culled.sum(0));
        if (!opaque) CHECK(culled.sum(0) > 0.5);
    }
}

TEST_CASE("indirect light along a concave crease is as bright as beside it", "[irradiance][crease]") {
    // A floor and a back wall, one mesh sharing the crease edge, lit by a point light in the
    // room; every point samples its own hemisphere ("maxerror" 0). Grid borders lie on the
    // crease: rays from there toward the other face used to slip through it (it passes
    // through their origin) and find the black beyond, a dark line along the crease. Now the
    // pixels on the crease match those a few pixels off it.
    TempDir dir("irradiance_crease");
    const std::string folder = writeShader(dir);
    const std::string rib =
        "Option \"searchpath\" \"shader\" [\"" + folder + ":@\"]\n"
        "Format 64 64 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [60]\nWorldBegin\n"
        "LightSource \"pointlight\" 1 \"from\" [0 1 2] \"intensity\" [4] \"shadowname\" [\"raytrace\"]\n"
        "Surface \"indirectonly\" \"samples\" [256] \"maxerror\" [0] \"tinted\" [0]\n"
        "PointsPolygons [4 4] [0 1 3 2  2 3 5 4] \"P\" [-3 -1 0  3 -1 0  -3 -1 4  3 -1 4"
        "  -3 3 4  3 3 4]\nWorldEnd\n";
    auto r = render(rib);
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    const FrameBuffer& f = r.image();
    // The crease (y = -1, z = 4) lies on raster row 32 + 32 (1/4) / tan 30 = 45.9.
    auto rowMean = [&](int y) {
        double s = 0;
        for (int x = 12; x < 52; ++x) s += f.pixel(x, y)[0];
        return s / 40;
    };
    // Indirect light falls off smoothly toward the crease on the wall (rows 40-45: 0.203 to
    // 0.176, the floor's light there comes in at grazing angles); the leak was a dip of its
    // own on the crease rows, to 0.113.
    const double crease = std::min(rowMean(45), rowMean(46));
    const double beside = std::min(std::min(rowMean(42), rowMean(43)), std::min(rowMean(48), rowMean(49)));
    INFO("crease rows " << rowMean(45) << ", " << rowMean(46) << "; beside " << rowMean(42) << ", "
                        << rowMean(43) << ", " << rowMean(48) << ", " << rowMean(49));
    CHECK(beside > 0.1);
    CHECK(crease > 0.85 * beside);
}

namespace {

// A floor of two trace triangles (as in big OBJ scenes), unseen by the camera, under a point
// light `from`, with `occluders` (unseen too) between; the back wall the camera sees shows
// only the light the floor sends it.
std::string litFloorScene(const std::string& folder, const std::string& from,
                          const std::string& occluders) {
    return "Option \"searchpath\" \"shader\" [\"" + folder +
           ":@\"]\n"
           "Format 40 40 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [50]\nTranslate 0 "
           "0 3\n"
           "WorldBegin\nLightSource \"pointlight\" 1 \"from\" [" +
           from +
           "] \"intensity\" [0.5] "
           "\"shadowname\" [\"raytrace\"]\n"
           "AttributeBegin\nAttribute \"visibility\" \"int camera\" [0]\n"
           "Attribute \"trace\" \"float tessellation\" [1]\n"
           "Polygon \"P\" [-2 -1 -1  2 -1 -1  2 -1 3  -2 -1 3]\n" +
           occluders +
           "AttributeEnd\n"
           "Surface \"indirectonly\" \"samples\" [256]\n"
           "Polygon \"P\" [-2 -1 2  2 -1 2  2 2 2  -2 2 2]\nWorldEnd\n";
}

}  // namespace

TEST_CASE("Option \"icache\" \"string hitlight\" [\"baked\"]: hits take light baked on a lattice "
          "over each triangle", "[irradiance][options]") {
    // A floor of two triangles with a point light just above it: the light on it peaks in
    // the middle, which its four corners cannot carry (hitlight "vertex"); a lattice a 64th
    // of the scene apart can. The back wall shows only the light the floor sends it.
    TempDir dir("irradiance_baked");
    const std::string scene = litFloorScene(writeShader(dir), "0 -0.7 1", "");
    // (Every hit interpolated, "hitlightcontrast" 1: near the light the default shades the
    // hits of the steepest cells, a test of its own below.)
    const std::string fine =
        "Option \"icache\" \"string hitlight\" [\"baked\"] \"float hitlightspacing\" [0.0625] "
        "\"float hitlightcontrast\" [1]\n";
    auto shaded = render("Option \"icache\" \"string hitlight\" [\"shaded\"]\n" + scene),
         baked = render(fine + scene), bakedOne = render(fine + scene, 1),
         vertex = render("Option \"icache\" \"string hitlight\" [\"vertex\"]\n" + scene);
    INFO(baked.diagnostics);
    REQUIRE(baked.errors == 0);
    REQUIRE(shaded.sum(0) > 0);
    const double s = shaded.sum(0), b = baked.sum(0), v = vertex.sum(0);
    std::printf("hitlight on a two-triangle floor: shaded %g, baked %g (%+.1f%%), vertex %g (%+.1f%%)\n", s, b,
                100 * (b / s - 1), v, 100 * (v / s - 1));
    CHECK(b == Approx(s).epsilon(0.02));
    CHECK(std::fabs(v / s - 1) > 0.2);
    CHECK(baked.stats->get("trace.shadow_rays") < 0.2 * shaded.stats->get("trace.shadow_rays"));
    // Baked as rays found them: the floor's side facing the wall; the wall is never hit.
    CHECK(baked.stats->get("irradiance.hitlight_baked") > 0);
    CHECK(baked.stats->get("irradiance.hitlight_baked") < baked.stats->get("irradiance.hitlight_lattice"));
    CHECK(reyes::test::differingValues(baked.image(), bakedOne.image()) == 0);
}

TEST_CASE("baked hit light along a crease is as bright as shaded hits", "[irradiance][options][crease]") {
    // A fin standing on a floor split along its foot, far from the origin (coordinates of
    // 100, as in large sets): the floor's and the fin's border lattice points lie on the
    // crease, where shadow rays meet the other surface at distance 0, within float error of
    // their origin, and about half of them came out blocked (the indirect light the back
    // wall gets from the crease was 2% darker, 6.4% RMSE from shaded hits; 0.7%, 1.7% now).
    TempDir dir("irradiance_baked_crease");
    const std::string folder = writeShader(dir);
    const std::string scene =
        "Option \"searchpath\" \"shader\" [\"" + folder +
        ":@\"]\n"
        "Format 40 40 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [50]\n"
        "Translate -117 -13 3\nWorldBegin\n"
        "LightSource \"pointlight\" 1 \"from\" [116 13.5 0.5] \"intensity\" [0.5] \"shadowname\" "
        "[\"raytrace\"]\n"
        "AttributeBegin\nAttribute \"visibility\" \"int camera\" [0]\nAttribute \"trace\" \"float "
        "tessellation\" [1]\n"
        "Polygon \"P\" [115 12 -1  117 12 -1  117 12 1.5  115 12 1.5]\n"
        "Polygon \"P\" [117 12 -1  119 12 -1  119 12 1.5  117 12 1.5]\n"
        "Polygon \"P\" [117 12 -1  117 13 -1  117 13 1.5  117 12 1.5]\nAttributeEnd\n"
        "Surface \"indirectonly\" \"samples\" [256]\n"
        "Polygon \"P\" [115 12 2  119 12 2  119 15 2  115 15 2]\nWorldEnd\n";
    auto shaded = render("Option \"icache\" \"string hitlight\" [\"shaded\"]\n" + scene),
         baked = render("Option \"icache\" \"string hitlight\" [\"baked\"] \"float hitlightspacing\" [0.5]\n" +
                        scene);
    INFO(baked.diagnostics);
    REQUIRE(baked.errors == 0);
    const FrameBuffer &a = baked.image(), &b = shaded.image();
    double sum2 = 0, level = 0;
    for (int y = 0; y < b.height(); ++y)
        for (int x = 0; x < b.width(); ++x) {
            const double d = double(a.pixel(x, y)[0]) - double(b.pixel(x, y)[0]);
            sum2 += d * d;
            level += b.pixel(x, y)[0];
        }
    const double n = double(b.width()) * double(b.height());
    REQUIRE(level > 0);
    const double rmse = std::sqrt(sum2 / n) / (level / n);
    std::printf("baked hit light at a crease: %+.2f%% mean, %.2f%% RMSE from shaded hits\n",
                100 * (baked.sum(0) / shaded.sum(0) - 1), 100 * rmse);
    CHECK(baked.sum(0) == Approx(shaded.sum(0)).epsilon(0.015));
    CHECK(rmse < 0.03);
}

TEST_CASE("baked hit light shades the hits in lattice cells a shadow's edge crosses",
          "[irradiance][options][shadow]") {
    // A floor of two trace triangles under a point light, a small square between them casting
    // a sharp shadow, the lattice a quarter of a unit apart: interpolated across the shadow's
    // edge, its cells smear the shadow and a corner on the wrong side of it darkens or lights
    // the whole cell. The back wall shows the light the floor sends it: 13.9% from shaded hits
    // with every hit interpolated ("hitlightcontrast" 1), 7.3% bright. By default (0.25) the
    // cells whose corners differ by more than a quarter of the brightest are shaded at the
    // hit: 2.0%, 0.2% dark (0.5: 3.0%, 1.3% bright).
    TempDir dir("irradiance_baked_shadow");
    const std::string scene =
        litFloorScene(writeShader(dir), "0 -0.2 1",
                      "Polygon \"P\" [-0.3 -0.6 0.7  0.3 -0.6 0.7  0.3 -0.6 1.3  -0.3 -0.6 1.3]\n");
    const std::string lattice =
        "Option \"icache\" \"string hitlight\" [\"baked\"] \"float hitlightspacing\" [0.25] ";
    auto shaded = render("Option \"icache\" \"string hitlight\" [\"shaded\"]\n" + scene),
         whole = render(lattice + "\"float hitlightcontrast\" [1]\n" + scene),
         edged = render(lattice + "\n" + scene), edgedOne = render(lattice + "\n" + scene, 1);
    INFO(edged.diagnostics);
    REQUIRE(edged.errors == 0);
    auto rmse = [&](const FrameBuffer& a) {
        return reyes::test::relativeBlockRmse(reyes::test::fromFrame(a),
                                              reyes::test::fromFrame(shaded.image()), 1);
    };
    REQUIRE(shaded.sum(0) > 0);
    const double contrastHits = edged.stats->get("irradiance.hitlight_contrast_shaded"),
                 hits = shaded.stats->get("trace.occlusion_rays");
    std::printf(
        "baked hit light with a shadow on the floor: lattice %.2f%% (%+.2f%% mean), with the "
        "shadow's cells shaded %.2f%% (%+.2f%%); %.0f of %.0f rays shaded\n",
        100 * rmse(whole.image()), 100 * (whole.sum(0) / shaded.sum(0) - 1),
        100 * rmse(edged.image()), 100 * (edged.sum(0) / shaded.sum(0) - 1), contrastHits, hits);
    CHECK(whole.stats->get("irradiance.hitlight_contrast_shaded") == 0);
    CHECK(contrastHits > 0);
    CHECK(contrastHits < 0.3 * hits);  // the shadow's edges, not the floor
    CHECK(rmse(edged.image()) < rmse(whole.image()) / 5);
    CHECK(edged.sum(0) == Approx(shaded.sum(0)).epsilon(0.01));
    CHECK(reyes::test::differingValues(edged.image(), edgedOne.image()) == 0);
    // The renderer's defaults (the lattice 1/128 of the scene apart, at most 32 divisions
    // on these 4-unit triangles): 8.1% from shaded hits with every hit interpolated, 0.40%
    // with the shadow's cells shaded.
    auto defaults = render(scene),
         interpolated = render("Option \"icache\" \"float hitlightcontrast\" [1]\n" + scene);
    std::printf("the same at the default lattice: %.2f%% interpolated, %.2f%% by default\n",
                100 * rmse(interpolated.image()), 100 * rmse(defaults.image()));
    CHECK(rmse(interpolated.image()) > 0.05);
    CHECK(rmse(defaults.image()) < 0.01);
}

TEST_CASE(
    "baked hit light: an area light's sampling noise shades no lattice cell, its penumbrae do",
    "[irradiance][options][shadow]") {
    // A floor of two trace triangles under a square area light of 4 samples a point, the back
    // wall showing the light the floor sends it. Each lattice point's 4 samples of the light
    // differ from its neighbours', so comparing the corners' light itself shaded the hits of
    // 7,257 cells' worth of rays here, for nothing (3.0% from a converged image after 4x4
    // blocks, where every hit interpolated gives 2.9% and every hit shaded 3.1%). The test
    // reads what the area light's shadows let through instead: nothing is shadowed, nothing
    // shaded. A square between light and floor casts a penumbra: its cells are shaded.
    TempDir dir("irradiance_baked_area");
    auto scene = [&](int lightSamples, int rays, const std::string& occluders) {
        return "Option \"searchpath\" \"shader\" [\"" + writeShader(dir) +
               ":@\"]\n"
               "Format 40 40 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [50]\n"
               "Translate 0 0 3\nWorldBegin\n"
               "AttributeBegin\nAttribute \"visibility\" \"int camera\" [0]\n"
               "AreaLightSource \"arealight\" 1 \"intensity\" [0.5] \"samples\" [" +
               std::to_string(lightSamples) +
               "]\n"
               "Polygon \"P\" [-0.4 0 0.6  0.4 0 0.6  0.4 0 1.4  -0.4 0 1.4]\nAttributeEnd\n"
               "Illuminate 1 1\n"
               "AttributeBegin\nAttribute \"visibility\" \"int camera\" [0]\n"
               "Attribute \"trace\" \"float tessellation\" [1]\n"
               "Polygon \"P\" [-2 -1 -1  2 -1 -1  2 -1 2  -2 -1 2]\n" +
               occluders + "AttributeEnd\nSurface \"indirectonly\" \"samples\" [" +
               std::to_string(rays) +
               "]\n"
               "Polygon \"P\" [-2 -1 2  2 -1 2  2 2 2  -2 2 2]\nWorldEnd\n";
    };
    const std::string shadedHits = "Option \"icache\" \"string hitlight\" [\"shaded\"]\n";
    auto baked = render(scene(4, 256, "")), shaded = render(shadedHits + scene(4, 256, "")),
         converged = render(shadedHits + scene(64, 1024, ""));
    INFO(baked.diagnostics);
    REQUIRE(baked.errors == 0);
    REQUIRE(converged.sum(0) > 0);
    auto rmse = [&](const FrameBuffer& a) {
        return reyes::test::relativeBlockRmse(reyes::test::fromFrame(a),
                                              reyes::test::fromFrame(converged.image()), 4);
    };
    const double hits = baked.stats->get("trace.occlusion_rays");
    std::printf(
        "area light over a floor: baked %.2f%%, shaded %.2f%% from converged; %.0f of "
        "%.0f rays shaded for contrast\n",
        100 * rmse(baked.image()), 100 * rmse(shaded.image()),
        baked.stats->get("irradiance.hitlight_contrast_shaded"), hits);
    CHECK(hits > 10000);
    CHECK(baked.stats->get("irradiance.hitlight_contrast_shaded") == 0);
    CHECK(rmse(baked.image()) < 1.1 * rmse(shaded.image()));
    auto penumbra = render(scene(
        4, 256, "Polygon \"P\" [-0.3 -0.4 0.7  0.3 -0.4 0.7  0.3 -0.4 1.3  -0.3 -0.4 1.3]\n"));
    const double penumbraHits = penumbra.stats->get("irradiance.hitlight_contrast_shaded");
    std::printf("with a square casting a penumbra: %.0f rays shaded for contrast\n", penumbraHits);
    CHECK(penumbraHits > 1000);
    CHECK(penumbraHits < 0.3 * penumbra.stats->get("trace.occlusion_rays"));
}

TEST_CASE("an area-lit box seen through a mirroring camera is the mirror image", "[irradiance][orientation]") {
    // Exporters write mirrored cameras (Scale -1 1 1, Scale 1 1 -1): the handedness of the
    // transformation toggles with the mirror, the light under the ceiling still shines down
    // and the walls keep their insides in. Brute-force indirect light, 48 x 48.
    TempDir dir("irradiance_mirror");
    const std::string folder = reyes::test::shaderPath(dir);
    auto scene = [&](const std::string& mirror) {
        return "Option \"searchpath\" \"shader\" [\"" + folder + ":@\"]\n"
               "Format 48 48 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n" +
               mirror + "Translate 0 0 3\nWorldBegin\n"
               "AttributeBegin\n  Attribute \"visibility\" \"camera\" [0]\n"
               "  AreaLightSource \"arealight\" 1 \"intensity\" [2] \"samples\" [4]\n"
               "  Polygon \"P\" [-0.3 0.9 -0.3  0.3 0.9 -0.3  0.3 0.9 0.3  -0.3 0.9 0.3]\n"
               "AttributeEnd\nIlluminate 1 1\nSides 1\n"
               "Surface \"indirectonly\" \"samples\" [32] \"maxerror\" [0]\n" +
               reyes::test::boxWalls() + "WorldEnd\n";
    };
    auto plain = render(scene("")), mirrored = render(scene("Scale -1 1 1\n"));
    INFO(plain.diagnostics << mirrored.diagnostics);
    REQUIRE(plain.errors == 0);
    REQUIRE(mirrored.errors == 0);
    // Over blocks of 4 x 4 pixels: each point's own hemisphere is noisy.
    const FrameBuffer &a = plain.image(), &b = mirrored.image();
    const int block = 4, w = a.width() / block, h = a.height() / block;
    double sum2 = 0, mean = 0;
    for (int by = 0; by < h; ++by)
        for (int bx = 0; bx < w; ++bx)
            for (int c = 0; c < 3; ++c) {
                double sa = 0, sb = 0;
                for (int y = by * block; y < (by + 1) * block; ++y)
                    for (int x = bx * block; x < (bx + 1) * block; ++x) {
                        sa += a.pixel(x, y)[c];
                        sb += b.pixel(a.width() - 1 - x, y)[c];
                    }
                sum2 += (sa - sb) * (sa - sb) / (block * block * block * block);
                mean += sa / (block * block);
            }
    const double n = 3.0 * w * h;
    mean /= n;
    const double rms = std::sqrt(sum2 / n) / mean;
    std::printf("area-lit box, mirrored camera: RMS from the mirror image %.4f of the mean %.4f\n", rms, mean);
    CHECK(mean > 0.01);
    CHECK(rms < 0.1);
    CHECK(mirrored.sum(0) == Approx(plain.sum(0)).epsilon(0.03));
}
