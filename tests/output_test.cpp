// Pixel filters, AOVs, frames, crop windows, quantization and the EXR files themselves.
#include <ImfArray.h>
#include <ImfChannelList.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfMatrixAttribute.h>
#include <ImfStringAttribute.h>
#include <tiffio.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>

#include "reyes/filters.h"
#include "tests/support/render.h"

using namespace reyes;
using namespace reyes::test;
namespace fs = std::filesystem;

TEST_CASE("an impulse reproduces each filter's kernel", "[render][filters]") {
    // A 0.2 x 0.2 pixel square centred in pixel (20, 20): every neighbour's value is the kernel
    // at its offset, relative to the centre pixel (the same samples feed them all).
    struct Case {
        const char* filter;
        float width;
    };
    Case cases[] = {{"box", 3},        {"triangle", 4},   {"catmull-rom", 4}, {"gaussian", 3},
                    {"sinc", 6},       {"mitchell", 4},   {"separable-catmull-rom", 4},
                    {"separable-gaussian", 3}, {"blackman-harris", 4}, {"disk", 3}};
    for (const Case& c : cases) {
        std::ostringstream rib;
        rib << "Format 41 41 1\nPixelSamples 24 24\nPixelFilter \"" << c.filter << "\" " << c.width
            << " " << c.width << "\nScreenWindow 0 41 0 41\nProjection \"orthographic\"\n"
            << "Translate 0 0 5\nWorldBegin\nSurface \"constant\"\n"
            // screen y points up, raster y down: raster (20.4..20.6) is screen 41-20.6..41-20.4
            << "Polygon \"P\" [20.4 20.4 0  20.6 20.4 0  20.6 20.6 0  20.4 20.6 0]\nWorldEnd\n";
        Rendered r = render(rib.str());
        INFO(c.filter);
        PixelFilter f;
        REQUIRE(f.set(c.filter, c.width, c.width));
        float centre = r.channel(0, 20, 20, kA);
        REQUIRE(centre > 0);
        double worst = 0;
        int half = int(std::ceil(c.width / 2));
        for (int dy = -half; dy <= half; ++dy)
            for (int dx = -half; dx <= half; ++dx) {
                // Kernel averaged over the square, at the offset of this pixel's centre.
                double k = 0, k0 = 0;
                for (int sy = 0; sy < 8; ++sy)
                    for (int sx = 0; sx < 8; ++sx) {
                        float ox = 0.4f + 0.2f * (sx + 0.5f) / 8 - 0.5f, oy = 0.4f + 0.2f * (sy + 0.5f) / 8 - 0.5f;
                        k += f(ox - dx, oy - dy);
                        k0 += f(ox, oy);
                    }
                double expected = k / k0;
                double got = r.channel(0, 20 + dx, 20 + dy, kA) / centre;
                worst = std::max(worst, std::fabs(got - expected));
            }
        // The disk's edge is a step: its average over the impulse square is only as good as the
        // ~23 samples that land in the square.
        CHECK(worst < (std::string(c.filter) == "disk" ? 0.06 : 0.03));
    }
}

namespace {

std::string tempDir() {
    static int n = 0;
    fs::path p = fs::temp_directory_path() / ("reyes_out_" + std::to_string(getpid()) + "_" + std::to_string(n++));
    fs::create_directories(p);
    return p.string();
}

}  // namespace

