#include <catch2/catch.hpp>
#include <climits>

#include "apps/cli.h"

using namespace reyes;

namespace {

bool parse(std::vector<std::string> args, Options& o, std::string& error) {
    args.insert(args.begin(), "reyes");
    return parseCommandLine(args, o, error);
}

}  // namespace

TEST_CASE("command line options", "[cli]") {
    Options o;
    std::string error;
    REQUIRE(parse({"-o", "x.exr", "--res", "640", "360", "--threads", "2", "--progress", "--stats",
                   "s.json", "--frames", "3-7", "a.rib", "-", "--", "--odd.rib"},
                  o, error));
    CHECK(o.output == "x.exr");
    CHECK(o.xres == 640);
    CHECK(o.yres == 360);
    CHECK(o.threads == 2);
    CHECK(o.progress);
    CHECK(o.statsPath == "s.json");
    CHECK(o.inputs == std::vector<std::string>{"a.rib", "-", "--odd.rib"});
    CHECK(o.frameSelected(3));
    CHECK(o.frameSelected(7));
    CHECK_FALSE(o.frameSelected(8));
}

TEST_CASE("frame ranges", "[cli]") {
    std::vector<FrameRange> r;
    REQUIRE(parseFrameRanges("1-3,5,10-", r));
    REQUIRE(r.size() == 3);
    CHECK(r[0].first == 1);
    CHECK(r[0].last == 3);
    CHECK(r[1].first == 5);
    CHECK(r[1].last == 5);
    CHECK(r[2].first == 10);
    CHECK(r[2].last == INT_MAX);
    REQUIRE(parseFrameRanges("-5--2", r));
    CHECK(r[0].first == -5);
    CHECK(r[0].last == -2);
    for (const char* bad : {"", "a", "3-1", "1,,2", "1-x", "1-2-3"}) {
        INFO(bad);
        CHECK_FALSE(parseFrameRanges(bad, r));
    }
}

TEST_CASE("option --res is bounded like Format: 65536 a side, 2^28 pixels in all", "[cli]") {
    Options o;
    std::string error;
    CHECK(parse({"--res", "16384", "16384", "a.rib"}, o, error));
    CHECK_FALSE(parse({"--res", "65536", "65536", "a.rib"}, o, error));
    CHECK(error == "--res 65536 65536: more than the 268435456 pixels an image may have");
}

TEST_CASE("the farm's options: --list-frames, --records-only, --icache-file, --icache-mode",
          "[cli]") {
    Options o;
    std::string error;
    REQUIRE(
        parse({"--records-only", "--icache-file", "c.#4f.icache", "--icache-mode", "rw", "a.rib"},
              o, error));
    CHECK(o.recordsOnly);
    CHECK(o.icacheFile == "c.#4f.icache");
    CHECK(o.icacheMode == "rw");
    Options l;
    REQUIRE(parse({"--list-frames", "--frames", "2-", "a.rib"}, l, error));
    CHECK(l.listFrames);
    Options bad;
    CHECK_FALSE(parse({"--icache-mode", "x", "a.rib"}, bad, error));
    CHECK(error.find("r, w or rw") != std::string::npos);
    CHECK_FALSE(parse({"--icache-file", "", "a.rib"}, bad, error));
    CHECK_FALSE(parse({"--records-only", "--list-frames", "a.rib"}, bad, error));
    CHECK_FALSE(parse({"--list-frames", "--catrib", "a.rib"}, bad, error));
}
