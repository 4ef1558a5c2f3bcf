// RIB as production pipelines and exporters write it (issue 19), through the reyes command
// line: exit statuses, search paths beside the RIB and elsewhere, displays and -o.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "tests/support/run_program.h"
#include "tests/support/temp_dir.h"

using reyes::test::ProgramResult;
using reyes::test::runProgram;
namespace fs = std::filesystem;

namespace {

const std::string reyesBin = std::string(REYES_BINARY_DIR) + "/bin/reyes";

ProgramResult runReyes(std::vector<std::string> args, const std::string& input = "") {
    args.insert(args.begin(), reyesBin);
    return runProgram(args, input);
}

using Folder = reyes::test::TempDir;

size_t count(const std::string& text, const std::string& what) {
    size_t n = 0;
    for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

// A small camera looking at the origin from z = -3.
const std::string camera = "Format 16 16 1\nProjection \"perspective\" \"fov\" [40]\nTranslate 0 0 3\n";

}  // namespace

TEST_CASE("a correct scene with other renderers' options and attributes exits 0", "[cli][rib]") {
    Folder dir("vendor");
    std::string rib = dir.write(
        "shot.rib", "Option \"render\" \"integer steps\" [2]\nOption \"limits\" \"use_hierarchy\" [1]\n" +
                        camera + "Display \"" + dir / "shot.exr" + "\" \"openexr\" \"rgba\"\n" +
                        "WorldBegin\nGeometricRepresentation \"primvars\"\n"
                        "Attribute \"render\" \"casts_shadows\" \"opaque\"\n"
                        "Attribute \"bound\" \"displacement\" [0.1]\n"
                        "Attribute \"visibility\" \"int diffuse\" [1] \"int specular\" [1]\n"
                        "Attribute \"cull\" \"backfacing\" [1] \"hidden\" [1]\n"
                        "Sphere 1 -1 1 360\n"
                        "Attribute \"render\" \"casts_shadows\" \"none\"\nWorldEnd\n");
    ProgramResult r = runReyes({rib});
    INFO(r.err);
    CHECK(r.status == 0);
    CHECK(fs::exists(dir / "shot.exr"));
    CHECK(count(r.err, "warning: ") == 4);
    CHECK(count(r.err, "\"render\" \"casts_shadows\" is not supported") == 1);
    CHECK(r.err.find(" error: ") == std::string::npos);
}

TEST_CASE("a shot rendered from elsewhere finds its archives and shaders; REYES_ARCHIVE_PATH",
          "[cli][rib]") {
    Folder dir("shot"), lib("archives");
    dir.write("shaders/glow.sl", "surface glow() { Oi = 1; Ci = color(1, 0.5, 0); }\n");
    dir.write("flat.sl", "surface flat() { Oi = 1; Ci = Cs; }\n");
    dir.write("lamps/key.rib", "Surface \"flat\"\nSphere 1 -1 1 360\n");
    dir.write("parts/set.rib", "ReadArchive \"lamps/key.rib\"\nReadArchive \"props.rib\"\n"
                               "ReadArchive \"common.rib\"\n");
    dir.write("parts/props.rib", "Surface \"glow\"\nDisk 0 0.5 360\n");
    lib.write("common.rib", "Sphere 0.2 -0.2 0.2 360\n");
    const std::string rib = dir.write(
        "shot.rib", "Option \"searchpath\" \"shader\" [\"shaders:&\"]\n" + camera + "Display \"" +
                        dir / "shot.exr" + "\" \"openexr\" \"rgba\"\n" +
                        "WorldBegin\nReadArchive \"parts/set.rib\"\nWorldEnd\n");
    ::setenv("REYES_ARCHIVE_PATH", (lib.path.string() + ":&").c_str(), 1);
    ProgramResult r = runReyes({rib});
    ::unsetenv("REYES_ARCHIVE_PATH");
    INFO(r.err);
    CHECK(r.status == 0);
    CHECK(r.err.empty());
    CHECK(fs::exists(dir / "shot.exr"));
}

namespace {

std::string magicOf(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    char b[4] = {};
    f.read(b, 4);
    return std::string(b, size_t(f.gcount()));
}

const std::string kPng = "\x89PNG", kExr = "\x76\x2f\x31\x01", kTiff = "II*";

}  // namespace

TEST_CASE("screen displays are one warning and skipped; -o writes the frame, typed by its extension",
          "[cli][rib]") {
    Folder dir("screen");
    auto shot = [&](const std::string& display, int frames) {
        std::string rib = camera;
        for (int f = 1; f <= frames; ++f)
            rib += "FrameBegin " + std::to_string(f) + "\n" + display +
                   "\nWorldBegin\nSphere 1 -1 1 360\nWorldEnd\nFrameEnd\n";
        return dir.write("shot.rib", rib);
    };
    // Two frames to "framebuffer" and "it": one warning each, no file.
    ProgramResult r = runReyes({shot("Display \"" + dir / "view" + "\" \"framebuffer\" \"rgb\"\n"
                                     "Display \"+" + dir / "it" + "\" \"it\" \"rgba\"", 2)});
    INFO(r.err);
    CHECK(r.status == 0);
    CHECK(count(r.err, "warning: Display: \"framebuffer\" is a screen display") == 1);
    CHECK(count(r.err, "warning: Display: \"it\" is a screen display") == 1);
    CHECK(count(r.err, "warning") == 2);
    CHECK(!fs::exists(dir / "view"));
    CHECK(!fs::exists(dir / "it"));

    // With -o the frame goes to the file, in the format its extension says.
    const std::string it = "Display \"" + dir / "view" + "\" \"it\" \"rgba\"";
    r = runReyes({"-o", dir / "x.png", shot(it, 1)});
    CHECK(r.status == 0);
    CHECK(r.err.empty());
    CHECK(magicOf(dir / "x.png") == kPng);
    CHECK(!fs::exists(dir / "view"));
    r = runReyes({"-o", dir / "x.tif", shot("Display \"a.exr\" \"openexr\" \"rgba\"", 1)});
    CHECK(r.status == 0);
    CHECK(magicOf(dir / "x.tif").substr(0, 3) == kTiff);
    r = runReyes({"-o", dir / "x.exr", shot("Display \"a.png\" \"png\" \"rgba\"", 1)});
    CHECK(r.status == 0);
    CHECK(magicOf(dir / "x.exr") == kExr);
    // A frame without any Display is written there too.
    r = runReyes({"-o", dir / "none.png", dir.write("none.rib", camera + "WorldBegin\nWorldEnd\n")});
    CHECK(r.status == 0);
    CHECK(magicOf(dir / "none.png") == kPng);
}

TEST_CASE("-o names the main image only; frames are numbered, never overwritten; --res spares shadow passes",
          "[cli][rib]") {
    Folder dir("frames");
    // Frame 1 renders a shadow map at its own Format; frames 2 and 3 the shot.
    const std::string rib = dir.write(
        "shot.rib", camera + "FrameBegin 1\nFormat 32 16 1\nDisplay \"" + dir / "key.shd" +
                        "\" \"shadow\" \"z\"\nWorldBegin\nSphere 1 -1 1 360\nWorldEnd\nFrameEnd\n"
                        "FrameBegin 2\nDisplay \"beauty.exr\" \"openexr\" \"rgba\"\nWorldBegin\n"
                        "WorldEnd\nFrameEnd\nFrameBegin 3\nWorldBegin\nWorldEnd\nFrameEnd\n");
    ProgramResult r = runReyes({"-o", dir / "out.exr", "--res", "8", "8", rib});
    INFO(r.err);
    CHECK(r.status == 0);
    CHECK(fs::file_size(dir / "key.shd") == 8 + 128 + 4 * 32 * 16);  // its own name and size
    CHECK(fs::exists(dir / "out.0002.exr"));
    CHECK(fs::exists(dir / "out.0003.exr"));
    CHECK(!fs::exists(dir / "out.exr"));
    CHECK(!fs::exists(dir / "beauty.exr"));

    // One frame keeps the plain name; '#' substitutions number the frames as asked.
    r = runReyes({"--frames", "3", "-o", dir / "one.exr", rib});
    CHECK(r.status == 0);
    CHECK(fs::exists(dir / "one.exr"));
    CHECK(!fs::exists(dir / "one.0003.exr"));
    struct Case {
        std::string output;
        std::vector<std::string> files;
    };
    for (const Case& c : std::vector<Case>{{"f.#4f.exr", {"f.0002.exr", "f.0003.exr"}},
                                           {"g#f.exr", {"g2.exr", "g3.exr"}},
                                           {"h##.exr", {"h#.0002.exr", "h#.0003.exr"}}}) {
        INFO(c.output);
        r = runReyes({"--frames", "2-3", "-o", dir / c.output, rib});
        CHECK(r.status == 0);
        for (const std::string& f : c.files) CHECK(fs::exists(dir / f));
    }
}
