#include "shading/sl_ast.h"

#include <cstdio>

namespace reyes::sl {

std::string TypeSpec::str() const {
    std::string s;
    if (isExtern) s += "extern ";
    if (output) s += "output ";
    if (detail == Detail::Uniform) s += "uniform ";
    if (detail == Detail::Varying) s += "varying ";
    s += base;
    if (arraySize == 0) s += "[]";
    if (arraySize > 0) {
        s += '[';
        s += std::to_string(arraySize);
        s += ']';
    }
    return s;
}

const char* nodeKindName(NodeKind k) {
    switch (k) {
        case NodeKind::Program: return "program";
        case NodeKind::Shader: return "shader";
        case NodeKind::Function: return "function";
        case NodeKind::Params: return "params";
        case NodeKind::VarDecl: return "var";
        case NodeKind::DeclStmt: return "declare";
        case NodeKind::Block: return "block";
        case NodeKind::ExprStmt: return "expr";
        case NodeKind::If: return "if";
        case NodeKind::While: return "while";
        case NodeKind::For: return "for";
        case NodeKind::Break: return "break";
        case NodeKind::Continue: return "continue";
        case NodeKind::Return: return "return";
        case NodeKind::Illuminance: return "illuminance";
        case NodeKind::Gather: return "gather";
        case NodeKind::Illuminate: return "illuminate";
        case NodeKind::Solar: return "solar";
        case NodeKind::Empty: return "empty";
        case NodeKind::Number: return "number";
        case NodeKind::String: return "string";
        case NodeKind::Ident: return "ident";
        case NodeKind::Call: return "call";
        case NodeKind::Index: return "index";
        case NodeKind::Unary: return "unary";
        case NodeKind::Binary: return "binary";
        case NodeKind::Assign: return "assign";
        case NodeKind::Ternary: return "?:";
        case NodeKind::Tuple: return "tuple";
        case NodeKind::Cast: return "cast";
    }
    return "?";
}

namespace {

std::string quoted(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') out += '\\';
        if (c == '\n') {
            out += "\\n";
            continue;
        }
        out += c;
    }
    return out + "\"";
}

void dumpInto(const Node& n, int depth, std::string& out) {
    out.append(size_t(depth) * 2, ' ');
    out += nodeKindName(n.kind);
    // Appended piece by piece (GCC 12 warns falsely on chains of string +).
    auto field = [&](const std::string& s) {
        out += ' ';
        out += s;
    };
    switch (n.kind) {
        case NodeKind::Shader:
            field(n.text);
            field(n.name);
            break;
        case NodeKind::Function:
        case NodeKind::VarDecl:
            field(n.type.str());
            field(n.name);
            break;
        case NodeKind::Number: {
            char buf[32];
            std::snprintf(buf, sizeof buf, "%.9g", n.number);
            field(buf);
            break;
        }
        case NodeKind::String: field(quoted(n.text)); break;
        case NodeKind::Ident:
        case NodeKind::Call: field(n.name); break;
        case NodeKind::Unary:
        case NodeKind::Binary:
        case NodeKind::Assign: field(n.op); break;
        case NodeKind::Break:
        case NodeKind::Continue:
            if (n.number != 1) field(std::to_string(int(n.number)));
            break;
        case NodeKind::Cast:
            field(n.type.base);
            if (!n.text.empty()) field(quoted(n.text));
            break;
        case NodeKind::Tuple:
            if (n.text == "{}") field("{}");
            break;
        default: break;
    }
    out += "  @";
    out += std::to_string(n.loc.line);
    out += ':';
    out += std::to_string(n.loc.col);
    out += '\n';
    for (const auto& k : n.kids) dumpInto(*k, depth + 1, out);
}

}  // namespace

std::string dump(const Node& n) {
    std::string out;
    dumpInto(n, 0, out);
    return out;
}

}  // namespace reyes::sl
