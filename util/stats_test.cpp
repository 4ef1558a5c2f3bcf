#include "util/stats.h"

#include <catch2/catch.hpp>

using namespace reyes;

TEST_CASE("stats nest dotted names into JSON objects", "[stats]") {
    Stats s;
    s.set("frames", int64_t(2));
    s.set("time.total_s", 1.5);
    s.set("time.parse_s", 0.25);
    s.add("ribparse.requests", int64_t(40));
    s.add("ribparse.requests", int64_t(2));
    s.set("memory.peak_rss_bytes", int64_t(1) << 30);
    CHECK(s.get("ribparse.requests") == 42);
    CHECK(s.json() ==
          "{\n"
          "  \"frames\": 2,\n"
          "  \"memory\": {\n"
          "    \"peak_rss_bytes\": 1073741824},\n"
          "  \"ribparse\": {\n"
          "    \"requests\": 42},\n"
          "  \"time\": {\n"
          "    \"parse_s\": 0.25,\n"
          "    \"total_s\": 1.5}\n"
          "}\n");
}

TEST_CASE("adding floats to a counter turns it into a float", "[stats]") {
    Stats s;
    s.add("t", int64_t(1));
    s.add("t", 0.5);
    CHECK(s.get("t") == 1.5);
    CHECK(s.has("t"));
    CHECK_FALSE(s.has("u"));
    CHECK(s.get("u") == 0);
}

TEST_CASE("peak RSS and CPU time are measured", "[stats]") {
    CHECK(peakRssBytes() > 1 << 20);
    volatile double x = 0;
    for (int i = 0; i < 10000000; ++i) x = x + 1;
    CHECK(processCpuSeconds() > 0);
}
