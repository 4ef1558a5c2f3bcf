// One test per request family: what the parser makes of each RIB form. Most checks read the
// normalised RIB the writer prints, which shows every argument and parameter as parsed.
#include <catch2/catch.hpp>
#include <cfloat>

#include "testing.h"

using namespace reyes;
using namespace reyes::test;

namespace {

// Normalised RIB of `rib` read as a filter (no validation) with indentation removed.
std::string cat(const std::string& rib) {
    std::string out = catrib(rib);
    std::string flat;
    bool lineStart = true;
    for (char c : out) {
        if (lineStart && c == ' ') continue;
        lineStart = c == '\n';
        flat += c;
    }
    return flat;
}

}  // namespace

TEST_CASE("every request the Ri interface knows parses from a RIB made from its signature",
          "[parser]") {
    // Build "Name arg arg ... "tok" [1]" for each request from its signature alone.
    for (const RequestSpec& spec : allRequests()) {
        // Comments reach targets as ArchiveRecord; RIB has no request of that name.
        if (spec.name == std::string("ArchiveRecord")) {
            CHECK(parseRib("ArchiveRecord \"comment\" \"x\"\n", rawOptions()).errors == 1);
            continue;
        }
        std::string rib = spec.name;
        for (ArgKind k : spec.args) {
            switch (k) {
                case ArgKind::Float: rib += " 1.5"; break;
                case ArgKind::Int: rib += " 2"; break;
                case ArgKind::String: rib += " \"s\""; break;
                case ArgKind::FloatArray: rib += " [1 2 3]"; break;
                case ArgKind::IntArray: rib += " [4 5]"; break;
                case ArgKind::StringArray: rib += " [\"a\" \"b\"]"; break;
                case ArgKind::Matrix: rib += " [1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1]"; break;
                case ArgKind::Bound: rib += " [0 1 0 1 0 1]"; break;
                case ArgKind::Handle: rib += " \"h\""; break;
                case ArgKind::Basis: rib += " \"bezier\""; break;
            }
        }
        if (spec.hasParams) rib += " \"uniform float tok\" [1]";
        if (rib == "Declare \"s\" \"s\"") rib = "Declare \"s\" \"float\"";  // needs a type
        if (rib == "ErrorHandler \"s\"") rib = "ErrorHandler \"print\"";  // needs a handler
        rib += "\n";
        INFO(rib);
        Parsed p = parseRib(rib, rawOptions());
        CHECK(p.errors == 0);
        REQUIRE(p.calls.size() == 1);
        CHECK(p.calls[0].name == spec.name);
        CHECK(p.calls[0].args.size() == spec.args.size());
        if (spec.hasParams) {
            REQUIRE(p.calls[0].params.size() == 1);
            CHECK(p.calls[0].params.items[0].floats == std::vector<float>{1});
        }
    }
}

