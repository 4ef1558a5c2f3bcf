// RIB as production pipelines and exporters write it (issue 19): vendor options and attributes,
// bad limits, search paths beside the RIB, objects defined outside frames, and frames that do
// not depend on the frames rendered before them (issue 20).
#include <catch2/catch.hpp>
#include <cstdlib>

#include "tests/support/render.h"

using namespace reyes;
using namespace reyes::test;

namespace {

// The options of each frame the RIB makes, and what was reported.
struct FrameOptions {
    std::vector<RenderOptions> frames;
    std::string diagnostics;
    int errors = 0;
};

FrameOptions optionsOf(const std::string& rib) {
    FrameOptions out;
    out.errors = parseFrames(rib, [&](FrameScene& f, Diagnostics&) { out.frames.push_back(f.options); },
                             out.diagnostics);
    return out;
}

// Renders what `feed` gives the parser (options `po`): every frame's image.
Rendered renderParsed(const ParserOptions& po, const std::function<void(RibParser&)>& feed) {
    Rendered out;
    RenderSettings settings;
    settings.stats = out.stats.get();
    settings.writeDisplays = false;
    settings.onImage = [&](const FrameBuffer& fb, const FrameScene&) { out.frames.push_back(fb); };
    std::ostringstream text;
    Diagnostics diag(&text);
    SceneBuilder builder(diag, [&](FrameScene& frame) { renderFrame(frame, diag, settings); });
    RibParser parser(builder, diag, po);
    builder.setParser(&parser);
    feed(parser);
    parser.finish();
    out.diagnostics = text.str();
    out.errors = diag.errorCount();
    return out;
}

// Renders the RIB file at `path` (not text: the file's folder matters here).
Rendered renderFile(const std::string& path) {
    return renderParsed({}, [&](RibParser& parser) { parser.parseFile(path); });
}

// Sets an environment variable for the life of the object.
struct ScopedEnv {
    std::string name;
    ScopedEnv(const std::string& n, const std::string& value) : name(n) {
        ::setenv(n.c_str(), value.c_str(), 1);
    }
    ~ScopedEnv() { ::unsetenv(name.c_str()); }
};

// A surface shader of one flat colour.
std::string flatShader(const std::string& name, const std::string& rgb) {
    return "surface " + name + "() { Oi = 1; Ci = color(" + rgb + "); }\n";
}

}  // namespace

TEST_CASE("invalid Option \"limits\" values are warnings and the defaults stay", "[render][rib]") {
    FrameOptions o = optionsOf("Option \"limits\" \"gridsize\" [0]\n"
                               "Option \"limits\" \"bucketsize\" [0 0]\n"
                               "Option \"limits\" \"eyesplits\" [-3] \"gridsize\" [-8]\n"
                               "Option \"limits\" \"bucketsize\" [32 -1]\n"
                               "WorldBegin\nWorldEnd\n");
    CHECK(o.errors == 0);
    CHECK(o.diagnostics ==
          "test.rib:1:1: warning: Option: \"limits\" \"gridsize\" must be at least 1, not 0; "
          "using the default 256\n"
          "test.rib:2:1: warning: Option: \"limits\" \"bucketsize\" must be two sizes of at least "
          "1, not 0 0; using the default 16 16\n"
          "test.rib:3:1: warning: Option: \"limits\" \"eyesplits\" must be at least 0, not -3; "
          "using the default 10\n"
          "test.rib:3:1: warning: Option: \"limits\" \"gridsize\" must be at least 1, not -8; "
          "using the default 256\n"
          "test.rib:4:1: warning: Option: \"limits\" \"bucketsize\" must be two sizes of at least "
          "1, not 32 -1; using the default 16 16\n");
    REQUIRE(o.frames.size() == 1);
    CHECK(o.frames[0].gridSize == 256);
    CHECK(o.frames[0].bucketSize[0] == 16);
    CHECK(o.frames[0].bucketSize[1] == 16);
    CHECK(o.frames[0].eyeSplits == 10);
    // Good values are taken as they are.
    o = optionsOf("Option \"limits\" \"gridsize\" [64] \"bucketsize\" [8 32] \"eyesplits\" [0]\n"
                  "WorldBegin\nWorldEnd\n");
    CHECK(o.diagnostics.empty());
    CHECK(o.frames.at(0).gridSize == 64);
    CHECK(o.frames.at(0).bucketSize[0] == 8);
    CHECK(o.frames.at(0).bucketSize[1] == 32);
    CHECK(o.frames.at(0).eyeSplits == 0);
}

