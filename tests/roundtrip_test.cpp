// Every RIB file of scenes/ and tests/ parses, is written back (ASCII, binary, gzip), and parses
// again to the same call sequence.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "ribparse/testing.h"

using namespace reyes;
using namespace reyes::test;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> ribFiles() {
    std::vector<std::string> files;
    for (const char* dir : {"scenes", "tests"}) {
        fs::path root = fs::path(REYES_SOURCE_DIR) / dir;
        for (const auto& entry : fs::recursive_directory_iterator(root)) {
            std::string p = entry.path().string();
            if (entry.is_regular_file() &&
                (p.ends_with(".rib") || p.ends_with(".rib.gz")))
                files.push_back(p);
        }
    }
    std::sort(files.begin(), files.end());
    return files;
}

std::string slurp(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

}  // namespace

TEST_CASE("parse, write, parse gives the same calls for every RIB in scenes/ and tests/",
          "[roundtrip]") {
    std::vector<std::string> files = ribFiles();
    REQUIRE(files.size() >= 4);
    for (const std::string& file : files) {
        INFO(file);
        std::string rib = slurp(file);
        Parsed first = parseRib(rib, rawOptions(), file);
        CHECK(first.errors == 0);
        CHECK_FALSE(first.calls.empty());
        for (auto format : {RibWriter::Format::Ascii, RibWriter::Format::Binary}) {
            for (bool gzip : {false, true}) {
                Parsed again = parseRib(catrib(rib, rawOptions(), format, gzip), rawOptions());
                CHECK(again.errors == 0);
                REQUIRE(again.calls.size() == first.calls.size());
                for (size_t i = 0; i < first.calls.size(); ++i) {
                    INFO(first.calls[i].name << " at " << first.calls[i].loc.str());
                    CHECK(first.calls[i].sameCall(again.calls[i]));
                }
            }
        }
    }
}