TEST_CASE("the table holds every request of RISpec 3.2 and the common PRMan-era ones",
          "[parser]") {
    const char* names[] = {
        "version", "Declare", "FrameBegin", "FrameEnd", "WorldBegin", "WorldEnd", "Format",
        "FrameAspectRatio", "ScreenWindow", "CropWindow", "Projection", "Clipping",
        "ClippingPlane", "DepthOfField", "Shutter", "PixelVariance", "PixelSamples",
        "PixelFilter", "Exposure", "Imager", "Quantize", "Display", "Hider", "ColorSamples",
        "RelativeDetail", "Option", "AttributeBegin", "AttributeEnd", "Color", "Opacity",
        "TextureCoordinates", "LightSource", "AreaLightSource", "Illuminate", "Surface",
        "Displacement", "Atmosphere", "Interior", "Exterior", "Deformation", "ShadingRate",
        "ShadingInterpolation", "Matte", "Bound", "Detail", "DetailRange",
        "GeometricApproximation", "Orientation", "ReverseOrientation", "Sides", "Identity",
        "Transform", "ConcatTransform", "Perspective", "Translate", "Rotate", "Scale", "Skew",
        "CoordinateSystem", "CoordSysTransform", "TransformBegin", "TransformEnd", "Attribute",
        "Polygon", "GeneralPolygon", "PointsPolygons", "PointsGeneralPolygons", "Basis", "Patch",
        "PatchMesh", "NuPatch", "TrimCurve", "SubdivisionMesh", "Sphere", "Cone", "Cylinder",
        "Hyperboloid", "Paraboloid", "Disk", "Torus", "Points", "Curves", "Blobby", "Procedural",
        "Geometry", "SolidBegin", "SolidEnd", "ObjectBegin", "ObjectEnd", "ObjectInstance",
        "MotionBegin", "MotionEnd", "MakeTexture", "MakeBump", "MakeLatLongEnvironment",
        "MakeCubeFaceEnvironment", "MakeShadow", "ErrorHandler", "ReadArchive",
        // PRMan-era
        "DisplayChannel", "Camera", "Resource", "ResourceBegin", "ResourceEnd", "IfBegin",
        "ElseIf", "Else", "IfEnd", "ArchiveBegin", "ArchiveEnd", "Shader",
        "ScopedCoordinateSystem", "HierarchicalSubdivisionMesh", "MakeOcclusion", "System"};
    for (const char* n : names) {
        INFO(n);
        CHECK(findRequest(n) != nullptr);
    }
}

TEST_CASE("options", "[parser][options]") {
    CHECK(cat("Format 640 480 1") == "Format 640 480 1\n");
    CHECK(cat("FrameAspectRatio 1.5") == "FrameAspectRatio 1.5\n");
    CHECK(cat("ScreenWindow -1 1 -.75 .75") == "ScreenWindow -1 1 -0.75 0.75\n");
    CHECK(cat("ScreenWindow [-1 1 -.75 .75]") == "ScreenWindow -1 1 -0.75 0.75\n");
    CHECK(cat("CropWindow 0 .5 0 1") == "CropWindow 0 0.5 0 1\n");
    CHECK(cat("Projection \"perspective\" \"fov\" 30") ==
          "Projection \"perspective\" \"fov\" [30]\n");
    CHECK(cat("Projection \"orthographic\"") == "Projection \"orthographic\"\n");
    CHECK(cat("Clipping .1 1e4") == "Clipping 0.1 10000\n");
    CHECK(cat("ClippingPlane 0 0 1 0 0 -1") == "ClippingPlane 0 0 1 0 0 -1\n");
    CHECK(cat("DepthOfField 2.8 .05 3") == "DepthOfField 2.8 0.05 3\n");
    CHECK(cat("Shutter 0 .5") == "Shutter 0 0.5\n");
    CHECK(cat("PixelVariance .01") == "PixelVariance 0.01\n");
    CHECK(cat("PixelSamples 4 4") == "PixelSamples 4 4\n");
    CHECK(cat("PixelFilter \"gaussian\" 2 2") == "PixelFilter \"gaussian\" 2 2\n");
    CHECK(cat("Exposure 1 2.2") == "Exposure 1 2.2\n");
    CHECK(cat("Imager \"background\" \"color background\" [0 0 1]") ==
          "Imager \"background\" \"uniform color background\" [0 0 1]\n");
    CHECK(cat("Quantize \"rgba\" 255 0 255 .5") == "Quantize \"rgba\" 255 0 255 0.5\n");
    CHECK(cat("Display \"out.#4f.exr\" \"openexr\" \"rgba\" \"string compression\" \"zip\"") ==
          "Display \"out.#4f.exr\" \"openexr\" \"rgba\" \"uniform string compression\" [\"zip\"]\n");
    CHECK(cat("Display \"+diffuse.exr\" \"openexr\" \"color diffuse\"") ==
          "Display \"+diffuse.exr\" \"openexr\" \"color diffuse\"\n");
    CHECK(cat("DisplayChannel \"varying color Ci\" \"filter\" \"box\"") ==
          "DisplayChannel \"varying color Ci\" \"filter\" [\"box\"]\n");
    CHECK(cat("Hider \"hidden\" \"jitter\" 1 \"depthfilter\" \"min\"") ==
          "Hider \"hidden\" \"jitter\" [1] \"depthfilter\" [\"min\"]\n");
    CHECK(cat("ColorSamples [1 0 0 0 1 0 0 0 1] [1 0 0 0 1 0 0 0 1]") ==
          "ColorSamples [1 0 0 0 1 0 0 0 1] [1 0 0 0 1 0 0 0 1]\n");
    CHECK(cat("RelativeDetail .5") == "RelativeDetail 0.5\n");
    CHECK(cat("Option \"limits\" \"bucketsize\" [32 32] \"gridsize\" 256") ==
          "Option \"limits\" \"bucketsize\" [32 32] \"gridsize\" [256]\n");
    CHECK(cat("Camera \"world\" \"float[2] shutteropening\" [0 1]") ==
          "Camera \"world\" \"uniform float[2] shutteropening\" [0 1]\n");
}

