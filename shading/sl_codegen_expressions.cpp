// Code generation of expressions: operators, assignments, casts, tuples, and calls of
// built-ins (overloads chosen by their arguments and the wanted result) and user functions.
#include "shading/sl_codegen_gen.h"

namespace reyes::sl::codegen {

Val Gen::expr(const Node& e) {
    switch (e.kind) {
        case NodeKind::Number:
            return valOf(constant(float(e.number)));
        case NodeKind::String:
            return valOf(stringConstant(e.text));
        case NodeKind::Ident: {
            int r = lookup(e.name);
            if (r < 0) {
                double c;
                if (namedConstant(e.name, c)) return valOf(constant(float(c)));
                error(e.loc, "undeclared variable '" + e.name + "'");
                return {};
            }
            return valOf(r);
        }
        case NodeKind::Unary:
            return unary(e);
        case NodeKind::Binary:
            return binary(e);
        case NodeKind::Assign:
            return assign(e);
        case NodeKind::Ternary:
            return ternary(e);
        case NodeKind::Tuple:
            return tuple(e);
        case NodeKind::Cast:
            return cast(e);
        case NodeKind::Call:
            return call(e);
        case NodeKind::Index:
            return index(e);
        default:
            error(e.loc, "not an expression");
            return {};
    }
}

Val Gen::unary(const Node& e) {
    Type want = wantUnary_;
    wantUnary_ = Type::Void;
    Val v = want == Type::Void ? expr(*e.kids[0]) : exprWanting(*e.kids[0], want);
    if (!v.ok() || e.op == "+") return v;
    if (v.type == Type::String || v.array) {
        error(e.loc, "'" + e.op + "' needs a number, not a " + std::string(typeName(v.type)));
        return {};
    }
    if (e.op == "!") {
        if (v.type != Type::Float) {
            error(e.loc, "'!' needs a float");
            return {};
        }
        int r = temp(Type::Float, v.varying);
        emit(Op::Not, e.loc, r, v.reg);
        return valOf(r);
    }
    int r = temp(v.type, v.varying);
    emit(Op::Neg, e.loc, r, v.reg).comps = components(v.type);
    Val out = valOf(r);
    out.tuple = v.tuple;
    return out;
}

Val Gen::binary(const Node& e, Type want) {
    Type wantA = operandWanted(e.op, typeHint(*e.kids[1]), want);
    Type wantB = operandWanted(e.op, typeHint(*e.kids[0]), want);
    Val a = wantA == Type::Void ? expr(*e.kids[0]) : exprWanting(*e.kids[0], wantA);
    Val b = wantB == Type::Void ? expr(*e.kids[1]) : exprWanting(*e.kids[1], wantB);
    if (!a.ok() || !b.ok()) return {};
    if (a.array || b.array) {
        error(e.loc, "'" + e.op + "' does not take arrays");
        return {};
    }
    const std::string& op = e.op;
    const bool varying = a.varying || b.varying;
    auto bad = [&]() -> Val {
        error(e.loc,
              "'" + op + "' cannot combine a " + typeName(a.type) + " and a " + typeName(b.type));
        return {};
    };
    if (op == "&&" || op == "||") {
        if (a.type != Type::Float || b.type != Type::Float) return bad();
        int r = temp(Type::Float, varying);
        emit(op == "&&" ? Op::And : Op::Or, e.loc, r, a.reg, b.reg);
        return valOf(r);
    }
    if (op == "==" || op == "!=") {
        int r = temp(Type::Float, varying);
        if (a.type == Type::String || b.type == Type::String) {
            if (a.type != b.type) return bad();
            emit(op == "==" ? Op::StrEq : Op::StrNe, e.loc, r, a.reg, b.reg);
            return valOf(r);
        }
        Type t = common(a, b);
        if (t == Type::Void) return bad();
        Val ca = convert(a, t, false, e.loc), cb = convert(b, t, false, e.loc);
        emit(op == "==" ? Op::Eq : Op::Ne, e.loc, r, ca.reg, cb.reg).comps = components(t);
        return valOf(r);
    }
    if (op == "<" || op == "<=" || op == ">" || op == ">=") {
        if (a.type != Type::Float || b.type != Type::Float) return bad();
        int r = temp(Type::Float, varying);
        emit(op == "<"    ? Op::Lt
             : op == "<=" ? Op::Le
             : op == ">"  ? Op::Gt
                          : Op::Ge,
             e.loc, r, a.reg, b.reg);
        return valOf(r);
    }
    if (op == ".") {
        if (!isTriple(a.type) || !isTriple(b.type)) return bad();
        int r = temp(Type::Float, varying);
        emit(Op::Dot, e.loc, r, a.reg, b.reg);
        return valOf(r);
    }
    if (op == "^") {
        if (!isTriple(a.type) || !isTriple(b.type)) return bad();
        Type t = a.type == Type::Color ? Type::Color : Type::Vector;
        int r = temp(t, varying);
        emit(Op::Cross, e.loc, r, a.reg, b.reg);
        return valOf(r);
    }
    if (a.type == Type::String || b.type == Type::String) return bad();
    if (a.type == Type::Matrix && b.type == Type::Matrix && (op == "*" || op == "/")) {
        int r = temp(Type::Matrix, varying);
        emit(op == "*" ? Op::MatMul : Op::MatDiv, e.loc, r, a.reg, b.reg);
        return valOf(r);
    }
    Type t = common(a, b);
    if (t == Type::Void) return bad();
    // Matrices scale by a float entry by entry; float to matrix is not f * identity here.
    Val ca, cb;
    if (t == Type::Matrix) {
        if (op == "+" || op == "-") return bad();
        auto spread = [&](const Val& v) {
            if (v.type != Type::Float) return v;
            int r = temp(Type::Matrix, v.varying);
            emit(Op::Splat, e.loc, r, v.reg).comps = 16;
            return valOf(r);
        };
        ca = spread(a);
        cb = spread(b);
    } else {
        // A float beside a triple is used in every component as it is.
        ca = a.type == Type::Float && t != Type::Float ? a : convert(a, t, false, e.loc);
        cb = b.type == Type::Float && t != Type::Float ? b : convert(b, t, false, e.loc);
    }
    if (!ca.ok() || !cb.ok()) return {};
    // point - point is a vector; other mixes of point types keep the first one's.
    Type result = t;
    if (op == "-" && a.type == Type::Point && b.type == Type::Point) result = Type::Vector;
    int r = temp(result, varying);
    Op o = op == "+" ? Op::Add : op == "-" ? Op::Sub : op == "*" ? Op::Mul : Op::Div;
    Instr& ins = emit(o, e.loc, r, ca.reg, cb.reg);
    ins.comps = components(t);
    ins.scalarA = t != Type::Matrix && ca.type == Type::Float && t != Type::Float;
    ins.scalarB = t != Type::Matrix && cb.type == Type::Float && t != Type::Float;
    Val out = valOf(r);
    out.tuple = a.tuple && (b.tuple || b.type == Type::Float);
    return out;
}

Type Gen::common(const Val& a, const Val& b) {
    if (a.type == b.type) return a.type;
    if (a.type == Type::Float) return b.type;
    if (b.type == Type::Float) return a.type;
    if (pointLike(a.type) && pointLike(b.type)) return a.type;
    if (a.tuple && isTriple(b.type)) return b.type;
    if (b.tuple && isTriple(a.type)) return a.type;
    return Type::Void;
}

Val Gen::assign(const Node& e) {
    const Node& target = *e.kids[0];
    Val value;
    if (e.op == "=") {
        int reg = target.kind == NodeKind::Ident ? lookup(target.name) : -1;
        bool saved = uniformWanted_;
        uniformWanted_ = reg >= 0 && !p_.regs[size_t(reg)].varying;
        value = reg >= 0 ? exprWanting(*e.kids[1], p_.regs[size_t(reg)].type) : expr(*e.kids[1]);
        uniformWanted_ = saved;
    } else {
        // a op= b is a = a op b.
        Val lhs = expr(target);
        Type want = lhs.ok() ? operandWanted(e.op.substr(0, 1), lhs.type, lhs.type) : Type::Void;
        Val rhs = want == Type::Void ? expr(*e.kids[1]) : exprWanting(*e.kids[1], want);
        value = arithmetic(e.op.substr(0, 1), lhs, rhs, e.loc);
    }
    if (!value.ok()) return {};
    if (target.kind == NodeKind::Ident) {
        int reg = lookup(target.name);
        if (reg < 0) {
            error(target.loc, "undeclared variable '" + target.name + "'");
            return {};
        }
        auto global = p_.globals.find(target.name);
        if (global != p_.globals.end() && global->second == reg && isConstantGlobal(target.name)) {
            error(target.loc,
                  "'" + target.name + "' cannot be assigned in a " + p_.shaderType + " shader");
            return {};
        }
        store(reg, value, e.loc);
        return valOf(reg);
    }
    if (target.kind == NodeKind::Index) {
        const Node& arr = *target.kids[0];
        int reg = arr.kind == NodeKind::Ident ? lookup(arr.name) : -1;
        if (reg < 0 || !p_.regs[size_t(reg)].array) {
            error(target.loc, "only array variables can be indexed and assigned");
            return {};
        }
        const RegInfo ri = p_.regs[size_t(reg)];
        Val idx = convert(expr(*target.kids[1]), Type::Float, false, target.loc);
        checkUniformStore(ri, value, e.loc);
        if (idx.varying && !ri.varying)
            error(target.loc,
                  "a varying index cannot select an element of uniform '" + ri.name + "'");
        Val v = convert(value, ri.type, ri.varying, e.loc);
        if (!idx.ok() || !v.ok()) return {};
        emit(Op::IndexSet, e.loc, reg, v.reg, idx.reg).comps = components(ri.type);
        return v;
    }
    error(e.loc, "cannot assign to this");
    return {};
}

bool Gen::isConstantGlobal(const std::string& name) const {
    if (name == "E" || name == "ncomps" || name == "time" || name == "dtime") return true;
    const std::string& t = p_.shaderType;
    // P and N in surface shaders: displacement done in the surface shader (the Advanced
    // RenderMan book's displace.h); N in lights: Pixie's arealight normalises it.
    // I too is the shader's to normalise (Pixie's mirror: I = normalize(I)).
    if (t == "surface")
        return name == "Ng" || name == "s" || name == "t" || name == "u" || name == "v" ||
               name == "du" || name == "dv" || name == "dPdu" || name == "dPdv" || name == "L" ||
               name == "Cl" || name == "Ol";
    if (t == "light") return name != "Cl" && name != "Ol" && name != "L" && name != "N";
    if (t == "displacement") return name != "P" && name != "N";
    if (t == "volume") return name != "Ci" && name != "Oi";
    if (t == "imager") return name != "Ci" && name != "Oi" && name != "alpha";
    return false;
}

Val Gen::arithmetic(const std::string& op, Val a, Val b, const SourceLoc& loc) {
    if (!a.ok() || !b.ok()) return {};
    Type t = common(a, b);
    if (t == Type::Void || t == Type::String || a.array || b.array) {
        error(loc, "'" + op + "=' cannot combine a " + std::string(typeName(a.type)) + " and a " +
                       typeName(b.type));
        return {};
    }
    if (t == Type::Matrix) {
        error(loc, "'" + op + "=' on matrices is not supported; write m = m " + op + " x");
        return {};
    }
    Val ca = a.type == Type::Float && t != Type::Float ? a : convert(a, t, false, loc);
    Val cb = b.type == Type::Float && t != Type::Float ? b : convert(b, t, false, loc);
    int r = temp(t, a.varying || b.varying);
    Op o = op == "+" ? Op::Add : op == "-" ? Op::Sub : op == "*" ? Op::Mul : Op::Div;
    Instr& ins = emit(o, loc, r, ca.reg, cb.reg);
    ins.comps = components(t);
    ins.scalarA = ca.type == Type::Float && t != Type::Float;
    ins.scalarB = cb.type == Type::Float && t != Type::Float;
    return valOf(r);
}

Val Gen::ternary(const Node& e) {
    Val c = condition(*e.kids[0]);
    Val a = expr(*e.kids[1]), b = expr(*e.kids[2]);
    if (!c.ok() || !a.ok() || !b.ok()) return {};
    if (a.type == Type::String || b.type == Type::String) {
        // Strings are uniform: a uniform condition picks one by jumping.
        if (a.type != b.type) {
            error(e.loc, "'?:' branches differ: a string and a number");
            return {};
        }
        if (c.varying) {
            error(e.loc, "'?:' on strings needs a uniform condition (strings are uniform)");
            return {};
        }
        int r = temp(Type::String, false);
        int jump = here();
        emit(Op::JumpIfNot, e.loc, -1, c.reg);
        emit(Op::StrCopy, e.loc, r, a.reg);
        int skip = here();
        emit(Op::Jump, e.loc);
        (*out_)[size_t(jump)].target = here();
        emit(Op::StrCopy, e.loc, r, b.reg);
        (*out_)[size_t(skip)].target = here();
        return valOf(r);
    }
    Type t = common(a, b);
    if (t == Type::Void) {
        error(e.loc, std::string("'?:' branches differ: a ") + typeName(a.type) + " and a " +
                         typeName(b.type));
        return {};
    }
    Val ca = convert(a, t, false, e.loc), cb = convert(b, t, false, e.loc);
    int r = temp(t, c.varying || a.varying || b.varying);
    emit(Op::Select, e.loc, r, c.reg, ca.reg, cb.reg).comps = components(t);
    return valOf(r);
}

Val Gen::tuple(const Node& e) {
    std::vector<Val> parts;
    bool varying = false;
    for (const auto& k : e.kids) {
        Val v = convert(expr(*k), Type::Float, false, k->loc);
        if (!v.ok()) return {};
        varying = varying || v.varying;
        parts.push_back(v);
    }
    if (e.text == "{}") {
        error(e.loc, "{...} only initialises arrays");
        return {};
    }
    if (parts.size() == 16) {
        int r = temp(Type::Matrix, varying);
        Instr& ins = emit(Op::MakeMatrix, e.loc, r);
        for (const Val& v : parts) ins.args.push_back(v.reg);
        return valOf(r);
    }
    if (parts.size() != 3) return {};  // reported by the parser
    int r = temp(Type::Vector, varying);
    emit(Op::Make3, e.loc, r, parts[0].reg, parts[1].reg, parts[2].reg);
    Val out = valOf(r);
    out.tuple = true;
    return out;
}

Val Gen::cast(const Node& e) {
    Type to = typeOf(e.type.base);
    Val v = exprWanting(*e.kids[0], to);
    if (!v.ok()) return v;
    if (v.type == Type::String) {
        error(e.loc, std::string("cannot cast a string to a ") + typeName(to));
        return {};
    }
    Val c;
    if (isTriple(v.type) && isTriple(to)) {
        // An explicit cast reinterprets any triple.
        c = v;
        c.type = to;
        c.tuple = false;
    } else {
        c = convert(v, to, false, e.loc);
    }
    if (!c.ok() || e.text.empty()) return c;
    // A space: the value is in that space and becomes "current" (colours: "rgb"; a
    // matrix: its transformation followed by that space's to "current").
    if (to == Type::Matrix) {
        std::vector<Val> args = {valOf(stringConstant(e.text)), c};
        return callBuiltin("__matrixspace", args, e.loc);
    }
    const char* fn = to == Type::Color    ? "ctransform"
                     : to == Type::Point  ? "transform"
                     : to == Type::Vector ? "vtransform"
                     : to == Type::Normal ? "ntransform"
                                          : nullptr;
    if (!fn) {
        error(e.loc, std::string("a ") + typeName(to) + " cast takes no space name");
        return {};
    }
    std::vector<Val> args = {valOf(stringConstant(e.text)),
                             valOf(stringConstant(to == Type::Color ? "rgb" : "current")), c};
    return callBuiltin(fn, args, e.loc);
}

Val Gen::index(const Node& e) {
    Val arr = expr(*e.kids[0]);
    if (!arr.ok()) return {};
    // "map.tx"[1]: a texture's channel (texture calls will honour it with textures).
    if (arr.type == Type::String && !arr.array) return arr;
    // c[1], P[2]: a component of a colour or point (PRMan's RSL), as comp() reads it.
    if (!arr.array && (arr.type == Type::Color || arr.type == Type::Point ||
                       arr.type == Type::Vector || arr.type == Type::Normal)) {
        Val idx = convert(expr(*e.kids[1]), Type::Float, false, e.loc);
        if (!idx.ok()) return {};
        std::vector<Val> args = {arr, idx};
        return callBuiltin("comp", args, e.loc);
    }
    if (!arr.array) {
        error(e.loc, std::string("a ") + typeName(arr.type) + " cannot be indexed");
        return {};
    }
    Val idx = convert(expr(*e.kids[1]), Type::Float, false, e.loc);
    if (!idx.ok()) return {};
    int r = temp(arr.type, arr.varying || idx.varying);
    emit(Op::IndexGet, e.loc, r, arr.reg, idx.reg).comps = components(arr.type);
    return valOf(r);
}

Arg Gen::argFor(Type t) {
    switch (t) {
        case Type::Float:
            return Arg::Float;
        case Type::Color:
            return Arg::Color;
        case Type::Point:
        case Type::Vector:
        case Type::Normal:
            return Arg::Point;
        case Type::Matrix:
            return Arg::Matrix;
        case Type::String:
            return Arg::String;
        default:
            return Arg::Void;
    }
}

Val Gen::exprWanting(const Node& e, Type want) {
    if (e.kind == NodeKind::Binary) return binary(e, want);
    if (e.kind == NodeKind::Unary && e.op == "-") {
        // -texture(...) in a float context is a float texture.
        wantUnary_ = want;
        Val v = unary(e);
        wantUnary_ = Type::Void;
        return v;
    }
    if (e.kind == NodeKind::Call) preferResult_ = argFor(want);
    Val v = expr(e);
    preferResult_ = Arg::Void;
    return v;
}

Type Gen::typeHint(const Node& e) const {
    switch (e.kind) {
        case NodeKind::Number:
            return Type::Float;
        case NodeKind::String:
            return Type::String;
        case NodeKind::Ident: {
            for (auto it = scopes_.rbegin(); it != scopes_.rend(); ++it)
                if (auto f = it->find(e.name); f != it->end())
                    return p_.regs[size_t(f->second)].type;
            for (const GlobalSpec& spec : globalsFor(p_.shaderType))
                if (e.name == spec.name) return spec.type;
            double c;
            return namedConstant(e.name, c) ? Type::Float : Type::Void;
        }
        case NodeKind::Cast:
            return typeOf(e.type.base);
        case NodeKind::Index:
            return e.kids.empty() ? Type::Void : typeHint(*e.kids[0]);
        case NodeKind::Unary:
            return e.op == "!" ? Type::Float : typeHint(*e.kids[0]);
        case NodeKind::Assign:
            return typeHint(*e.kids[0]);
        case NodeKind::Ternary: {
            Type a = typeHint(*e.kids[1]);
            return a != Type::Void ? a : typeHint(*e.kids[2]);
        }
        case NodeKind::Call: {
            if (const Node* f = findFunction(e.name)) return typeOf(f->type.base);
            Type only = Type::Void;
            bool first = true;
            for (const Builtin& b : builtins()) {
                if (e.name != b.name) continue;
                if (b.result == Arg::Triple) {
                    // normalize(N), Du(P): the first triple argument's type.
                    for (const auto& k : e.kids)
                        if (Type t = typeHint(*k); isTriple(t)) return t;
                    return Type::Void;
                }
                Type t = b.result == Arg::Float    ? Type::Float
                         : b.result == Arg::Color  ? Type::Color
                         : b.result == Arg::Point  ? Type::Point
                         : b.result == Arg::Matrix ? Type::Matrix
                         : b.result == Arg::String ? Type::String
                                                   : Type::Void;
                if (first)
                    only = t;
                else if (only != t)
                    only = Type::Void;
                first = false;
            }
            return only;
        }
        case NodeKind::Binary: {
            const std::string& op = e.op;
            if (op == "." || op == "==" || op == "!=" || op == "<" || op == "<=" || op == ">" ||
                op == ">=" || op == "&&" || op == "||")
                return Type::Float;
            if (op == "^") return Type::Vector;
            Type a = typeHint(*e.kids[0]), b = typeHint(*e.kids[1]);
            if (pointLike(a)) return a;
            if (pointLike(b)) return b;
            if (a == Type::Color || b == Type::Color) return Type::Color;
            if (a == Type::Matrix || b == Type::Matrix) return Type::Matrix;
            return a == Type::Float && b == Type::Float ? Type::Float : Type::Void;
        }
        default:
            return Type::Void;
    }
}

Type Gen::operandWanted(const std::string& op, Type other, Type whole) {
    if (op == "." || op == "^") return Type::Vector;
    if (op != "+" && op != "-" && op != "*" && op != "/") return Type::Void;
    if (pointLike(other)) return (op == "*" || op == "/") ? Type::Float : other;
    if (other == Type::Color) return Type::Color;
    if (other == Type::Float || other == Type::Void) return whole;
    return Type::Void;
}

Val Gen::call(const Node& e) {
    Arg prefer = preferResult_;
    preferResult_ = Arg::Void;
    if (const Node* fn = findFunction(e.name)) return inlineCall(*fn, e);
    std::vector<Val> args;
    for (const auto& k : e.kids) {
        args.push_back(expr(*k));
        if (!args.back().ok()) return {};
    }
    // spline([basis,] x, values[]): the array's elements are the control values.
    if (e.name == "spline" && !args.empty() && args.back().array > 0) {
        Val arr = args.back();
        args.pop_back();
        for (int k = 0; k < arr.array; ++k) {
            int r = temp(arr.type, arr.varying);
            emit(Op::IndexGet, e.loc, r, arr.reg, constant(float(k))).comps = components(arr.type);
            args.push_back(valOf(r));
        }
    }
    // texture("map"[1], ...): the channel to start from travels as a "__channel" option.
    const bool lookup = e.name == "texture" || e.name == "environment" || e.name == "shadow";
    if (lookup && !e.kids.empty() && e.kids[0]->kind == NodeKind::Index) {
        Val channel = convert(expr(*e.kids[0]->kids[1]), Type::Float, false, e.loc);
        if (!channel.ok()) return {};
        if (channel.varying) {
            error(e.loc, "a texture channel must be uniform");
            return {};
        }
        args.push_back(valOf(stringConstant("__channel")));
        args.push_back(channel);
    }
    return callBuiltin(e.name, args, e.loc, prefer);
}

bool Gen::matches(Arg want, const Val& v) {
    if (want == Arg::Output) return true;  // any variable, arrays too
    if (v.array) return false;
    switch (want) {
        case Arg::Float:
            return v.type == Type::Float;
        case Arg::Color:
            return v.type == Type::Color || v.type == Type::Float || v.tuple;
        case Arg::Point:
            return pointLike(v.type) || v.type == Type::Float;
        case Arg::Triple:
            return isTriple(v.type) || v.type == Type::Float;
        case Arg::Matrix:
            return v.type == Type::Matrix;
        case Arg::String:
            return v.type == Type::String;
        case Arg::Void:
            return false;
        case Arg::Output:
            return true;  // checked to be a variable below
    }
    return false;
}

int Gen::exactness(Arg want, const Val& v) {
    switch (want) {
        case Arg::Float:
            return v.type == Type::Float ? 2 : 0;
        case Arg::Color:
            return v.type == Type::Color ? 2 : v.tuple ? 1 : 0;
        case Arg::Point:
            return pointLike(v.type) ? 2 : 0;
        case Arg::Triple:
            return isTriple(v.type) ? 2 : 0;
        default:
            return 2;
    }
}

Val Gen::callBuiltin(const std::string& name, std::vector<Val>& args, const SourceLoc& loc,
                     Arg prefer) {
    const std::vector<Builtin>& table = builtins();
    int best = -1, bestScore = -1;
    bool known = false;
    for (size_t k = 0; k < table.size(); ++k) {
        const Builtin& b = table[k];
        if (name != b.name) continue;
        known = true;
        if (args.size() < b.args.size()) continue;
        if (args.size() > b.args.size() && !b.optionalPairs && !b.variadic) continue;
        if (b.optionalPairs && (args.size() - b.args.size()) % 2) continue;
        int score = 0;
        bool ok = true;
        for (size_t i = 0; i < b.args.size() && ok; ++i) {
            ok = matches(b.args[i], args[i]);
            score += exactness(b.args[i], args[i]);
        }
        for (size_t i = b.args.size(); ok && b.optionalPairs && i < args.size(); i += 2)
            ok = args[i].type == Type::String;
        // concat joins strings only.
        for (size_t i = b.args.size(); ok && b.variadic && b.result == Arg::String &&
                                       std::string(b.name) == "concat" && i < args.size();
             ++i)
            ok = args[i].type == Type::String;
        if (prefer != Arg::Void && b.result == prefer) score += 100;
        // A point is wanted and no version makes one: a float promotes to it, a colour not.
        else if (prefer == Arg::Point && b.result == Arg::Float)
            score += 50;
        if (ok && score > bestScore) {
            best = int(k);
            bestScore = score;
        }
    }
    if (best < 0) {
        if (!known) {
            error(loc, "unknown function '" + name + "'");
        } else {
            std::string given;
            for (const Val& v : args)
                given += std::string(given.empty() ? "" : ", ") + typeName(v.type) +
                         (v.array ? "[]" : "");
            error(loc, "no version of '" + name + "' takes (" + given + ")");
        }
        return {};
    }
    const Builtin& b = table[size_t(best)];
    // Arguments converted to the signature's types.
    Type firstTriple = Type::Vector;
    for (size_t i = 0; i < b.args.size(); ++i)
        if (b.args[i] == Arg::Triple && isTriple(args[i].type)) {
            firstTriple = args[i].type;
            break;
        }
    bool varying = b.alwaysVarying && !(uniformWanted_ && name == "random");
    std::vector<int> regs;
    for (size_t i = 0; i < args.size(); ++i) {
        Val v = args[i];
        if (i < b.args.size() && b.args[i] == Arg::Output) {
            const RegInfo& ri = p_.regs[size_t(v.reg)];
            bool global = p_.globals.count(ri.name) && p_.globals.at(ri.name) == v.reg;
            if (ri.name.empty() || (global && isConstantGlobal(ri.name))) {
                error(loc, std::string("argument ") + std::to_string(i + 1) + " of '" + name +
                               "' must be a variable (the call sets it)");
                return {};
            }
        }
        if (i < b.args.size()) {
            switch (b.args[i]) {
                case Arg::Float:
                    v = convert(v, Type::Float, false, loc);
                    break;
                case Arg::Color:
                    v = convert(v, Type::Color, false, loc);
                    break;
                case Arg::Point:
                    if (v.type == Type::Float) v = convert(v, Type::Point, false, loc);
                    break;
                case Arg::Triple:
                    if (!isTriple(v.type)) v = convert(v, firstTriple, false, loc);
                    break;
                default:
                    break;
            }
        }
        if (!v.ok()) return {};
        // What a call sets does not make its result vary.
        if (!(i < b.args.size() && b.args[i] == Arg::Output)) varying = varying || v.varying;
        regs.push_back(v.reg);
    }
    Type rt = Type::Void;
    switch (b.result) {
        case Arg::Float:
            rt = Type::Float;
            break;
        case Arg::Color:
            rt = Type::Color;
            break;
        case Arg::Point:
            rt = Type::Point;
            break;
        case Arg::Triple:
            rt = firstTriple;
            break;
        case Arg::Matrix:
            rt = Type::Matrix;
            break;
        case Arg::String:
            rt = Type::String;
            break;
        case Arg::Void:
        case Arg::Output:
            rt = Type::Void;
            break;
    }
    if (rt == Type::String) varying = false;
    // Results of vector-valued geometry keep point/vector/normal as RSL types them.
    if (name == "normalize" || name == "faceforward" || name == "reflect" || name == "refract" ||
        name == "calculatenormal")
        rt = name == "calculatenormal" ? Type::Normal
             : name == "faceforward"   ? (isTriple(args[0].type) ? args[0].type : Type::Vector)
             : name == "normalize"     ? (args[0].type == Type::Point ? Type::Vector : args[0].type)
                                       : Type::Vector;
    int dst = rt == Type::Void ? -1 : temp(rt, varying);
    Instr& ins = emit(Op::Call, loc, dst);
    ins.fn = best;
    ins.args = regs;
    ins.comps = components(rt);
    return dst < 0 ? Val{constant(0), Type::Void, false, 0} : valOf(dst);
}

bool Gen::readsVarying(const Node& n, int depth) const {
    if (depth > 16) return true;  // deep or recursive: assume the worst
    switch (n.kind) {
        case NodeKind::Ident:
            for (const GlobalSpec& g : globalsFor(p_.shaderType))
                if (n.name == g.name && g.varying) return true;
            break;
        case NodeKind::VarDecl:
            if (n.type.detail != Detail::Uniform && n.type.base != "string") return true;
            break;
        case NodeKind::Call:
            for (const Builtin& b : builtins())
                if (n.name == b.name && b.alwaysVarying) return true;
            if (const Node* f = findFunction(n.name))
                if (readsVarying(*f->kids[1], depth + 1)) return true;
            break;
        case NodeKind::Illuminance:
        case NodeKind::Gather:
        case NodeKind::Illuminate:
        case NodeKind::Solar:
            return true;
        default:
            break;
    }
    for (const auto& k : n.kids)
        if (readsVarying(*k, depth)) return true;
    return false;
}

bool Gen::assigns(const Node& n, const std::string& name) const {
    auto names = [&](const Node& k) {
        return (k.kind == NodeKind::Ident && k.name == name) ||
               (k.kind == NodeKind::Index && k.kids[0]->kind == NodeKind::Ident &&
                k.kids[0]->name == name);
    };
    if (n.kind == NodeKind::Assign && names(*n.kids[0])) return true;
    if (n.kind == NodeKind::Call) {
        for (size_t i = 0; i < n.kids.size(); ++i) {
            if (!names(*n.kids[i])) continue;
            for (const Builtin& b : builtins())
                if (n.name == b.name && i < b.args.size() && b.args[i] == Arg::Output) return true;
            if (const Node* f = findFunction(n.name))
                if (i < f->kids[0]->kids.size() && f->kids[0]->kids[i]->type.output) return true;
        }
    }
    for (const auto& k : n.kids)
        if (assigns(*k, name)) return true;
    return false;
}

Val Gen::inlineCall(const Node& fn, const Node& call) {
    const auto& formals = fn.kids[0]->kids;
    if (formals.size() != call.kids.size()) {
        error(call.loc, "'" + fn.name + "' takes " + std::to_string(formals.size()) +
                            " arguments, given " + std::to_string(call.kids.size()));
        return {};
    }
    if (++inlineDepth_ > 64) {
        --inlineDepth_;
        error(call.loc, "'" + fn.name +
                            "' calls itself (shading-language functions cannot "
                            "recurse)");
        return {};
    }
    std::map<std::string, int> scope;
    bool anyVarying = false;
    for (size_t i = 0; i < formals.size(); ++i) {
        const Node& f = *formals[i];
        Type t = typeOf(f.type.base);
        Val a = expr(*call.kids[i]);
        if (!a.ok()) {
            --inlineDepth_;
            return {};
        }
        anyVarying = anyVarying || a.varying;
        if (f.type.output) {
            // Output parameters are the caller's variables themselves.
            const Node& arg = *call.kids[i];
            int reg = arg.kind == NodeKind::Ident ? lookup(arg.name) : -1;
            if (reg < 0) {
                error(arg.loc,
                      "output parameter '" + f.name + "' of '" + fn.name + "' needs a variable");
                --inlineDepth_;
                return {};
            }
            const RegInfo& ri = p_.regs[size_t(reg)];
            if (!(ri.type == t || (pointLike(ri.type) && pointLike(t)))) {
                error(arg.loc, "output parameter '" + f.name + "' is a " + typeName(t) +
                                   ", given a " + typeName(ri.type));
                --inlineDepth_;
                return {};
            }
            scope[f.name] = reg;
            continue;
        }
        // A parameter is the callee's own variable: of default detail it takes the
        // argument's, or varying where the body assigns it (it may give it a varying value).
        bool varying =
            f.type.detail == Detail::Varying ||
            (f.type.detail == Detail::Default && (a.varying || assigns(*fn.kids[1], f.name)));
        if (f.type.detail == Detail::Uniform && a.varying)
            error(call.kids[i]->loc, "'" + fn.name + "' wants a uniform '" + f.name + "'");
        int reg = newReg(t, varying, std::max(0, f.type.arraySize), f.name);
        if (f.type.arraySize >= 0 && a.array) {
            p_.regs[size_t(reg)].array = a.array;
            p_.regs[size_t(reg)].varying = a.varying;
        }
        anyVarying = anyVarying || p_.regs[size_t(reg)].varying;
        store(reg, a, call.kids[i]->loc);
        scope[f.name] = reg;
    }
    Type rt = typeOf(fn.type.base);
    int result = -1;
    if (rt != Type::Void) {
        // Uniform only when nothing in it can vary: uniform arguments, no varying globals,
        // no locals of default (varying) detail, no lighting.
        bool varying =
            fn.type.detail == Detail::Varying ||
            (fn.type.detail == Detail::Default && (anyVarying || readsVarying(*fn.kids[1])));
        result = newReg(rt, varying);
    }
    // The body sees only its parameters and the variables of where it was defined (extern).
    scopes_.push_back(std::move(scope));
    funcScopes_.emplace_back();
    functions_.push_back(FunctionContext{result, rt});
    int savedLoops = loopDepth_;
    loopDepth_ = 0;
    // The caller's temporaries stay live across the body: its statements release only their
    // own (else `f(a) + f(b) + f(c)` hands the running sum to the third body as scratch).
    std::vector<int> callerTemps = std::move(stmtTemps_);
    stmtTemps_.clear();
    emit(Op::FuncBegin, call.loc);
    for (const auto& s : fn.kids[1]->kids) statement(*s);
    emit(Op::FuncEnd, call.loc);
    releaseTemps();
    stmtTemps_ = std::move(callerTemps);
    loopDepth_ = savedLoops;
    functions_.pop_back();
    funcScopes_.pop_back();
    scopes_.pop_back();
    --inlineDepth_;
    if (result < 0) return Val{constant(0), Type::Void, false, 0};
    return valOf(result);
}

}  // namespace reyes::sl::codegen
