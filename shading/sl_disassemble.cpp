// The compiled form as text: op names, registers, the listing.
#include <string>

#include "shading/shadeops.h"
#include "shading/sl_program.h"

namespace reyes::sl {

const char* opName(Op op) {
    switch (op) {
        case Op::Copy:
            return "copy";
        case Op::Make3:
            return "make3";
        case Op::MakeMatrix:
            return "makematrix";
        case Op::Splat:
            return "splat";
        case Op::SplatMatrix:
            return "splatmatrix";
        case Op::Neg:
            return "neg";
        case Op::Add:
            return "add";
        case Op::Sub:
            return "sub";
        case Op::Mul:
            return "mul";
        case Op::Div:
            return "div";
        case Op::Dot:
            return "dot";
        case Op::Cross:
            return "cross";
        case Op::MatMul:
            return "matmul";
        case Op::MatDiv:
            return "matdiv";
        case Op::Lt:
            return "lt";
        case Op::Le:
            return "le";
        case Op::Gt:
            return "gt";
        case Op::Ge:
            return "ge";
        case Op::Eq:
            return "eq";
        case Op::Ne:
            return "ne";
        case Op::StrEq:
            return "streq";
        case Op::StrNe:
            return "strne";
        case Op::And:
            return "and";
        case Op::Or:
            return "or";
        case Op::Not:
            return "not";
        case Op::Select:
            return "select";
        case Op::StrCopy:
            return "strcopy";
        case Op::IndexGet:
            return "indexget";
        case Op::IndexSet:
            return "indexset";
        case Op::Call:
            return "call";
        case Op::Jump:
            return "jump";
        case Op::JumpIfNot:
            return "jumpifnot";
        case Op::IfBegin:
            return "if";
        case Op::Else:
            return "else";
        case Op::IfEnd:
            return "endif";
        case Op::LoopBegin:
            return "loop";
        case Op::LoopCond:
            return "loopcond";
        case Op::LoopStep:
            return "loopstep";
        case Op::LoopEnd:
            return "endloop";
        case Op::Break:
            return "break";
        case Op::Continue:
            return "continue";
        case Op::FuncBegin:
            return "func";
        case Op::Return:
            return "return";
        case Op::FuncEnd:
            return "endfunc";
        case Op::IllumBegin:
            return "illuminance";
        case Op::IllumNext:
            return "nextlight";
        case Op::IllumEnd:
            return "endilluminance";
        case Op::GatherBegin:
            return "gather";
        case Op::GatherNext:
            return "nextray";
        case Op::GatherElse:
            return "gatherelse";
        case Op::GatherEnd:
            return "endgather";
        case Op::IlluminateBegin:
            return "illuminate";
        case Op::SolarBegin:
            return "solar";
        case Op::LightEnd:
            return "endlight";
    }
    return "?";
}

namespace {

std::string regName(const Program& p, int r) {
    if (r < 0) return "-";
    const RegInfo& ri = p.regs[size_t(r)];
    // Appended piece by piece (GCC 12 warns falsely on chains of string +).
    std::string s = "r";
    s += std::to_string(r);
    if (!ri.name.empty()) {
        s += '(';
        s += ri.name;
        s += ')';
    }
    return s;
}

void listing(const Program& p, const std::vector<Instr>& code, std::string& out) {
    const std::vector<Builtin>& table = builtins();
    for (size_t k = 0; k < code.size(); ++k) {
        const Instr& in = code[k];
        char head[32];
        std::snprintf(head, sizeof head, "%4zu  ", k);
        out += head;
        out += opName(in.op);
        if (in.op == Op::Call) {
            out += ' ';
            out += table[size_t(in.fn)].name;
        }
        if (in.dst >= 0) {
            out += ' ';
            out += regName(p, in.dst);
        }
        for (int r : {in.a, in.b, in.c})
            if (r >= 0) {
                out += ' ';
                out += regName(p, r);
            }
        for (int r : in.args) {
            out += ' ';
            out += regName(p, r);
        }
        if (in.target >= 0) {
            out += " -> ";
            out += std::to_string(in.target);
        }
        out += '\n';
    }
}

}  // namespace

std::string disassemble(const Program& p) {
    std::string out = p.shaderType;
    out += ' ';
    out += p.name;
    out += "\nregisters:\n";
    for (size_t r = 0; r < p.regs.size(); ++r) {
        const RegInfo& ri = p.regs[r];
        if (ri.name.empty()) continue;
        out += "  ";
        out += regName(p, int(r));
        out += ri.varying ? " varying " : " uniform ";
        out += typeName(ri.type);
        if (ri.array) {
            out += '[';
            out += std::to_string(ri.array);
            out += ']';
        }
        out += '\n';
    }
    out += "defaults:\n";
    listing(p, p.defaults, out);
    out += "code:\n";
    listing(p, p.code, out);
    return out;
}

}  // namespace reyes::sl
