// String built-ins (RISpec 3.2 §15.6): format, printf, concat, match. Strings are uniform:
// format() formats the values of the first active point; printf prints a line per active point.
#include <cstdio>
#include <regex>
#include <string>

#include "shading/shadeops.h"
#include "shading/vm.h"

namespace reyes::sl {

namespace {

// RSL's printf conversions: %f %g %e %d %i (floats), %s (strings), %c %p %n %v (triples, as
// three numbers), %m (matrices, 16 numbers), %% (a percent sign).
std::string formatAt(Vm& vm, const std::string& fmt, const std::vector<int>& args, size_t first,
                     size_t point) {
    std::string out;
    size_t next = first;
    for (size_t k = 0; k < fmt.size(); ++k) {
        char ch = fmt[k];
        if (ch != '%' || k + 1 >= fmt.size()) {
            out += ch;
            continue;
        }
        // Flags, width and precision are passed to snprintf for numbers.
        size_t start = k;
        ++k;
        while (k < fmt.size() && std::string("-+ #0123456789.").find(fmt[k]) != std::string::npos) ++k;
        if (k >= fmt.size()) break;
        char conv = fmt[k];
        if (conv == '%') {
            out += '%';
            continue;
        }
        if (next >= args.size()) {
            out += "<missing>";
            continue;
        }
        int r = args[next++];
        const RegInfo& ri = vm.program().regs[size_t(r)];
        size_t i = vm.varying(r) ? point : 0;
        std::string spec = fmt.substr(start, k - start);
        char buf[64];
        if (ri.type == Type::String || conv == 's') {
            out += ri.type == Type::String ? vm.str(r) : std::string("<not a string>");
            continue;
        }
        auto number = [&](float v) {
            char c = conv == 'd' || conv == 'i' ? 'd' : (conv == 'e' || conv == 'g') ? conv : 'f';
            if (c == 'd')
                std::snprintf(buf, sizeof buf, (spec + "d").c_str(), int(v));
            else
                std::snprintf(buf, sizeof buf, (spec + c).c_str(), double(v));
            return std::string(buf);
        };
        int comps = components(ri.type);
        for (int c = 0; c < comps; ++c) {
            if (c) out += ' ';
            out += number(at(vm, r, i, c));
        }
    }
    return out;
}

size_t firstActive(Vm& vm) {
    for (size_t i = 0; i < vm.points(); ++i)
        if (vm.mask()[i]) return i;
    return 0;
}

void opFormat(Vm& vm, const Instr& in) {
    vm.str(in.dst) = formatAt(vm, vm.str(in.args[0]), in.args, 1, firstActive(vm));
}

void opPrintf(Vm& vm, const Instr& in) {
    bool anyVarying = false;
    for (size_t k = 1; k < in.args.size(); ++k) anyVarying = anyVarying || vm.varying(in.args[k]);
    const std::string& fmt = vm.str(in.args[0]);
    if (!anyVarying) {
        std::fputs(formatAt(vm, fmt, in.args, 1, 0).c_str(), stdout);
        return;
    }
    vm.forActive([&](size_t i) { std::fputs(formatAt(vm, fmt, in.args, 1, i).c_str(), stdout); });
}

void opConcat(Vm& vm, const Instr& in) {
    std::string s;
    for (int r : in.args) s += vm.str(r);
    vm.str(in.dst) = s;
}

// match(pattern, subject): 1 when the regular expression matches somewhere in subject.
void opMatch(Vm& vm, const Instr& in) {
    float v = 0;
    try {
        v = std::regex_search(vm.str(in.args[1]), std::regex(vm.str(in.args[0]))) ? 1.0f : 0.0f;
    } catch (const std::regex_error&) {
        v = 0;  // a bad pattern matches nothing
    }
    vm.forResult(in.dst, [&](size_t i) { at(vm, in.dst, i) = v; });
}

}  // namespace

void addStringBuiltins(std::vector<Builtin>& out) {
    using A = Arg;
    Builtin format{"format", A::String, {A::String}, opFormat};
    format.variadic = true;
    out.push_back(format);
    Builtin print{"printf", A::Void, {A::String}, opPrintf};
    print.variadic = true;
    out.push_back(print);
    Builtin concat{"concat", A::String, {A::String}, opConcat};
    concat.variadic = true;
    out.push_back(concat);
    out.push_back({"match", A::Float, {A::String, A::String}, opMatch});
}

}  // namespace reyes::sl