TEST_CASE("vendor options and attributes are one warning each; PRMan's known ones are honoured",
          "[render][rib]") {
    std::string log;
    std::vector<FramePrimitive> prims;
    int errors = parseFrames(
        "Option \"render\" \"integer steps\" [2]\n"
        "Option \"limits\" \"use_hierarchy\" [1]\n"
        "Option \"render\" \"steps\" [3] \"bucketorder\" [\"spiral\"]\n"
        "Option \"user\" \"string pass\" [\"beauty\"]\n"
        "WorldBegin\n"
        "Attribute \"render\" \"casts_shadows\" \"opaque\"\n"
        "Attribute \"cull\" \"backfacing\" [0] \"hidden\" [0]\n"
        "Attribute \"bound\" \"displacement\" [0.5]\n"
        "Attribute \"user\" \"float lod\" [2]\n"
        "GeometricRepresentation \"primvars\"\n"
        "Sphere 1 -1 1 360\n"
        "AttributeBegin\n"
        "  Attribute \"visibility\" \"int diffuse\" [0] \"int specular\" [0] \"int camera\" [0]\n"
        "  Attribute \"render\" \"casts_shadows\" \"none\"\n"
        "  Sphere 1 -1 1 360\n"
        "AttributeEnd\n"
        "AttributeBegin\n"
        "  Attribute \"visibility\" \"diffuse\" [0] \"photon\" [0]\n"
        "  Sphere 1 -1 1 360\n"
        "AttributeEnd\n"
        "WorldEnd\n",
        [&](FrameScene& f, Diagnostics&) { prims = f.primitives; }, log);
    CHECK(errors == 0);
    CHECK(log == "test.rib:1:1: warning: Option: \"render\" \"steps\" is not supported by this "
                 "renderer; ignored\n"
                 "test.rib:2:1: warning: Option: \"limits\" \"use_hierarchy\" is not supported by "
                 "this renderer; ignored\n"
                 "test.rib:3:1: warning: Option: \"render\" \"bucketorder\" is not supported by "
                 "this renderer; ignored\n"
                 "test.rib:6:1: warning: Attribute: \"render\" \"casts_shadows\" is not supported "
                 "by this renderer; ignored\n"
                 "test.rib:10:1: warning: GeometricRepresentation: not supported by this "
                 "renderer; ignored\n");
    REQUIRE(prims.size() == 3);
    // "bound" "displacement" is "displacementbound" "sphere".
    CHECK(prims[0].context->attrs->displacementBound == 0.5f);
    CHECK(prims[0].context->attrs->visibleToTrace);
    // Invisible to diffuse and specular rays: out of the trace scene.
    CHECK_FALSE(prims[1].context->attrs->visibleToTrace);
    CHECK_FALSE(prims[1].context->attrs->visibleToCamera);
    // Still seen by specular rays: kept (the trace scene has one kind of ray visibility).
    CHECK(prims[2].context->attrs->visibleToTrace);
}