TEST_CASE("DepthOfField without arguments is a pinhole camera", "[parser][options]") {
    Parsed p = parseRib("DepthOfField\n", rawOptions());
    REQUIRE(p.calls.size() == 1);
    CHECK(p.calls[0].args[0].f == FLT_MAX);
    CHECK(p.calls[0].args[2].f == FLT_MAX);
    CHECK(cat("DepthOfField") == "DepthOfField\n");
}

TEST_CASE("attributes", "[parser][attributes]") {
    CHECK(cat("Color [.2 .3 .4]") == "Color [0.2 0.3 0.4]\n");
    CHECK(cat("Color .2 .3 .4") == "Color [0.2 0.3 0.4]\n");
    CHECK(cat("Opacity [1 1 1]") == "Opacity [1 1 1]\n");
    CHECK(cat("TextureCoordinates 0 0 1 0 0 1 1 1") == "TextureCoordinates 0 0 1 0 0 1 1 1\n");
    CHECK(cat("LightSource \"spotlight\" 3 \"coneangle\" .5") ==
          "LightSource \"spotlight\" 3 \"coneangle\" [0.5]\n");
    CHECK(cat("LightSource \"spotlight\" \"key\" \"intensity\" 2") ==
          "LightSource \"spotlight\" \"key\" \"intensity\" [2]\n");
    CHECK(cat("AreaLightSource \"arealight\" 1") == "AreaLightSource \"arealight\" 1\n");
    CHECK(cat("Illuminate 3 0") == "Illuminate 3 0\n");
    CHECK(cat("Illuminate \"key\" 1") == "Illuminate \"key\" 1\n");
    CHECK(cat("Surface \"plastic\" \"Ks\" .5 \"roughness\" [.1]") ==
          "Surface \"plastic\" \"Ks\" [0.5] \"roughness\" [0.1]\n");
    CHECK(cat("Displacement \"bumpy\" \"amplitude\" 2") ==
          "Displacement \"bumpy\" \"amplitude\" [2]\n");
    CHECK(cat("Atmosphere \"fog\"") == "Atmosphere \"fog\"\n");
    CHECK(cat("Interior \"fog\"") == "Interior \"fog\"\n");
    CHECK(cat("Exterior \"fog\"") == "Exterior \"fog\"\n");
    CHECK(cat("Deformation \"twist\"") == "Deformation \"twist\"\n");
    CHECK(cat("Shader \"noise\" \"n1\" \"float freq\" 4") ==
          "Shader \"noise\" \"n1\" \"uniform float freq\" [4]\n");
    CHECK(cat("ShadingRate .25") == "ShadingRate 0.25\n");
    CHECK(cat("ShadingInterpolation \"smooth\"") == "ShadingInterpolation \"smooth\"\n");
    CHECK(cat("Matte 1") == "Matte 1\n");
    CHECK(cat("Bound 0 1 0 1 0 1") == "Bound [0 1 0 1 0 1]\n");
    CHECK(cat("Bound [0 1 0 1 0 1]") == "Bound [0 1 0 1 0 1]\n");
    CHECK(cat("Detail [-1 1 -1 1 -1 1]") == "Detail [-1 1 -1 1 -1 1]\n");
    CHECK(cat("DetailRange 0 0 10 20") == "DetailRange 0 0 10 20\n");
    CHECK(cat("GeometricApproximation \"flatness\" 2.5") ==
          "GeometricApproximation \"flatness\" 2.5\n");
    CHECK(cat("Orientation \"rh\"") == "Orientation \"rh\"\n");
    CHECK(cat("ReverseOrientation") == "ReverseOrientation\n");
    CHECK(cat("Sides 2") == "Sides 2\n");
    CHECK(cat("Attribute \"identifier\" \"name\" \"ball\"") ==
          "Attribute \"identifier\" \"name\" [\"ball\"]\n");
    CHECK(cat("Attribute \"displacementbound\" \"sphere\" .5 \"coordinatesystem\" \"object\"") ==
          "Attribute \"displacementbound\" \"sphere\" [0.5] \"coordinatesystem\" [\"object\"]\n");
    CHECK(cat("Resource \"a\" \"attributes\" \"string operation\" \"save\"") ==
          "Resource \"a\" \"attributes\" \"uniform string operation\" [\"save\"]\n");
    CHECK(cat("ResourceBegin ResourceEnd") == "ResourceBegin\nResourceEnd\n");
}

