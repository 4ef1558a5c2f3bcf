// RibWriter: requests back to RIB, ASCII or binary (RISpec 3.2 Appendix C), optionally gzipped.
#include <zlib.h>

#include <cfloat>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <unordered_map>

#include "ribparse.h"

namespace reyes {

namespace {

constexpr size_t kFlushAt = 1 << 20;
constexpr int kMaxIndent = 16;

bool endsWith(const std::string& s, std::string_view tail) {
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

}  // namespace

struct RibWriter::Impl {
    std::ostream& out;
    Format format;
    bool gzip;
    bool failed = false;
    bool closed = false;
    std::string buf;
    int depth = 0;
    z_stream z{};
    std::unordered_map<std::string, int> requestCodes;
    std::unordered_map<std::string, int> stringCodes;

    Impl(std::ostream& o, Format f, bool g) : out(o), format(f), gzip(g) {
        if (gzip && deflateInit2(&z, 6, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY) != Z_OK)
            failed = true;
    }

    void emit(const char* data, size_t n, int flush) {
        if (!gzip) {
            out.write(data, std::streamsize(n));
            if (!out) failed = true;
            return;
        }
        char chunk[1 << 15];
        z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
        z.avail_in = unsigned(n);
        do {
            z.next_out = reinterpret_cast<Bytef*>(chunk);
            z.avail_out = sizeof chunk;
            deflate(&z, flush);
            out.write(chunk, std::streamsize(sizeof chunk - z.avail_out));
            if (!out) failed = true;
        } while (z.avail_out == 0);
    }
    void flush(bool final) {
        emit(buf.data(), buf.size(), final ? Z_FINISH : Z_NO_FLUSH);
        buf.clear();
        if (final) out.flush();
    }

    // ASCII
    void number(float f) {
        char tmp[32];
        auto [p, ec] = std::to_chars(tmp, tmp + sizeof tmp, f);
        buf.append(tmp, p);
    }
    void integer(long long i) {
        char tmp[24];
        auto [p, ec] = std::to_chars(tmp, tmp + sizeof tmp, i);
        buf.append(tmp, p);
    }
    void quoted(const std::string& s) {
        buf += '"';
        for (char c : s) {
            auto u = static_cast<unsigned char>(c);
            if (c == '"' || c == '\\') {
                buf += '\\';
                buf += c;
            } else if (c == '\n') {
                buf += "\\n";
            } else if (c == '\t') {
                buf += "\\t";
            } else if (u < 0x20 || u == 0x7f) {
                char oct[5];
                std::snprintf(oct, sizeof oct, "\\%03o", u);
                buf += oct;
            } else {
                buf += c;
            }
        }
        buf += '"';
    }
    template <class T, class F>
    void array(const std::vector<T>& v, F each) {
        buf += '[';
        for (size_t i = 0; i < v.size(); ++i) {
            if (i) buf += ' ';
            each(v[i]);
        }
        buf += ']';
    }
    void floats(const std::vector<float>& v) {
        array(v, [&](float f) { number(f); });
    }

    // Binary
    void byte(unsigned v) { buf += char(v & 0xff); }
    void bigEndian(uint64_t v, int bytes) {
        for (int i = bytes - 1; i >= 0; --i) byte(unsigned(v >> (8 * i)));
    }
    void binInt(long long v) {
        int w = 1;
        while (w < 4 && (v < -(1ll << (8 * w - 1)) || v >= (1ll << (8 * w - 1)))) ++w;
        byte(0x80 + unsigned(w - 1));
        bigEndian(uint64_t(v), w);
    }
    void binFloat(float f) {
        uint32_t bits;
        std::memcpy(&bits, &f, 4);
        byte(0xa4);
        bigEndian(bits, 4);
    }
    void binLiteralString(const std::string& s) {
        if (s.size() < 16) {
            byte(0x90 + unsigned(s.size()));
        } else {
            int w = s.size() < (1u << 8) ? 1 : s.size() < (1u << 16) ? 2 : s.size() < (1u << 24) ? 3 : 4;
            byte(0xa0 + unsigned(w - 1));
            bigEndian(s.size(), w);
        }
        buf += s;
    }
    void binString(const std::string& s) {
        // Short strings become defined strings (0315/0317) so repeats cost two or three bytes.
        if (s.size() > 64) {
            binLiteralString(s);
            return;
        }
        auto it = stringCodes.find(s);
        if (it == stringCodes.end()) {
            if (stringCodes.size() >= 65536) {
                binLiteralString(s);
                return;
            }
            int code = int(stringCodes.size());
            it = stringCodes.emplace(s, code).first;
            if (code < 256) {
                byte(0xcd);
                bigEndian(uint64_t(code), 1);
            } else {
                byte(0xce);
                bigEndian(uint64_t(code), 2);
            }
            binLiteralString(s);
        }
        if (it->second < 256) {
            byte(0xcf);
            bigEndian(uint64_t(it->second), 1);
        } else {
            byte(0xd0);
            bigEndian(uint64_t(it->second), 2);
        }
    }
    void binFloats(const std::vector<float>& v) {
        size_t n = v.size();
        int w = n < (1u << 8) ? 1 : n < (1u << 16) ? 2 : n < (1u << 24) ? 3 : 4;
        byte(0xc8 + unsigned(w - 1));
        bigEndian(n, w);
        for (float f : v) {
            uint32_t bits;
            std::memcpy(&bits, &f, 4);
            bigEndian(bits, 4);
        }
    }
    void binRequest(const std::string& name) {
        auto it = requestCodes.find(name);
        if (it == requestCodes.end() && requestCodes.size() < 256) {
            int code = int(requestCodes.size());
            it = requestCodes.emplace(name, code).first;
            byte(0xcc);
            byte(unsigned(code));
            binLiteralString(name);
        }
        if (it == requestCodes.end()) {
            buf += name;  // out of codes: plain ASCII
            buf += ' ';
            return;
        }
        byte(0xa6);
        byte(unsigned(it->second));
    }

