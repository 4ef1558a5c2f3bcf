// Procedurals: DelayedReadArchive and RunProgram expand where their bound is reached, inherit
// the attributes and transformation of the Procedural request, and fail cleanly.
#include <dlfcn.h>
#include <sys/stat.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "tests/support/render.h"

using namespace reyes;
using namespace reyes::test;
namespace fs = std::filesystem;

namespace {


// 200 px over [-1, 1]: a disk of radius r covers pi (100 r)^2 pixels.
double diskPixels(double r) {
    return kPi * 100.0 * r * 100.0 * r;
}

}  // namespace

TEST_CASE("DelayedReadArchive reads its file within the procedural's attributes and transformation",
          "[render][procedural]") {
    TempDir dir("procedural");
    std::string archive = dir.write("disk.rib", "Disk 0 0.3 360\n");
    Rendered r = render(orthoCamera(200, 4) +
                        "WorldBegin\nSurface \"constant\"\nColor 1 0.5 0.25\n"
                        "Translate 0.5 0 0\n"
                        "Procedural \"DelayedReadArchive\" [\"" +
                        archive +
                        "\"] [-0.3 0.3 -0.3 0.3 -0.1 0.1]\n"
                        "WorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    double alpha = r.sum(kA);
    CHECK(std::fabs(alpha - diskPixels(0.3)) / diskPixels(0.3) < 0.01);
    CHECK(r.sum(kG) == Approx(0.5 * alpha).epsilon(1e-4));
    // Centred at raster x 150 (Translate 0.5): the left half of the image is empty.
    double left = 0;
    for (int y = 0; y < 200; ++y)
        for (int x = 0; x < 100; ++x) left += r.channel(0, x, y, kA);
    CHECK(left == 0);
    CHECK(r.channel(0, 150, 100, kA) == Approx(1));
    CHECK(r.stats->get("reyes.procedural_primitives") == 1);
}

TEST_CASE("DelayedReadArchive expands inline archives, nests, and instances the world's objects",
          "[render][procedural]") {
    TempDir dir("procedural");
    // The archive holds a second procedural that instances an object of the main file.
    std::string inner = dir.write("inner.rib", "ObjectInstance \"ball\"\n");
    Rendered r = render(
        orthoCamera(200, 4) +
        "WorldBegin\nSurface \"constant\"\n"
        "ObjectBegin \"ball\"\nDisk 0 0.2 360\nObjectEnd\n"
        "ArchiveBegin \"outer\"\n"
        "Procedural \"DelayedReadArchive\" [\"" +
        inner +
        "\"] [-0.2 0.2 -0.2 0.2 -0.1 0.1]\n"
        "ArchiveEnd\n"
        "TransformBegin\nTranslate -0.5 0 0\n"
        "Procedural \"DelayedReadArchive\" [\"outer\"] [-0.2 0.2 -0.2 0.2 -0.1 0.1]\nTransformEnd\n"
        "TransformBegin\nTranslate 0.5 0 0\n"
        "Procedural \"DelayedReadArchive\" [\"outer\"] [-0.2 0.2 -0.2 0.2 -0.1 0.1]\nTransformEnd\n"
        "WorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    CHECK(std::fabs(r.sum(kA) - 2 * diskPixels(0.2)) / (2 * diskPixels(0.2)) < 0.01);
    CHECK(r.channel(0, 50, 100, kA) == Approx(1));
    CHECK(r.channel(0, 150, 100, kA) == Approx(1));
    CHECK(r.stats->get("reyes.procedural_primitives") == 4);
}

TEST_CASE("a procedural whose bound is off screen is never expanded", "[render][procedural]") {
    // The archive does not exist: reading it would be an error.
    Rendered r = render(orthoCamera(100, 1) +
                        "WorldBegin\n"
                        "Procedural \"DelayedReadArchive\" [\"missing.rib\"] [5 6 5 6 -1 1]\n"
                        "WorldEnd\n");
    INFO(r.diagnostics);
    CHECK(r.errors == 0);
    CHECK(r.sum(kA) == 0);
    // On screen, the missing file is reported with the Procedural's location.
    Rendered m = render(orthoCamera(100, 1) +
                        "WorldBegin\n"
                        "Procedural \"DelayedReadArchive\" [\"missing.rib\"] [-1 1 -1 1 -1 1]\n"
                        "WorldEnd\n");
    CHECK(m.errors == 1);
    CHECK(m.diagnostics.find("test.rib:8:") != std::string::npos);
    CHECK(m.diagnostics.find("missing.rib") != std::string::npos);
}

TEST_CASE("a procedural that expands to itself stops at the nesting limit",
          "[render][procedural]") {
    TempDir dir("procedural");
    std::string self = (dir.path / "self.rib").string();
    dir.write("self.rib",
              "Procedural \"DelayedReadArchive\" [\"" + self + "\"] [-1 1 -1 1 -1 1]\n");
    Rendered r = render(orthoCamera(50, 1) +
                        "WorldBegin\n"
                        "Procedural \"DelayedReadArchive\" [\"" +
                        self + "\"] [-1 1 -1 1 -1 1]\nWorldEnd\n");
    CHECK(r.errors == 1);
    CHECK(r.diagnostics.find("nested more than 64") != std::string::npos);
    REQUIRE(r.frames.size() == 1);
}

TEST_CASE("RunProgram speaks the pipe protocol with one long-lived program",
          "[render][procedural]") {
    TempDir dir("procedural");
    // Logs each request's detail and its own process id, answers with a disk of the radius asked.
    std::string log = (dir.path / "log").string();
    std::string program = dir.write("disks.sh",
                                    "#!/bin/sh\n"
                                    "while read detail radius; do\n"
                                    "  echo \"$$ $detail\" >> \"$1\"\n"
                                    "  echo \"Disk 0 $radius 360\"\n"
                                    "  printf '\\377'\n"
                                    "done\n",
                                    true);
    Rendered r = render(orthoCamera(200, 4) +
                        "WorldBegin\nSurface \"constant\"\n"
                        "TransformBegin\nTranslate -0.5 0 0\n"
                        "Procedural \"RunProgram\" [\"" +
                        program + " " + log +
                        "\" \"0.3\"] [-0.3 0.3 -0.3 0.3 -0.1 0.1]\n"
                        "TransformEnd\nTransformBegin\nTranslate 0.5 0 0\n"
                        "Procedural \"RunProgram\" [\"" +
                        program + " " + log +
                        "\" \"0.4\"] [-0.4 0.4 -0.4 0.4 -0.1 0.1]\n"
                        "TransformEnd\nWorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    double expected = diskPixels(0.3) + diskPixels(0.4);
    CHECK(std::fabs(r.sum(kA) - expected) / expected < 0.01);
    // Two requests to the same process; the detail is the raster area of each bound.
    std::ifstream in(log);
    std::string pid1, pid2;
    double detail1 = 0, detail2 = 0;
    in >> pid1 >> detail1 >> pid2 >> detail2;
    CHECK(pid1 == pid2);
    CHECK(std::min(detail1, detail2) == Approx(60.0 * 60.0));
    CHECK(std::max(detail1, detail2) == Approx(80.0 * 80.0));
}

TEST_CASE("a RunProgram that fails or is missing is reported, not waited for",
          "[render][procedural]") {
    TempDir dir("procedural");
    // Ends without answering; then, one that answers with broken RIB and no terminator.
    std::string quits = dir.write("quits.sh", "#!/bin/sh\nexit 0\n", true);
    std::string rambles =
        dir.write("rambles.sh", "#!/bin/sh\nread line\necho 'Disk 0 0.5'\n", true);
    Rendered r =
        render(orthoCamera(50, 1) +
               "WorldBegin\n"
               "Procedural \"RunProgram\" [\"" +
               quits +
               "\" \"\"] [-1 1 -1 1 -1 1]\n"
               "Procedural \"RunProgram\" [\"" +
               quits +
               "\" \"\"] [-1 1 -1 1 -1 1]\n"
               "Procedural \"RunProgram\" [\"" +
               rambles +
               "\" \"\"] [-1 1 -1 1 -1 1]\n"
               "Procedural \"RunProgram\" [\"no-such-program-here\" \"\"] [-1 1 -1 1 -1 1]\n"
               "WorldEnd\n");
    INFO(r.diagnostics);
    REQUIRE(r.frames.size() == 1);
    CHECK(r.errors >= 3);
    CHECK(r.diagnostics.find("quits.sh") != std::string::npos);
    CHECK(r.diagnostics.find("rambles.sh") != std::string::npos);
    CHECK(r.diagnostics.find("cannot start \"no-such-program-here\"") != std::string::npos);
    CHECK(r.sum(kA) == 0);
}

namespace {

// What tests/plugins/test_plugin.c makes for "scene", written in RIB.
const char* kPluginSceneRib = R"(Declare "mykd" "uniform float"
AttributeBegin
Color [1 0.2 0.1]
Translate -0.5 0.4 0
Sphere 0.3 -0.3 0.3 360
AttributeEnd
AttributeBegin
Surface "matte" "mykd" [0.7]
Polygon "P" [-0.9 -0.9 0  -0.3 -0.9 0  -0.3 -0.3 0  -0.9 -0.3 0]
        "Cs" [1 0 0  0 1 0  0 0 1  1 1 1]
AttributeEnd
PointsPolygons [3 3] [0 1 2 0 2 3] "P" [0.3 -0.9 0  0.9 -0.9 0  0.9 -0.3 0  0.3 -0.3 0]
               "uniform color Cs" [0.2 0.4 0.6  0.8 0.6 0.1]
PatchMesh "bicubic" 4 "nonperiodic" 4 "nonperiodic" "P" [
  0.3 0.3 0  0.5 0.3 0  0.7 0.3 0  0.9 0.3 0
  0.3 0.5 0  0.5 0.5 -0.3  0.7 0.5 -0.3  0.9 0.5 0
  0.3 0.7 0  0.5 0.7 -0.3  0.7 0.7 -0.3  0.9 0.7 0
  0.3 0.9 0  0.5 0.9 0  0.7 0.9 0  0.9 0.9 0]
Basis "bezier" 3 "bezier" 3
Curves "cubic" [4] "nonperiodic" "P" [-0.9 0.9 0  -0.5 0.5 0  -0.1 0.9 0  0.3 0.5 0]
       "constantwidth" [0.05]
AttributeBegin
Translate 0 0.1 0
Translate 0.5 0 0
Disk 0 0.2 360
AttributeEnd
)";

std::string pluginScene(const std::string& body) {
    return orthoCamera(200, 4, "Option \"searchpath\" \"procedural\" [\"" +
                                   std::string(REYES_TEST_PLUGINS) + "\"]\n") +
           "WorldBegin\nSurface \"constant\"\n" + body + "WorldEnd\n";
}

}  // namespace

TEST_CASE("a DynamicLoad plug-in's C Ri calls render exactly as the same requests in RIB",
          "[render][procedural][dynamicload]") {
    Rendered plugin = render(pluginScene(
        "Procedural \"DynamicLoad\" [\"test_plugin\" \"scene\"] [-1 1 -1 1 -1 1]\n"));
    INFO(plugin.diagnostics);
    REQUIRE(plugin.errors == 0);
    Rendered rib = render(pluginScene(kPluginSceneRib));
    INFO(rib.diagnostics);
    REQUIRE(rib.errors == 0);
    // Every primitive and its primitive variables arrived with the counts RIB gives them.
    const FrameBuffer &a = plugin.image(), &b = rib.image();
    double squared = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x)
            for (int c = 0; c < 4; ++c) {
                double d = a.pixel(x, y)[c] - b.pixel(x, y)[c];
                squared += d * d;
            }
    double rmse = std::sqrt(squared / (4.0 * a.width() * a.height()));
    CHECK(rmse < 1e-6);
    CHECK(b.pixel(150, 50)[kA] > 0.99f);  // the scene is not empty: the points-polygons square
    // The plug-in made 6 primitives (its nested RiProcedural one of them) and the nested one a
    // disk; the nested one's free function ran when it was no longer needed.
    CHECK(plugin.stats->get("reyes.procedural_primitives") == 7);
    void* handle = dlopen((std::string(REYES_TEST_PLUGINS) + "/test_plugin.so").c_str(),
                          RTLD_NOW | RTLD_NOLOAD);
    REQUIRE(handle);
    auto frees = reinterpret_cast<int (*)()>(dlsym(handle, "TestPluginFrees"));
    REQUIRE(frees);
    CHECK(frees() >= 1);
    dlclose(handle);
}

TEST_CASE("a DynamicLoad plug-in's bad calls are reported where the procedural is",
          "[render][procedural][dynamicload]") {
    std::string rib = pluginScene(
        "Procedural \"DynamicLoad\" [\"test_plugin\" \"errors\"] [-1 1 -1 1 -1 1]\n"
        "Procedural \"DynamicLoad\" [\"no_such_plugin\" \"\"] [-1 1 -1 1 -1 1]\n");
    int line = 1 + int(std::count(rib.begin(), rib.begin() + long(rib.find("Procedural")), '\n'));
    Rendered r = render(rib);
    INFO(r.diagnostics);
    CHECK(r.diagnostics.find("\"bogus\" is not declared") != std::string::npos);
    CHECK(r.diagnostics.find("varying float[0] bad") != std::string::npos);
    CHECK(r.diagnostics.find("AttributeEnd") != std::string::npos);
    CHECK(r.diagnostics.find("Format") != std::string::npos);
    CHECK(r.diagnostics.find("cannot load \"no_such_plugin\"") != std::string::npos);
    // Reported at the Procedural request, naming the plug-in.
    CHECK(r.diagnostics.find("test.rib:" + std::to_string(line) + ":1: error: RiSphere") !=
          std::string::npos);
    CHECK(r.diagnostics.find("DynamicLoad test_plugin") != std::string::npos);
    CHECK(r.errors >= 5);
    // The sphere and polygon were still made, without the bad parameters.
    CHECK(r.sum(kA) > 0.9 * diskPixels(0.5));
}

TEST_CASE("the shipped sphereflake plug-in recurses through its own procedurals by detail",
          "[render][procedural][dynamicload]") {
    auto flake = [](int levels, float scale) {
        std::ostringstream s;
        s << orthoCamera(200, 2) << "WorldBegin\nSurface \"constant\"\nScale " << scale << " "
          << scale << " " << scale << "\nProcedural \"DynamicLoad\" [\"sphereflake\" \"" << levels
          << "\"] [-2 2 -2 2 -2 2]\nWorldEnd\n";
        return render(s.str());
    };
    Rendered one = flake(0, 0.4f);
    INFO(one.diagnostics);
    REQUIRE(one.errors == 0);
    // Level 0 is the unit sphere alone: a disk of radius 0.4 on screen.
    CHECK(std::fabs(one.sum(kA) - diskPixels(0.4)) / diskPixels(0.4) < 0.01);
    CHECK(one.stats->get("reyes.procedural_primitives") == 1);
    // Two levels while the bounds are big enough on screen: the root makes a sphere and 9
    // procedurals, each of those a sphere and 9 more, and the 81 grandchildren a sphere each.
    Rendered two = flake(2, 0.4f);
    CHECK(two.errors == 0);
    const double all = 10 + 9 * 10 + 81;
    CHECK(two.stats->get("reyes.procedural_primitives") == all);
    CHECK(two.sum(kA) > one.sum(kA) * 1.2);
    // ...and fewer when the flake is so small that the grandchildren would be under a pixel.
    Rendered tiny = flake(2, 0.02f);
    CHECK(tiny.errors == 0);
    CHECK(tiny.stats->get("reyes.procedural_primitives") < all);
}