TEST_CASE("light handles keep their RIB form", "[parser][attributes]") {
    Parsed p = parseRib("LightSource \"pointlight\" 7\nLightSource \"pointlight\" \"rim\"\n",
                        rawOptions());
    REQUIRE(p.calls.size() == 2);
    CHECK(p.calls[0].args[1].s == "7");
    CHECK(p.calls[0].args[1].numeric);
    CHECK(p.calls[1].args[1].s == "rim");
    CHECK_FALSE(p.calls[1].args[1].numeric);
}

TEST_CASE("transformations", "[parser][transforms]") {
    CHECK(cat("Identity") == "Identity\n");
    CHECK(cat("Transform [1 0 0 0 0 1 0 0 0 0 1 0 0 0 5 1]") ==
          "Transform [1 0 0 0 0 1 0 0 0 0 1 0 0 0 5 1]\n");
    CHECK(cat("ConcatTransform [2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1]") ==
          "ConcatTransform [2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1]\n");
    CHECK(cat("Perspective 45") == "Perspective 45\n");
    CHECK(cat("Translate 1 2 3") == "Translate 1 2 3\n");
    CHECK(cat("Rotate 90 0 1 0") == "Rotate 90 0 1 0\n");
    CHECK(cat("Scale 1 1 -1") == "Scale 1 1 -1\n");
    CHECK(cat("Skew 45 0 1 0 1 0 0") == "Skew 45 0 1 0 1 0 0\n");
    CHECK(cat("CoordinateSystem \"lamp\"") == "CoordinateSystem \"lamp\"\n");
    CHECK(cat("ScopedCoordinateSystem \"s\"") == "ScopedCoordinateSystem \"s\"\n");
    CHECK(cat("CoordSysTransform \"lamp\"") == "CoordSysTransform \"lamp\"\n");
    CHECK(cat("TransformBegin TransformEnd") == "TransformBegin\nTransformEnd\n");
}