TEST_CASE("EXR files: AOVs, frames, crop windows and metadata", "[render][outputs]") {
    std::string dir = tempDir();
    std::string rib =
        "Format 64 48 1\nPixelSamples 2 2\nCropWindow 0.25 0.75 0 0.5\n"
        "Projection \"perspective\" \"fov\" 60\nDisplayChannel \"varying vector N\"\n"
        "Translate 0 0 4\n";
    for (int f = 1; f <= 2; ++f) {
        rib += "FrameBegin " + std::to_string(f) + "\n" +
               "Display \"" + dir + "/beauty.#3f.exr\" \"openexr\" \"rgbaz\"\n" +
               "Display \"+" + dir + "/normal.#3f.exr\" \"openexr\" \"N\"\n" +
               "Display \"+" + dir + "/st.#3f.exr\" \"exr\" \"float s\" \"string exrcompression\" \"piz\"\n" +
               "WorldBegin\nSurface \"constant\"\nSphere 1 -1 1 360\nWorldEnd\nFrameEnd\n";
    }
    Rendered r = render(rib, 0, true);
    REQUIRE(r.errors == 0);
    REQUIRE(r.frames.size() == 2);
    for (int f = 1; f <= 2; ++f) {
        char name[64];
        std::snprintf(name, sizeof name, "/beauty.%03d.exr", f);
        REQUIRE(fs::exists(dir + name));
        Imf::InputFile in((dir + name).c_str());
        const Imf::Header& h = in.header();
        // The crop window is the data window; the display window is the whole image.
        CHECK(h.displayWindow().max.x == 63);
        CHECK(h.displayWindow().max.y == 47);
        CHECK(h.dataWindow().min.x == 16);
        CHECK(h.dataWindow().max.x == 47);
        CHECK(h.dataWindow().min.y == 0);
        CHECK(h.dataWindow().max.y == 23);
        for (const char* c : {"R", "G", "B", "A", "Z"}) CHECK(h.channels().findChannel(c) != nullptr);
        auto w2c = h.findTypedAttribute<Imf::M44fAttribute>("worldToCamera");
        REQUIRE(w2c);
        CHECK(w2c->value()[3][2] == Approx(4.0f));  // the Translate 0 0 4, row-vector form
        CHECK(h.findTypedAttribute<Imf::M44fAttribute>("worldToNDC") != nullptr);
        auto sw = h.findTypedAttribute<Imf::StringAttribute>("software");
        REQUIRE(sw);
        CHECK(sw->value().rfind("reyes", 0) == 0);
        CHECK(h.findTypedAttribute<Imf::FloatAttribute>("renderTime") != nullptr);
        // Depth of the sphere's nearest point at the image centre: z = 4 - 1 = 3.
        Imf::Array2D<float> z(24, 32);
        Imf::FrameBuffer fb;
        fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(&z[0][0] - 16),
                                  sizeof(float), sizeof(float) * 32));
        in.setFrameBuffer(fb);
        in.readPixels(0, 23);
        CHECK(z[23][15] == Approx(3.0).epsilon(0.02));
    }
    // The N AOV: three float channels; at the sphere's front centre N points at the camera.
    Imf::InputFile n((dir + "/normal.001.exr").c_str());
    REQUIRE(n.header().channels().findChannel("N.X"));
    REQUIRE(n.header().channels().findChannel("N.Z"));
    CHECK(n.header().channels().findChannel("N.X")->type == Imf::FLOAT);
    Imf::InputFile st((dir + "/st.001.exr").c_str());
    CHECK(st.header().compression() == Imf::PIZ_COMPRESSION);
    CHECK(st.header().channels().findChannel("s") != nullptr);
    // In memory: N at the bottom centre of the crop (the sphere's front) is (0, 0, -1).
    const FrameBuffer& fb = r.image();
    int nz = fb.channel("N.Z");
    REQUIRE(nz >= 0);
    CHECK(fb.pixel(32, 23)[nz] == Approx(-1.0f).margin(0.05));
    // Outside the crop window nothing was rendered.
    CHECK(fb.pixel(5, 40)[kA] == 0.0f);
    fs::remove_all(dir);
}

