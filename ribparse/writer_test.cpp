// The writer: ASCII, binary and gzip output parse back to the same call sequence.
#include <catch2/catch.hpp>
#include <cstring>
#include <random>

#include "testing.h"

using namespace reyes;
using namespace reyes::test;

namespace {

// Parses `rib`, writes it in `format`, parses that, and checks that both call sequences match.
void checkRoundTrip(const std::string& rib, RibWriter::Format format, bool gzip) {
    Parsed first = parseRib(rib, rawOptions());
    std::string written = catrib(rib, rawOptions(), format, gzip);
    Parsed second = parseRib(written, rawOptions());
    CHECK(second.errors == 0);
    REQUIRE(first.calls.size() == second.calls.size());
    for (size_t i = 0; i < first.calls.size(); ++i) {
        INFO("request " << i << ": " << first.calls[i].name);
        CHECK(first.calls[i].sameCall(second.calls[i]));
    }
}

std::string everyRequest() {
    // One of each request, from its signature, with odd values on purpose.
    std::string rib;
    for (const RequestSpec& spec : allRequests()) {
        std::string line = spec.name;
        for (ArgKind k : spec.args) {
            switch (k) {
                case ArgKind::Float: line += " -1.2345678e-7"; break;
                case ArgKind::Int: line += " -2147483648"; break;
                case ArgKind::String: line += " \"q\\\"uote\\\\ \\t\\001\""; break;
                case ArgKind::FloatArray: line += " [0.1 1e30 -0]"; break;
                case ArgKind::IntArray: line += " [2147483647 -1 0]"; break;
                case ArgKind::StringArray: line += " [\"\" \"a b\"]"; break;
                case ArgKind::Matrix: line += " [1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16.5]"; break;
                case ArgKind::Bound: line += " [-1 1 -2 2 -3 3]"; break;
                case ArgKind::Handle: line += " 17"; break;
                case ArgKind::Basis: line += " [1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1]"; break;
            }
        }
        if (spec.hasParams)
            line += " \"vertex point P\" [0 0 0 1 1 1] \"string s\" [\"x\"] \"int i\" [1 2]"
                    " \"untyped\" 3";
        if (line.rfind("Declare ", 0) == 0) line = "Declare \"s2\" \"varying float[2]\"";
        if (line.rfind("ErrorHandler ", 0) == 0) line = "ErrorHandler \"print\"";
        if (line.rfind("ArchiveRecord ", 0) == 0) line = "##RenderMan RIB-Structure 1.1\n# note";
        rib += line + "\n";
    }
    return rib;
}

}  // namespace

TEST_CASE("every request round-trips through ASCII, binary and gzip", "[writer]") {
    std::string rib = everyRequest();
    checkRoundTrip(rib, RibWriter::Format::Ascii, false);
    checkRoundTrip(rib, RibWriter::Format::Binary, false);
    checkRoundTrip(rib, RibWriter::Format::Ascii, true);
    checkRoundTrip(rib, RibWriter::Format::Binary, true);
}

TEST_CASE("floats survive exactly: shortest round-trip text", "[writer]") {
    std::mt19937 rng(7);
    std::string rib = "Polygon \"P\" [";
    std::vector<float> values;
    for (int i = 0; i < 30000; ++i) {
        uint32_t bits = rng();
        float f;
        std::memcpy(&f, &bits, 4);
        if (!std::isfinite(f)) continue;
        values.push_back(f);
    }
    values.resize(values.size() / 3 * 3);
    Parsed binary;
    {
        // Write from a typed call, then parse both the ASCII and the binary text.
        for (auto format : {RibWriter::Format::Ascii, RibWriter::Format::Binary}) {
            std::ostringstream out;
            {
                RibWriter w(out, format);
                ParamList params;
                Param p;
                p.name = "P";
                p.decl.storage = StorageClass::Vertex;
                p.decl.type = ParamType::Point;
                p.floats = values;
                params.items.push_back(p);
                w.Polygon(params);
            }
            Parsed back = parseRib(out.str(), rawOptions());
            REQUIRE(back.calls.size() == 1);
            const std::vector<float>& got = back.calls[0].params.find("P")->floats;
            REQUIRE(got.size() == values.size());
            CHECK(std::memcmp(got.data(), values.data(), values.size() * sizeof(float)) == 0);
        }
    }
}

TEST_CASE("binary RIB is compact, and defined strings stand in for repeats", "[writer]") {
    std::string rib;
    for (int i = 0; i < 200; ++i)
        rib += "Surface \"plastic\" \"Kd\" [0.5] \"Ks\" [0.25]\n";
    std::string ascii = catrib(rib, rawOptions(), RibWriter::Format::Ascii);
    std::string binary = catrib(rib, rawOptions(), RibWriter::Format::Binary);
    CHECK(binary.size() * 2 < ascii.size());
    checkRoundTrip(rib, RibWriter::Format::Binary, false);
}

TEST_CASE("indentation follows the blocks and stops deepening at 16 levels", "[writer]") {
    std::string text = catrib("WorldBegin AttributeBegin Sphere 1 -1 1 360 AttributeEnd WorldEnd");
    CHECK(text == "WorldBegin\n  AttributeBegin\n    Sphere 1 -1 1 360\n  AttributeEnd\nWorldEnd\n");
    std::string deep;
    for (int i = 0; i < 1000; ++i) deep += "AttributeBegin\n";
    std::string out = catrib(deep);
    CHECK(out.size() < 1000 * (16 + 2 * 16 + 1));  // bounded, not quadratic
}

TEST_CASE("a thousand comment lines in a row survive the round trip (fuzzer find)", "[writer]") {
    std::string rib = "Sphere 1 -1 1 360\n";
    for (int i = 0; i < 1000; ++i) rib += "# comment " + std::to_string(i) + "\n";
    rib += "Torus 1 .5 0 360 360\n";
    Parsed p = parseRib(rib, rawOptions());
    CHECK(p.calls.size() == 1002);
    checkRoundTrip(rib, RibWriter::Format::Ascii, false);
}