TEST_CASE("polygons", "[parser][geometry]") {
    CHECK(cat("Polygon \"P\" [0 0 0 1 0 0 1 1 0]") == "Polygon \"P\" [0 0 0 1 0 0 1 1 0]\n");
    CHECK(cat("GeneralPolygon [4 3] \"P\" [0 0 0 1 0 0 1 1 0 0 1 0 .2 .2 0 .5 .2 0 .5 .5 0]") ==
          "GeneralPolygon [4 3] \"P\" [0 0 0 1 0 0 1 1 0 0 1 0 0.2 0.2 0 0.5 0.2 0 0.5 0.5 0]\n");
    CHECK(cat("PointsPolygons [3] [0 1 2] \"P\" [0 0 0 1 0 0 0 1 0] \"N\" [0 0 1 0 0 1 0 0 1]") ==
          "PointsPolygons [3] [0 1 2] \"P\" [0 0 0 1 0 0 0 1 0] \"N\" [0 0 1 0 0 1 0 0 1]\n");
    CHECK(cat("PointsGeneralPolygons [1] [3] [0 1 2] \"P\" [0 0 0 1 0 0 0 1 0]") ==
          "PointsGeneralPolygons [1] [3] [0 1 2] \"P\" [0 0 0 1 0 0 0 1 0]\n");
}

TEST_CASE("patches, bases and NURBS", "[parser][geometry]") {
    CHECK(cat("Basis \"bezier\" 3 \"b-spline\" 1") == "Basis \"bezier\" 3 \"b-spline\" 1\n");
    CHECK(cat("Basis [1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1] 1 \"power\" 4") ==
          "Basis [1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1] 1 \"power\" 4\n");
    CHECK(cat("Patch \"bilinear\" \"P\" [0 0 0 1 0 0 0 1 0 1 1 0]") ==
          "Patch \"bilinear\" \"P\" [0 0 0 1 0 0 0 1 0 1 1 0]\n");
    CHECK(cat("PatchMesh \"bilinear\" 2 \"nonperiodic\" 2 \"periodic\" \"Pz\" [0 1 2 3]") ==
          "PatchMesh \"bilinear\" 2 \"nonperiodic\" 2 \"periodic\" \"Pz\" [0 1 2 3]\n");
    CHECK(cat("NuPatch 2 2 [0 0 1 1] 0 1 2 2 [0 0 1 1] 0 1 \"Pw\" [0 0 0 1 1 0 0 1 0 1 0 1 1 1 0 1]") ==
          "NuPatch 2 2 [0 0 1 1] 0 1 2 2 [0 0 1 1] 0 1 \"Pw\" [0 0 0 1 1 0 0 1 0 1 0 1 1 1 0 1]\n");
    CHECK(cat("TrimCurve [1] [2] [0 0 1 1] [0] [1] [2] [0 1] [0 1] [1 1]") ==
          "TrimCurve [1] [2] [0 0 1 1] [0] [1] [2] [0 1] [0 1] [1 1]\n");
}

TEST_CASE("subdivision meshes, with and without tags", "[parser][geometry]") {
    CHECK(cat("SubdivisionMesh \"catmull-clark\" [4] [0 1 2 3] [\"crease\" \"interpolateboundary\"]"
              " [2 1 0 0] [0 1] [2.5] \"P\" [0 0 0 1 0 0 1 1 0 0 1 0]") ==
          "SubdivisionMesh \"catmull-clark\" [4] [0 1 2 3] [\"crease\" \"interpolateboundary\"] "
          "[2 1 0 0] [0 1] [2.5] \"P\" [0 0 0 1 0 0 1 1 0 0 1 0]\n");
    Parsed p = parseRib("SubdivisionMesh \"loop\" [3] [0 1 2] \"P\" [0 0 0 1 0 0 0 1 0]\n",
                        rawOptions());
    REQUIRE(p.calls.size() == 1);
    CHECK(p.calls[0].args[3].strings.empty());
    CHECK(p.calls[0].params.items[0].name == "P");
    CHECK(cat("HierarchicalSubdivisionMesh \"catmull-clark\" [4] [0 1 2 3] [\"creasemethod\"] "
              "[0 0 1] [] [] [\"chaikin\"] \"P\" [0 0 0 1 0 0 1 1 0 0 1 0]") ==
          "HierarchicalSubdivisionMesh \"catmull-clark\" [4] [0 1 2 3] [\"creasemethod\"] "
          "[0 0 1] [] [] [\"chaikin\"] \"P\" [0 0 0 1 0 0 1 1 0 0 1 0]\n");
}