TEST_CASE("TIFF and PNG outputs follow Quantize and the display transform", "[render][outputs]") {
    std::string dir = tempDir();
    std::string rib = "Format 16 16 1\nPixelSamples 1 1\nPixelFilter \"box\" 1 1\n"
                      "ScreenWindow -1 1 -1 1\nProjection \"orthographic\"\nTranslate 0 0 5\n"
                      "Quantize \"rgba\" 65535 0 65535 0\n"
                      "Display \"" + dir + "/a.tif\" \"tiff\" \"rgba\"\n"
                      "Display \"+" + dir + "/a.png\" \"png\" \"rgb\"\n"
                      "WorldBegin\nColor [0.18 0.18 0.18]\nSurface \"constant\"\n"
                      "Polygon \"P\" [-2 -2 0  2 -2 0  2 2 0  -2 2 0]\nWorldEnd\n";
    Rendered r = render(rib, 0, true);
    REQUIRE(r.errors == 0);
    // 16-bit TIFF: 0.18 * 65535 rounds to 11796 (no dither); alpha 65535.
    TIFF* tif = TIFFOpen((dir + "/a.tif").c_str(), "r");
    REQUIRE(tif);
    uint16_t bits = 0, spp = 0;
    TIFFGetField(tif, TIFFTAG_BITSPERSAMPLE, &bits);
    TIFFGetField(tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
    CHECK(bits == 16);
    CHECK(spp == 4);
    std::vector<uint16_t> row(16 * 4);
    for (uint32_t y = 0; y <= 8; ++y) TIFFReadScanline(tif, row.data(), y, 0);  // compressed: in order
    TIFFClose(tif);
    CHECK(row[8 * 4 + 0] == 11796);
    CHECK(row[8 * 4 + 3] == 65535);
    CHECK(fs::exists(dir + "/a.png"));
    // No temporary files are left behind.
    int files = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
        ++files;
        CHECK(e.path().string().find(".tmp") == std::string::npos);
    }
    CHECK(files == 2);
    fs::remove_all(dir);
}

TEST_CASE("AOVs in 8-bit TIFF follow the Display's quantize and Quantize \"name\"", "[render][outputs][compat]") {
    // Aqsis's multipass example: N as [128 255 0 255] (0 -> 128, 1 -> 255, -1 -> 1), s as
    // [0 255 0 255], Cs through Quantize "Cs". They were written unquantized: 0 or 1, black.
    std::string dir = tempDir();
    std::string rib = "Format 16 16 1\nPixelSamples 1 1\nPixelFilter \"box\" 1 1\n"
                      "ScreenWindow -1 1 -1 1\nProjection \"orthographic\"\nTranslate 0 0 5\n"
                      "Quantize \"Cs\" 255 0 255 0\n"
                      "Display \"" + dir + "/a.tif\" \"tiff\" \"rgba\"\n"
                      "Display \"+" + dir + "/n.tif\" \"tiff\" \"N\" \"quantize\" [128 255 0 255]\n"
                      "Display \"+" + dir + "/s.tif\" \"tiff\" \"s\" \"quantize\" [0 255 0 255]\n"
                      "Display \"+" + dir + "/cs.tif\" \"tiff\" \"Cs\"\n"
                      "WorldBegin\nColor [0.5 0.25 1]\nSurface \"constant\"\n"
                      "Polygon \"P\" [-2 -2 0  2 -2 0  2 2 0  -2 2 0] \"st\" [0 0 1 0 1 1 0 1]\nWorldEnd\n";
    Rendered r = render(rib, 0, true);
    INFO(r.diagnostics);
    REQUIRE(r.errors == 0);
    auto pixel = [&](const std::string& file, int x, int y) {
        TIFF* tif = TIFFOpen((dir + "/" + file).c_str(), "r");
        REQUIRE(tif);
        uint16_t bits = 0, spp = 0;
        TIFFGetField(tif, TIFFTAG_BITSPERSAMPLE, &bits);
        TIFFGetField(tif, TIFFTAG_SAMPLESPERPIXEL, &spp);
        CHECK(bits == 8);
        std::vector<uint8_t> row(size_t(TIFFScanlineSize(tif)));
        for (int j = 0; j <= y; ++j) TIFFReadScanline(tif, row.data(), uint32_t(j), 0);
        TIFFClose(tif);
        std::vector<int> v;
        for (int c = 0; c < spp; ++c) v.push_back(row[size_t(x) * spp + size_t(c)]);
        return v;
    };
    CHECK(pixel("n.tif", 8, 8) == std::vector<int>{128, 128, 255});  // N = (0, 0, 1)
    // Pixel 12's centre is x = 0.5625 on the square from -2 to 2: s = 0.640625, 163.4 (the
    // colour Quantize's dither of 0.5 may make it 164).
    const int sq = pixel("s.tif", 12, 8)[0];
    CHECK(sq >= 163);
    CHECK(sq <= 164);
    CHECK(pixel("cs.tif", 8, 8) == std::vector<int>{128, 64, 255});
    fs::remove_all(dir);
}

