// Hostile input: huge counts, huge tokens, deep nesting, hundreds of megabytes. None may crash,
// hang, or allocate by what the file claims rather than by what it holds.
#include <sys/resource.h>

#include <catch2/catch.hpp>
#include <cstring>

#include "testing.h"

using namespace reyes;
using namespace reyes::test;

namespace {

int64_t maxRssBytes() {
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return int64_t(ru.ru_maxrss) * 1024;
}

// A target that counts requests and keeps nothing.
class Counter : public Ri {
public:
    uint64_t requests = 0;
    uint64_t values = 0;
    void unhandled(Request& r) override { ++requests; }
    void PointsPolygons(const Ints& nverts, const Ints& verts, ParamList& params) override {
        ++requests;
        values += verts.size();
        for (const Param& p : params) values += p.floats.size();
    }
};

}  // namespace

TEST_CASE("an 8 MB string is read; a 20 MB one is refused; an 8 MB request name is unknown",
          "[hostile]") {
    std::string big(8 << 20, 'a');
    Parsed p = parseRib("Surface \"" + big + "\"\nShutter 0 1\n", rawOptions());
    CHECK(p.errors == 0);
    REQUIRE(p.calls.size() == 2);
    CHECK(p.calls[0].args[0].s.size() == big.size());

    Parsed q = parseRib("Surface \"" + std::string(20 << 20, 'b') + "\"\nShutter 0 1\n",
                        rawOptions());
    CHECK(q.messages() == std::vector<std::string>{
                              "test.rib:1:9: error: Surface: string longer than the limit of 16 MiB"});
    CHECK(q.names() == std::vector<std::string>{"Shutter"});

    Parsed r = parseRib(big + " 1 2 3\nShutter 0 1\n", rawOptions());
    CHECK(r.messages() ==
          std::vector<std::string>{"test.rib:1:1: error: unknown request '" + std::string(64, 'a') +
                                   "...' (8388608 characters)"});
    CHECK(r.names() == std::vector<std::string>{"Shutter"});
}

TEST_CASE("2-billion counts are consistency errors, never allocations", "[hostile]") {
    std::string world = "WorldBegin\n";
    Parsed p = parseRib(world +
                        "PointsPolygons [2000000000 2000000000] [0 1 2] \"P\" [0 0 0 1 0 0 0 1 0]\n"
                        "PatchMesh \"bilinear\" 2000000000 \"nonperiodic\" 2000000000 "
                        "\"nonperiodic\" \"P\" [0 0 0]\n"
                        "NuPatch 2000000000 4 [0 1] 0 1 2 2 [0 0 1 1] 0 1 \"P\" [0 0 0]\n"
                        "Curves \"linear\" [2000000000] \"nonperiodic\" \"P\" [0 0 0 1 1 1]\n"
                        "Blobby 2000000000 [0] [0] [\"\"] \"Cs\" [1 0 0]\n"
                        "GeneralPolygon [2000000000] \"P\" [0 0 0 1 0 0 0 1 0]\n"
                        "WorldEnd\n");
    CHECK(p.errors == 6);
    CHECK(p.names() == std::vector<std::string>{"WorldBegin", "WorldEnd"});
    CHECK(maxRssBytes() < (int64_t(1) << 30));
}

TEST_CASE("200 000 nested AttributeBegin: no recursion, every level closed", "[hostile]") {
    std::string rib = "WorldBegin\n";
    for (int i = 0; i < 200000; ++i) rib += "AttributeBegin\n";
    Parsed p = parseRib(rib);
    // Each open block is one error (at the end of the input) and is closed for the target.
    CHECK(p.errors == 200001);
    CHECK(p.calls.size() == 2 * 200001);
    CHECK(p.calls.back().name == "WorldEnd");
    // The printed errors stop at a limit; the count does not.
    CHECK(std::count(p.printed.begin(), p.printed.end(), '\n') == 1001);
}

TEST_CASE("hundreds of megabytes of RIB stream through in bounded memory", "[hostile]") {
    // One PointsPolygons request of about 1 MB, repeated 300 times from a generator: 300 MB that
    // never exist in memory at once.
    std::string request = "PointsPolygons [";
    const int quads = 16000;
    for (int i = 0; i < quads; ++i) request += "4 ";
    request += "] [";
    for (int i = 0; i < quads; ++i) request += "0 1 2 3 ";
    request += "] \"P\" [";
    for (int i = 0; i < 4; ++i) request += "0.123456 -1.5e-3 42.75 ";
    request += "] \"s\" [";
    for (int i = 0; i < 4 * quads; ++i) request += "0.5 ";
    request += "]\n";
    // (s is varying: 4 values for 4 vertices would be right; the extra ones make the validator
    // work: they are cut to size with a warning.)
    const size_t copies = 300000000 / request.size();
    std::string header = "WorldBegin\n";
    size_t headerSent = 0, sent = 0, copy = 0;
    auto generate = [&](char* dst, size_t n) -> size_t {
        size_t written = std::min(n, header.size() - headerSent);
        std::memcpy(dst, header.data() + headerSent, written);
        headerSent += written;
        while (written < n && copy < copies) {
            size_t k = std::min(n - written, request.size() - sent);
            std::memcpy(dst + written, request.data() + sent, k);
            written += k;
            sent += k;
            if (sent == request.size()) {
                sent = 0;
                ++copy;
            }
        }
        return written;
    };
    int64_t before = maxRssBytes();
    std::ostringstream printed;
    Diagnostics diag(&printed);
    diag.setMaxPrintedErrors(10);
    Counter counter;
    RibParser parser(counter, diag);
    parser.parseStream(generatorSource(generate), "generated.rib");
    parser.finish();
    int64_t growth = maxRssBytes() - before;
    INFO("peak RSS growth " << growth / (1 << 20) << " MiB over " << parser.stats().bytes / (1 << 20)
                            << " MiB of RIB");
    CHECK(parser.stats().bytes >= 290000000ull);
    CHECK(counter.requests == copies + 2);  // WorldBegin, the meshes, WorldEnd (closed at the end)
    CHECK(diag.errorCount() == 1);          // the unclosed WorldBegin
#if defined(__SANITIZE_ADDRESS__)
    // AddressSanitizer keeps freed memory in quarantine (256 MiB): RSS says nothing here.
    (void)growth;
#else
    CHECK(growth < (int64_t(64) << 20));
#endif
}