TEST_CASE("shaders beside the RIB file come before the shipped library; REYES_SHADER_PATH",
          "[render][rib]") {
    TempDir shot("rib_shaders"), lib("rib_shaderlib");
    shot.write("glow.sl", flatShader("glow", "1, 0, 0"));
    shot.write("matte.sl", flatShader("matte", "0, 1, 0"));  // in place of the shipped matte
    lib.write("tint.sl", flatShader("tint", "0, 0, 1"));
    // Left half glow, right half matte, a strip of tint across the middle.
    const std::string rib = shot.write(
        "shot.rib", orthoCamera(8, 1) +
                        "WorldBegin\nSurface \"glow\"\nPolygon \"P\" [-1 -1 0  0 -1 0  0 1 0  -1 1 0]\n"
                        "Surface \"matte\"\nPolygon \"P\" [0 -1 0  1 -1 0  1 1 0  0 1 0]\n"
                        "Surface \"tint\"\nPolygon \"P\" [-1 -0.25 -1  1 -0.25 -1  1 0.25 -1  -1 0.25 -1]\n"
                        "WorldEnd\n");
    auto rgb = [](const Rendered& r, int x, int y) {
        return Vec3(r.channel(0, x, y, kR), r.channel(0, x, y, kG), r.channel(0, x, y, kB));
    };
    {
        // By default: the RIB's folder and the working directory, then the shipped library.
        Rendered r = renderFile(rib);
        CHECK(r.errors == 1);  // tint is nowhere on the default path
        CHECK(r.diagnostics.find("shader \"tint\" not found") != std::string::npos);
        CHECK(rgb(r, 1, 0) == Vec3(1, 0, 0));
        CHECK(rgb(r, 6, 0) == Vec3(0, 1, 0));
    }
    {
        // '&' is the default path.
        ScopedEnv env("REYES_SHADER_PATH", lib.path.string() + ":&");
        Rendered r = renderFile(rib);
        INFO(r.diagnostics);
        CHECK(r.errors == 0);
        CHECK(rgb(r, 1, 0) == Vec3(1, 0, 0));
        CHECK(rgb(r, 6, 0) == Vec3(0, 1, 0));
        CHECK(rgb(r, 1, 4) == Vec3(0, 0, 1));
    }
    {
        // '@' alone is the shipped library: the shot's own folder is no longer searched.
        ScopedEnv env("REYES_SHADER_PATH", lib.path.string() + ":@");
        Rendered r = renderFile(rib);
        CHECK(r.errors == 1);
        CHECK(r.diagnostics.find("shader \"glow\" not found") != std::string::npos);
        CHECK(rgb(r, 1, 4) == Vec3(0, 0, 1));
        CHECK(rgb(r, 6, 0).g < 1);  // the shipped matte
    }
}

TEST_CASE("REYES_TEXTURE_PATH starts the texture search path; relative folders also from the RIB's",
          "[render][rib]") {
    TempDir shot("rib_textures");
    const std::string rib = shot.write("shot.rib", "WorldBegin\nWorldEnd\n"
                                                   "Option \"searchpath\" \"texture\" [\"maps:&\"]\n"
                                                   "WorldBegin\nWorldEnd\n");
    std::vector<std::string> paths;
    auto collect = [&] {
        paths.clear();
        std::ostringstream text;
        Diagnostics diag(&text);
        SceneBuilder builder(diag, [&](FrameScene& f) { paths.push_back(f.options.texturePath); });
        RibParser parser(builder, diag);
        parser.parseFile(rib);
        parser.finish();
    };
    collect();
    const std::string dir = shot.path.string();
    CHECK(paths == std::vector<std::string>{".:" + dir, "maps:" + dir + "/maps:.:" + dir});
    ScopedEnv env("REYES_TEXTURE_PATH", "/srv/maps:&");
    collect();
    CHECK(paths == std::vector<std::string>{"/srv/maps:.:" + dir,
                                            "maps:" + dir + "/maps:/srv/maps:.:" + dir});
}

TEST_CASE("objects defined outside a frame are instanced in every frame; others end with their block",
          "[render][rib]") {
    // Houdini writes its instanced geometry once, before the first frame.
    const std::string frame = "WorldBegin\nObjectInstance \"box\"\nTranslate 1 0 0\n"
                              "ObjectInstance \"box\"\nWorldEnd\n";
    std::vector<size_t> prims;
    std::string log;
    int errors = parseFrames(
        "ObjectBegin \"box\"\nPolygon \"P\" [0 0 0 1 0 0 1 1 0 0 1 0]\n"
        "Polygon \"P\" [0 0 1 1 0 1 1 1 1 0 1 1]\nObjectEnd\n"
        "FrameBegin 1\n" + frame + "FrameEnd\n"
        "FrameBegin 2\nObjectBegin \"ball\"\nSphere 1 -1 1 360\nObjectEnd\n" + frame +
        "WorldBegin\nObjectInstance \"ball\"\nObjectBegin \"disk\"\nDisk 0 1 360\nObjectEnd\n"
        "ObjectInstance \"disk\"\nWorldEnd\nFrameEnd\n"
        "FrameBegin 3\n" + frame + "WorldBegin\nObjectInstance \"ball\"\nWorldEnd\n"
        "WorldBegin\nObjectInstance \"disk\"\nWorldEnd\nFrameEnd\n",
        [&](FrameScene& f, Diagnostics&) { prims.push_back(f.primitives.size()); }, log);
    CHECK(prims == std::vector<size_t>{4, 4, 2, 4, 0, 0});
    CHECK(errors == 2);
    CHECK(log == "test.rib:36:1: error: ObjectInstance: no object has the handle \"ball\"\n"
                 "test.rib:39:1: error: ObjectInstance: no object has the handle \"disk\"\n");
}