TEST_CASE("frame numbers in display names", "[render][outputs]") {
    CHECK(substituteFrame("out.#4f.exr", 7) == "out.0007.exr");
    CHECK(substituteFrame("out.#f.exr", 12) == "out.12.exr");
    CHECK(substituteFrame("a##b.#2f", 3) == "a#b.03");
    CHECK(substituteFrame("plain.exr", 3) == "plain.exr");
}

TEST_CASE("quantization: RISpec rounding, clamping and dither", "[render][outputs]") {
    Quantization q{255, 0, 255, 0.5f};
    CHECK(quantize(0.5f, q, 0) == 128);
    CHECK(quantize(2.0f, q, 0) == 255);
    CHECK(quantize(-1.0f, q, 0) == 0);
    CHECK(quantize(0.5f, q, 0.9f) == 128);  // 127.5 + 0.45 -> 128
    CHECK(quantize(0.5f, q, -0.9f) == 127); // 127.5 - 0.45 -> 127
    Quantization floatQ{0, 0, 0, 0};
    CHECK(quantize(0.123f, floatQ, 1) == 0.123f);
}

TEST_CASE("a 1080p frame goes to its files a few rows at a time", "[render][outputs]") {
    // Buckets are taken topmost first and a row waits for the row four above it, so the
    // image's rows reach the files in bands and the frame is never held whole (1080 rows,
    // 41 MB of RGBAZ floats). The image is the one a single thread makes.
    const std::string rib =
        "Format 1920 1080 1\nPixelSamples 2 2\nProjection \"perspective\" \"fov\" [40]\n"
        "Translate 0 0 4\nWorldBegin\nSurface \"matte\"\nSphere 1 -1 1 360\nWorldEnd\n";
    Rendered two = render(rib, 2);
    Rendered one = render(rib, 1);
    REQUIRE(two.errors == 0);
    const double held = two.stats->get("reyes.image_rows_held");
    CHECK(held >= 16);
    CHECK(held <= 6 * 16);
    CHECK(two.sum(kA) > 1000);
    CHECK(absoluteDifference(one.image(), two.image(), 0) == 0);
    CHECK(absoluteDifference(one.image(), two.image(), kA) == 0);
}

TEST_CASE("the field of view spans the shorter side whatever the resolution",
          "[render][outputs][camera]") {
    // RISpec's default screen window: [-a, a] x [-1, 1] for a frame aspect a >= 1, else
    // [-1, 1] x [-1/a, 1/a]; "fov" spans the shorter side. A unit sphere 5 away under fov 45
    // projects to a disc of radius tan(asin(1/5)) / tan(22.5 deg) = 0.49279 half-sides of the
    // shorter side, whatever the image's shape: the same picture at 480x360, 1920x1080 (what
    // --res does to a 480x360 file) and 360x480.
    const double radius = std::tan(std::asin(0.2)) / std::tan(22.5 * kPi / 180.0);
    struct Case {
        int w, h;
    };
    for (const Case c : {Case{480, 360}, Case{1920, 1080}, Case{360, 480}}) {
        INFO(c.w << "x" << c.h);
        std::ostringstream rib;
        rib << "Format " << c.w << " " << c.h << " 1\nPixelSamples 2 2\n"
            << "Projection \"perspective\" \"fov\" [45]\nTranslate 0 0 5\nWorldBegin\n"
            << "Surface \"constant\"\nSphere 1 -1 1 360\nWorldEnd\n";
        Rendered r = render(rib.str());
        REQUIRE(r.errors == 0);
        const double half = 0.5 * std::min(c.w, c.h);
        const double expected = kPi * (radius * half) * (radius * half);
        CHECK(r.sum(kA) == Approx(expected).epsilon(0.005));
        // Centred: as much coverage left of the middle column as right of it.
        double left = 0, right = 0;
        for (int y = 0; y < c.h; ++y)
            for (int x = 0; x < c.w; ++x) (x < c.w / 2 ? left : right) += r.channel(0, x, y, kA);
        CHECK(left == Approx(right).epsilon(0.005));
    }
}