TEST_CASE("quadrics, in loose and bracketed forms", "[parser][geometry]") {
    CHECK(cat("Sphere 1 -1 1 360") == "Sphere 1 -1 1 360\n");
    CHECK(cat("Sphere [1 -1 1 360]") == "Sphere 1 -1 1 360\n");
    CHECK(cat("Cone 2 1 360") == "Cone 2 1 360\n");
    CHECK(cat("Cylinder 1 0 2 180") == "Cylinder 1 0 2 180\n");
    CHECK(cat("Hyperboloid 1 0 0 0 1 1 360") == "Hyperboloid 1 0 0 0 1 1 360\n");
    CHECK(cat("Hyperboloid [1 0 0 0 1 1 360]") == "Hyperboloid 1 0 0 0 1 1 360\n");
    CHECK(cat("Paraboloid 1 0 1 360") == "Paraboloid 1 0 1 360\n");
    CHECK(cat("Disk 0 1 360") == "Disk 0 1 360\n");
    CHECK(cat("Torus 1 .25 0 360 360 \"Cs\" [1 0 0 0 1 0 0 0 1 1 1 1]") ==
          "Torus 1 0.25 0 360 360 \"Cs\" [1 0 0 0 1 0 0 0 1 1 1 1]\n");
}

TEST_CASE("points, curves, blobbies, procedurals and Geometry", "[parser][geometry]") {
    CHECK(cat("Points \"P\" [0 0 0 1 1 1] \"constantwidth\" .1") ==
          "Points \"P\" [0 0 0 1 1 1] \"constantwidth\" [0.1]\n");
    CHECK(cat("Curves \"linear\" [2] \"nonperiodic\" \"P\" [0 0 0 1 1 1] \"width\" [.1 .2]") ==
          "Curves \"linear\" [2] \"nonperiodic\" \"P\" [0 0 0 1 1 1] \"width\" [0.1 0.2]\n");
    CHECK(cat("Blobby 1 [1001 0 0] [1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1] [] ") ==
          "Blobby 1 [1001 0 0] [1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1] []\n");
    CHECK(cat("Procedural \"DelayedReadArchive\" [\"a.rib\"] [-1 1 -1 1 -1 1]") ==
          "Procedural \"DelayedReadArchive\" [\"a.rib\"] [-1 1 -1 1 -1 1]\n");
    CHECK(cat("Procedural \"RunProgram\" [\"gen.py\" \"3\"] [0 1 0 1 0 1]") ==
          "Procedural \"RunProgram\" [\"gen.py\" \"3\"] [0 1 0 1 0 1]\n");
    CHECK(cat("Geometry \"teapot\"") == "Geometry \"teapot\"\n");
}

TEST_CASE("block structure requests", "[parser][blocks]") {
    CHECK(cat("FrameBegin 3 WorldBegin AttributeBegin AttributeEnd WorldEnd FrameEnd") ==
          "FrameBegin 3\nWorldBegin\nAttributeBegin\nAttributeEnd\nWorldEnd\nFrameEnd\n");
    CHECK(cat("SolidBegin \"union\" SolidEnd") == "SolidBegin \"union\"\nSolidEnd\n");
    CHECK(cat("ObjectBegin 1 ObjectEnd ObjectInstance 1") ==
          "ObjectBegin 1\nObjectEnd\nObjectInstance 1\n");
    CHECK(cat("ObjectBegin \"tree\" ObjectEnd ObjectInstance \"tree\"") ==
          "ObjectBegin \"tree\"\nObjectEnd\nObjectInstance \"tree\"\n");
    CHECK(cat("MotionBegin [0 .5 1] MotionEnd") == "MotionBegin [0 0.5 1]\nMotionEnd\n");
    CHECK(cat("MotionBegin 0 1 MotionEnd") == "MotionBegin [0 1]\nMotionEnd\n");
}