    void string(const std::string& s) { format == Format::Ascii ? quoted(s) : binString(s); }
    void scalar(float f) { format == Format::Ascii ? number(f) : binFloat(f); }
    void scalarInt(int i) { format == Format::Ascii ? integer(i) : binInt(i); }
    void floatArray(const std::vector<float>& v) {
        format == Format::Ascii ? floats(v) : binFloats(v);
    }
    void intArray(const std::vector<int>& v) {
        if (format == Format::Ascii) {
            array(v, [&](int i) { integer(i); });
            return;
        }
        buf += '[';
        for (int i : v) binInt(i);
        buf += ']';
    }
    void stringArray(const std::vector<std::string>& v) {
        if (format == Format::Ascii) {
            array(v, [&](const std::string& s) { quoted(s); });
            return;
        }
        buf += '[';
        for (const std::string& s : v) binString(s);
        buf += ']';
    }
    void separator() {
        if (format == Format::Ascii) buf += ' ';
    }

    void comment(const Request& r) {
        const std::string& type = r.args[0].s;
        const std::string& text = r.args[1].s;
        indent();
        if (type == "verbatim") {
            buf += text;
            if (text.empty() || text.back() != '\n') buf += '\n';
            return;
        }
        std::string prefix = type == "structure" ? "##" : "#";
        buf += prefix;
        for (char c : text) {
            buf += c;
            if (c == '\n') buf += prefix;
        }
        buf += '\n';
    }
    void indent() {
        if (format == Format::Ascii) buf.append(size_t(2 * std::min(depth, kMaxIndent)), ' ');
    }

    void write(const Request& r) {
        const std::string& n = r.name;
        if (n == "ArchiveRecord" && r.args.size() == 2) {
            comment(r);
            return;
        }
        bool opens = endsWith(n, "Begin");
        bool closes = endsWith(n, "End");
        bool middle = n == "Else" || n == "ElseIf";
        if (closes && depth > 0) --depth;
        if (middle && depth > 0) --depth;
        indent();
        if (middle || opens) ++depth;
        if (format == Format::Ascii) buf += n;
        else binRequest(n);
        bool pinhole = n == "DepthOfField" && r.args.size() == 3 && r.args[0].f == FLT_MAX &&
                       r.args[1].f == FLT_MAX && r.args[2].f == FLT_MAX;
        if (!pinhole) {
            for (const Arg& a : r.args) {
                separator();
                writeArg(a);
            }
        }
        for (const Param& p : r.params) {
            separator();
            string(p.token());
            separator();
            if (p.isString()) stringArray(p.strings);
            else if (p.isInt()) intArray(p.ints);
            else floatArray(p.floats);
        }
        if (format == Format::Ascii) buf += '\n';
    }
    void writeArg(const Arg& a) {
        switch (a.kind) {
            case ArgKind::Float: scalar(a.f); break;
            case ArgKind::Int: scalarInt(a.i); break;
            case ArgKind::String: string(a.s); break;
            case ArgKind::FloatArray:
            case ArgKind::Matrix:
            case ArgKind::Bound: floatArray(a.floats); break;
            case ArgKind::IntArray: intArray(a.ints); break;
            case ArgKind::StringArray: stringArray(a.strings); break;
            case ArgKind::Handle:
                if (a.numeric) scalarInt(int(std::strtol(a.s.c_str(), nullptr, 10)));
                else string(a.s);
                break;
            case ArgKind::Basis:
                if (a.s.empty()) floatArray(a.floats);
                else string(a.s);
                break;
        }
    }
};

RibWriter::RibWriter(std::ostream& out, Format format, bool gzip)
    : impl_(std::make_unique<Impl>(out, format, gzip)) {}

RibWriter::~RibWriter() { close(); }

bool RibWriter::close() {
    if (!impl_->closed) {
        impl_->flush(true);
        if (impl_->gzip) deflateEnd(&impl_->z);
        impl_->closed = true;
    }
    return !impl_->failed;
}

bool RibWriter::failed() const { return impl_->failed; }

void RibWriter::unhandled(Request& r) {
    if (impl_->closed) return;
    impl_->write(r);
    if (impl_->buf.size() >= kFlushAt) impl_->flush(false);
}

}  // namespace reyes
