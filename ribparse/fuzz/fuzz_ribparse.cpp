// libFuzzer target for the RIB reader. Every input is parsed twice:
//  1. with full checking into a null target (no crash, no hang, no unbounded memory), and
//  2. as a filter; whatever it accepts is written as ASCII and as binary RIB, which must parse
//     back, without errors, to the same call sequence (the writer/parser round-trip oracle).
#include <cstdint>
#include <cstdlib>
#include <sstream>

#include "ribparse/testing.h"

using namespace reyes;
using namespace reyes::test;

namespace {

std::vector<Request> parseQuietly(const std::string& rib, ParserOptions options, int* errors) {
    std::ostringstream sink;
    Diagnostics diag(&sink);
    RecordingRi rec;
    try {
        RibParser parser(rec, diag, std::move(options));
        parser.parseString(rib, "fuzz.rib");
        parser.finish();
    } catch (const RenderAborted&) {
    }
    if (errors) *errors = diag.errorCount();
    return std::move(rec.calls);
}

void roundTrip(const std::vector<Request>& calls, RibWriter::Format format) {
    std::ostringstream out;
    {
        RibWriter writer(out, format);
        for (Request r : calls) writer.unhandled(r);
        writer.close();
    }
    int errors = 0;
    std::vector<Request> again = parseQuietly(out.str(), rawOptions(), &errors);
    bool same = errors == 0 && again.size() == calls.size();
    for (size_t i = 0; same && i < calls.size(); ++i) same = calls[i].sameCall(again[i]);
    if (!same) {
        std::fprintf(stderr, "round trip failed (%s): %zu calls, %zu back, %d errors\n",
                     format == RibWriter::Format::Ascii ? "ascii" : "binary", calls.size(),
                     again.size(), errors);
        std::abort();
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::string rib(reinterpret_cast<const char*>(data), size);
    parseQuietly(rib, ParserOptions{}, nullptr);
    std::vector<Request> calls = parseQuietly(rib, rawOptions(), nullptr);
    // "abort" would stop the re-read at its first (deliberate) error-free point anyway; drop the
    // handler requests so both reads see the same thing.
    roundTrip(calls, RibWriter::Format::Ascii);
    roundTrip(calls, RibWriter::Format::Binary);
    return 0;
}