TEST_CASE("texture making requests", "[parser][textures]") {
    CHECK(cat("MakeTexture \"a.tif\" \"a.tex\" \"periodic\" \"clamp\" \"gaussian\" 2 2") ==
          "MakeTexture \"a.tif\" \"a.tex\" \"periodic\" \"clamp\" \"gaussian\" 2 2\n");
    CHECK(cat("MakeBump \"b.tif\" \"b.tex\" \"black\" \"black\" \"box\" 1 1") ==
          "MakeBump \"b.tif\" \"b.tex\" \"black\" \"black\" \"box\" 1 1\n");
    CHECK(cat("MakeLatLongEnvironment \"e.tif\" \"e.env\" \"gaussian\" 2 2") ==
          "MakeLatLongEnvironment \"e.tif\" \"e.env\" \"gaussian\" 2 2\n");
    CHECK(cat("MakeCubeFaceEnvironment \"px\" \"nx\" \"py\" \"ny\" \"pz\" \"nz\" \"c.env\" 95 "
              "\"box\" 1 1") ==
          "MakeCubeFaceEnvironment \"px\" \"nx\" \"py\" \"ny\" \"pz\" \"nz\" \"c.env\" 95 "
          "\"box\" 1 1\n");
    CHECK(cat("MakeShadow \"z.zfile\" \"s.shad\"") == "MakeShadow \"z.zfile\" \"s.shad\"\n");
    CHECK(cat("MakeOcclusion [\"a.z\" \"b.z\"] \"o.tex\"") ==
          "MakeOcclusion [\"a.z\" \"b.z\"] \"o.tex\"\n");
}

TEST_CASE("version, comments, ErrorHandler, archives and System", "[parser][misc]") {
    CHECK(cat("version 3.04") == "version 3.04\n");
    CHECK(cat("##RenderMan RIB\n# plain\nSphere 1 -1 1 360 # trailing\n") ==
          "##RenderMan RIB\n# plain\nSphere 1 -1 1 360\n# trailing\n");
    CHECK(cat("ErrorHandler \"print\"") == "ErrorHandler \"print\"\n");
    CHECK(cat("ReadArchive \"a.rib\"") == "ReadArchive \"a.rib\"\n");
    CHECK(cat("ArchiveBegin \"x\" Sphere 1 -1 1 360 ArchiveEnd") ==
          "ArchiveBegin \"x\"\nSphere 1 -1 1 360\nArchiveEnd\n");
    CHECK(cat("System \"echo hi\"") == "System \"echo hi\"\n");
    CHECK(cat("IfBegin \"$Frame == 1\" ElseIf \"1\" Else IfEnd") ==
          "IfBegin \"$Frame == 1\"\nElseIf \"1\"\nElse\nIfEnd\n");
}