namespace {

// Renders `rib` keeping only the frames `keep` accepts (as --frames does); every frame's image.
Rendered renderFrames(const std::string& rib, std::function<bool(int)> keep) {
    ParserOptions po;
    po.frameFilter = std::move(keep);
    return renderParsed(po, [&](RibParser& parser) { parser.parseString(rib, "shot.rib"); });
}

}  // namespace

TEST_CASE("a frame's image does not depend on the frames rendered before it", "[render][rib][icache]") {
    // Issue 20: the box with a cube moving through it, indirect light from a call with its own
    // "maxerror" (a cache of its own); each frame alone must be the frame of the whole shot.
    TempDir dir("rib_frames");
    const std::string shaders = shaderPath(dir);
    std::string rib = "Option \"searchpath\" \"shader\" [\"" + shaders + ":@\"]\n"
                      "Format 24 24 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [45]\n"
                      "Translate 0 0 3\n";
    for (int f = 1; f <= 4; ++f) {
        char cube[512];
        std::snprintf(cube, sizeof cube,
                      "AttributeBegin\nTranslate %g -0.7 0\nColor [0.9 0.7 0.2]\n"
                      "Polygon \"P\" [-0.3 0.3 -0.3  0.3 0.3 -0.3  0.3 0.3 0.3  -0.3 0.3 0.3]\n"
                      "Polygon \"P\" [-0.3 -0.3 -0.3  -0.3 0.3 -0.3  -0.3 0.3 0.3  -0.3 -0.3 0.3]\n"
                      "Polygon \"P\" [0.3 -0.3 -0.3  0.3 0.3 -0.3  0.3 0.3 0.3  0.3 -0.3 0.3]\n"
                      "Polygon \"P\" [-0.3 -0.3 -0.3  0.3 -0.3 -0.3  0.3 0.3 -0.3  -0.3 0.3 -0.3]\n"
                      "AttributeEnd\n",
                      -0.6 + 0.4 * (f - 1));
        rib += "FrameBegin " + std::to_string(f) +
               "\nWorldBegin\n"
               "LightSource \"pointlight\" 1 \"from\" [0.3 0.8 -0.2] \"intensity\" [0.6] "
               "\"shadowname\" [\"raytrace\"]\n"
               "Surface \"indirectonly\" \"samples\" [64] \"maxerror\" [0.3]\n" +
               boxWalls() + cube + "WorldEnd\nFrameEnd\n";
    }
    Rendered whole = renderFrames(rib, [](int) { return true; });
    INFO(whole.diagnostics);
    REQUIRE(whole.errors == 0);
    REQUIRE(whole.frames.size() == 4);
    CHECK(whole.sum(kR, 1) > 0);  // there is indirect light
    for (int f = 1; f <= 4; ++f) {
        Rendered alone = renderFrames(rib, [f](int n) { return n == f; });
        REQUIRE(alone.frames.size() == 1);
        INFO("frame " << f);
        double worst = 0;
        for (int c : {kR, kG, kB}) {
            const FrameBuffer& a = alone.frames[0];
            const FrameBuffer& w = whole.frames[size_t(f - 1)];
            for (int y = 0; y < a.height(); ++y)
                for (int x = 0; x < a.width(); ++x)
                    worst = std::max(worst, double(std::fabs(a.pixel(x, y)[c] - w.pixel(x, y)[c])));
        }
        CHECK(worst == 0);
    }
}
