// The image's rows on their way to the files: bands handed on in order, once each, whatever
// order the buckets finish in; and files written band by band equal files written whole.
#include "reyes/image_bands.h"

#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cfloat>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <thread>

using namespace reyes;
namespace fs = std::filesystem;

namespace {

// What a sink saw: each band's first row and its pixels' first channel.
struct Seen {
    std::vector<int> rows;
    std::vector<std::vector<float>> values;
    void operator()(const FrameBuffer& band) {
        rows.push_back(band.y0());
        std::vector<float> v;
        for (int y = band.y0(); y < band.y0() + band.height(); ++y)
            for (int x = 0; x < band.width(); ++x) v.push_back(band.pixel(x, y)[0]);
        values.push_back(v);
    }
};

std::string slurp(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

}  // namespace

TEST_CASE("image bands go to the sink in order, once each, complete", "[image]") {
    // A 10 x 9 frame: rows 0-1 outside the crop window, then bands of 3 rows made of two
    // blocks each (x 0-4 and 5-9), rows 8 outside again.
    Seen seen;
    ImageBands bands(10, 9, {"R", "Z"}, {0.0f, FLT_MAX}, {0, 2, 5, 8}, {0, 2, 2, 0},
                     [&](const FrameBuffer& b) { seen(b); });
    auto block = [&](int x0, int y0, float value) {
        std::vector<float> px(size_t(5 * 3 * 2), value);
        bands.put(x0, y0, x0 + 5, std::min(y0 + 3, 8), px.data());
    };
    block(5, 5, 4.0f);  // the second band's right half: nothing can go yet but rows 0-1
    CHECK(seen.rows == std::vector<int>{0});
    block(0, 2, 1.0f);
    CHECK(seen.rows == std::vector<int>{0});
    block(5, 2, 2.0f);  // the first band complete: it goes, then waits for the second
    CHECK(seen.rows == std::vector<int>{0, 2});
    block(0, 5, 3.0f);  // the second: it goes, and the uncovered last row with it
    CHECK(seen.rows == std::vector<int>{0, 2, 5, 8});
    bands.finish();
    CHECK(seen.rows.size() == 4);
    CHECK(seen.values[0] == std::vector<float>(20, 0.0f));
    CHECK(seen.values[1][0] == 1.0f);
    CHECK(seen.values[1][5] == 2.0f);
    CHECK(seen.values[1][29] == 2.0f);
    CHECK(seen.values[2][0] == 3.0f);
    CHECK(seen.values[2][9] == 4.0f);
}

TEST_CASE("image bands left incomplete go at finish with the empty values", "[image]") {
    Seen seen;
    ImageBands bands(4, 4, {"R"}, {7.0f}, {0, 2}, {2, 2}, [&](const FrameBuffer& b) { seen(b); });
    std::vector<float> px(4, 1.0f);
    bands.put(0, 2, 2, 4, px.data());
    CHECK(seen.rows.empty());
    bands.finish();
    REQUIRE(seen.rows == std::vector<int>{0, 2});
    CHECK(seen.values[0] == std::vector<float>(8, 7.0f));
    CHECK(seen.values[1] == std::vector<float>{1, 1, 7, 7, 1, 1, 7, 7});
}

TEST_CASE("image bands from many threads: every band once, in order", "[image]") {
    // 64 bands of 4 blocks, the blocks put in a shuffled order by four threads; the sink
    // checks it is never entered twice at once.
    constexpr int kBands = 64, kBlocks = 4;
    std::vector<int> rows, blocks;
    for (int k = 0; k < kBands; ++k) {
        rows.push_back(2 * k);
        blocks.push_back(kBlocks);
    }
    std::vector<int> order;
    std::atomic<int> inside{0};
    bool overlapped = false;
    ImageBands bands(8, 2 * kBands, {"R"}, {0.0f}, rows, blocks, [&](const FrameBuffer& b) {
        if (++inside > 1) overlapped = true;
        order.push_back(b.y0());
        for (int y = b.y0(); y < b.y0() + 2; ++y)
            for (int x = 0; x < 8; ++x)
                if (b.pixel(x, y)[0] != float(y)) overlapped = true;  // a block missing
        --inside;
    });
    std::vector<std::pair<int, int>> puts;
    for (int k = 0; k < kBands; ++k)
        for (int i = 0; i < kBlocks; ++i) puts.push_back({k, i});
    std::shuffle(puts.begin(), puts.end(), std::mt19937(7));
    std::atomic<size_t> nextPut{0};
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&] {
            for (size_t p; (p = nextPut++) < puts.size();) {
                const auto [k, i] = puts[p];
                std::vector<float> px = {float(2 * k), float(2 * k), float(2 * k + 1),
                                         float(2 * k + 1)};
                bands.put(2 * i, 2 * k, 2 * i + 2, 2 * k + 2, px.data());
            }
        });
    for (auto& t : threads) t.join();
    bands.finish();
    CHECK_FALSE(overlapped);
    std::vector<int> expected = rows;
    CHECK(order == expected);
}