TEST_CASE("parameter lists: declared, inline, predeclared, single and array values",
          "[parser][params]") {
    Parsed p = parseRib(
        "Declare \"mycolor\" \"varying color\"\n"
        "Declare \"names\" \"string[2]\"\n"
        "Surface \"x\" \"mycolor\" [1 0 0] \"names\" [\"a\" \"b\"] \"uniform float[2] uv\" [.5 .25]"
        " \"Kd\" 1 \"constant integer flags\" 3 \"matrix m\" [1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1]"
        " \"undeclared\" \"text\" \"loose\" [1 2]\n",
        rawOptions());
    REQUIRE(p.calls.size() == 3);
    const ParamList& params = p.calls[2].params;
    REQUIRE(params.size() == 8);
    const Param* c = params.find("mycolor");
    REQUIRE(c);
    CHECK(c->decl.storage == StorageClass::Varying);
    CHECK(c->decl.type == ParamType::Color);
    CHECK_FALSE(c->inlineDecl);
    const Param* names = params.find("names");
    REQUIRE(names);
    CHECK(names->decl.arraySize == 2);
    CHECK(names->strings == std::vector<std::string>{"a", "b"});
    const Param* uv = params.find("uv");
    REQUIRE(uv);
    CHECK(uv->inlineDecl);
    CHECK(uv->decl.str() == "uniform float[2]");
    CHECK(uv->floats == std::vector<float>{.5f, .25f});
    CHECK(params.find("Kd")->floats == std::vector<float>{1});
    CHECK(params.find("flags")->ints == std::vector<int>{3});
    CHECK(params.find("flags")->decl.storage == StorageClass::Constant);
    CHECK(params.find("m")->floats.size() == 16);
    // Shader parameters need no declaration: the shader has one.
    CHECK_FALSE(params.find("undeclared")->typed);
    CHECK(params.find("undeclared")->strings == std::vector<std::string>{"text"});
    CHECK(params.find("loose")->floats == std::vector<float>{1, 2});
}

TEST_CASE("inline declarations of every class and type", "[parser][params]") {
    struct Case {
        const char* text;
        StorageClass storage;
        ParamType type;
        int size;
    };
    Case cases[] = {
        {"constant float a", StorageClass::Constant, ParamType::Float, 1},
        {"uniform integer a", StorageClass::Uniform, ParamType::Integer, 1},
        {"varying int a", StorageClass::Varying, ParamType::Integer, 1},
        {"vertex point a", StorageClass::Vertex, ParamType::Point, 1},
        {"facevarying normal a", StorageClass::FaceVarying, ParamType::Normal, 1},
        {"facevertex vector a", StorageClass::FaceVertex, ParamType::Vector, 1},
        {"color a", StorageClass::Uniform, ParamType::Color, 1},
        {"hpoint a", StorageClass::Uniform, ParamType::HPoint, 1},
        {"matrix a", StorageClass::Uniform, ParamType::Matrix, 1},
        {"string a", StorageClass::Uniform, ParamType::String, 1},
        {"float[3] a", StorageClass::Uniform, ParamType::Float, 3},
        {"varying float [ 4 ] a", StorageClass::Varying, ParamType::Float, 4},
    };
    for (const Case& c : cases) {
        INFO(c.text);
        std::string name, why;
        auto d = parseTypeDecl(c.text, &name, &why);
        REQUIRE(d);
        CHECK(name == "a");
        CHECK(d->storage == c.storage);
        CHECK(d->type == c.type);
        CHECK(d->arraySize == c.size);
    }
    std::string name, why;
    CHECK_FALSE(parseTypeDecl("uniform a", &name, &why));
    CHECK(why == "unknown type 'a' in declaration");
    CHECK_FALSE(parseTypeDecl("float[0] a", &name, &why));
    CHECK(why == "array size '0' is not a positive integer");
    CHECK_FALSE(parseTypeDecl("float a b", &name, &why));
    CHECK(why == "unexpected 'b' in declaration");
    CHECK_FALSE(parseTypeDecl("float", &name, &why));
    CHECK(why == "declaration has no name");
}

TEST_CASE("requests carry their file, line and column", "[parser]") {
    Parsed p = parseRib("Sphere 1 -1 1 360\n\n   Torus 1 .2 0 360 360\n", rawOptions(),
                        "scene.rib");
    REQUIRE(p.calls.size() == 2);
    CHECK(p.calls[0].loc.str() == "scene.rib:1:1");
    CHECK(p.calls[1].loc.str() == "scene.rib:3:4");
}
