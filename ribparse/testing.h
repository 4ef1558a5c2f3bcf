// Test helpers for ribparse: a recording target and one-call parse/catrib functions.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "ribparse.h"

namespace reyes::test {

/// Records every request it receives, in generic form.
class RecordingRi : public Ri {
public:
    std::vector<Request> calls;
    void unhandled(Request& r) override { calls.push_back(r); }
    std::vector<std::string> names() const {
        std::vector<std::string> out;
        for (const Request& r : calls) out.push_back(r.name);
        return out;
    }
};

struct Parsed {
    std::vector<Request> calls;
    std::vector<Diagnostic> diagnostics;
    std::string printed;  // what Diagnostics printed
    int errors = 0;
    bool aborted = false;

    std::vector<std::string> names() const {
        std::vector<std::string> out;
        for (const Request& r : calls) out.push_back(r.name);
        return out;
    }
    /// The printed messages without their "file:line:col: " prefixes, one per line.
    std::vector<std::string> messages() const {
        std::vector<std::string> out;
        for (const Diagnostic& d : diagnostics) out.push_back(Diagnostics::format(d));
        return out;
    }
};

/// Options of a RIB filter: nothing carried out, nothing checked.
inline ParserOptions rawOptions() {
    ParserOptions o;
    o.expandArchives = false;
    o.evaluateConditionals = false;
    o.validate = false;
    return o;
}

inline Parsed parseRib(const std::string& rib, ParserOptions options = {},
                       const std::string& name = "test.rib") {
    Parsed out;
    std::ostringstream printed;
    Diagnostics diag(&printed);
    diag.setSink([&](const Diagnostic& d) { out.diagnostics.push_back(d); });
    RecordingRi rec;
    try {
        RibParser parser(rec, diag, std::move(options));
        parser.parseString(rib, name);
        parser.finish();
    } catch (const RenderAborted&) {
        out.aborted = true;
    }
    out.calls = std::move(rec.calls);
    out.printed = printed.str();
    out.errors = diag.errorCount();
    return out;
}

/// Parses `rib` as a filter would and writes it back as normalised ASCII RIB.
inline std::string catrib(const std::string& rib, ParserOptions options = rawOptions(),
                          RibWriter::Format format = RibWriter::Format::Ascii, bool gzip = false) {
    std::ostringstream out;
    std::ostringstream printed;
    Diagnostics diag(&printed);
    {
        RibWriter writer(out, format, gzip);
        RibParser parser(writer, diag, std::move(options));
        parser.parseString(rib, "test.rib");
        parser.finish();
        writer.close();
    }
    return out.str();
}

}  // namespace reyes::test