TEST_CASE("a display written band by band is the file written whole", "[image]") {
    // 37 x 29, R G B A Z with values over and under [0, 1]; each type's file from one
    // write() of the frame against bands of 5 rows (the last of 4), byte for byte, and the
    // EXR's renderTime (its header is written before the render ends) is the one finished.
    const int w = 37, h = 29;
    FrameBuffer whole(w, h, {"R", "G", "B", "A", "Z"});
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 5; ++c)
                whole.pixel(x, y)[c] = float((x * 7 + y * 13 + c * 5) % 23) / 17.0f - 0.1f;
    const std::string dir =
        (fs::temp_directory_path() / ("bands" + std::to_string(getpid()))).string();
    fs::create_directories(dir);
    RenderOptions options;
    ImageMetadata meta;
    meta.cropX0 = 3, meta.cropX1 = 30, meta.cropY0 = 4, meta.cropY1 = 27;
    meta.renderSeconds = 12.5;
    meta.threads = 2;
    struct Type {
        const char *type, *ext, *mode;
    };
    for (const Type& t : {Type{"openexr", "exr", "rgbaz"}, Type{"tiff", "tif", "rgba"},
                          Type{"png", "png", "rgba"}, Type{"zfile", "z", "z"}}) {
        INFO(t.type);
        OutputPlan plan;
        plan.display.type = t.type;
        plan.display.mode = t.mode;
        const std::string m = t.mode;
        const std::vector<std::string> names =
            m == "z"      ? std::vector<std::string>{"Z"}
            : m == "rgba" ? std::vector<std::string>{"R", "G", "B", "A"}
                          : std::vector<std::string>{"R", "G", "B", "A", "Z"};
        for (size_t c = 0; c < names.size(); ++c) {
            plan.names.push_back(names[c]);
            plan.source.push_back(names[c] == "Z" ? 4 : int(c));
            plan.isColor.push_back(names[c] != "Z" && names[c] != "A");
        }
        plan.display.name = dir + "/whole." + t.ext;
        std::string error;
        REQUIRE(writeOutput(plan, whole, options, meta, error));
        plan.display.name = dir + "/bands." + t.ext;
        std::unique_ptr<ImageWriter> writer = openImageWriter(plan, w, h, options, meta, error);
        REQUIRE(writer);
        for (int y0 = 0; y0 < h; y0 += 5) {
            FrameBuffer band(w, std::min(5, h - y0), whole.names(), y0);
            for (int y = y0; y < y0 + band.height(); ++y)
                std::copy(whole.pixel(0, y), whole.pixel(0, y) + 5 * w, band.pixel(0, y));
            REQUIRE(writer->write(band, error));
        }
        CHECK(fs::exists(dir + "/whole." + t.ext));
        CHECK_FALSE(fs::exists(dir + "/bands." + t.ext));  // written under a temporary name
        REQUIRE(writer->finish(meta, error));
        const std::string a = slurp(dir + "/whole." + t.ext), b = slurp(dir + "/bands." + t.ext);
        CHECK(a.size() > 100);
        CHECK(a == b);
        if (std::string(t.ext) == "exr") {
            const float seconds = 12.5f;
            const std::string patched = std::string("renderTime\0float\0\4\0\0\0", 21) +
                                        std::string(reinterpret_cast<const char*>(&seconds), 4);
            CHECK(b.find(patched) != std::string::npos);
        }
    }
    // A writer dropped unfinished leaves nothing behind.
    OutputPlan plan;
    plan.display = {dir + "/dropped.tif", "tiff", "rgba", {}, {}};
    plan.names = {"R", "G", "B", "A"};
    plan.source = {0, 1, 2, 3};
    plan.isColor = {true, true, true, false};
    std::string error;
    {
        std::unique_ptr<ImageWriter> writer = openImageWriter(plan, w, h, options, meta, error);
        REQUIRE(writer);
        REQUIRE(writer->write(whole, error));
    }
    size_t files = 0;
    for (const auto& e : fs::directory_iterator(dir))
        files += e.path().filename().string().rfind("dropped", 0) == 0;
    CHECK(files == 0);
    fs::remove_all(dir);
}
