// Type checking and code generation: a shader's syntax tree to a Program. Types follow RISpec
// 3.2 §11: float promotes to any triple, point, vector and normal convert to each other, colour
// stays colour; uniform values promote to varying, never the reverse. Parameters are uniform
// and locals varying unless declared otherwise. User functions are inlined at each call.
// This file: the shader's frame, registers, constants, conversions and name lookup; statements
// and expressions are in sl_codegen_statements.cpp and sl_codegen_expressions.cpp.
#include "shading/sl_codegen_gen.h"

namespace reyes::sl {

const char* typeName(Type t) {
    switch (t) {
        case Type::Float: return "float";
        case Type::Color: return "color";
        case Type::Point: return "point";
        case Type::Vector: return "vector";
        case Type::Normal: return "normal";
        case Type::Matrix: return "matrix";
        case Type::String: return "string";
        case Type::Void: return "void";
    }
    return "?";
}

namespace codegen {

bool Gen::shader(const Node& s, const std::vector<const Node*>& functions) {
    p_.name = s.name;
    p_.shaderType = s.text;
    scopes_.emplace_back();
    funcScopes_.emplace_back();
    for (const Node* f : functions) funcScopes_.back()[f->name] = f;
    // Parameters: uniform unless declared varying; defaults run before the body.
    out_ = &p_.defaults;
    for (const auto& d : s.kids[0]->kids) {
        Type t = typeOf(d->type.base);
        bool varying = d->type.detail == Detail::Varying ||
                       (d->type.detail == Detail::Default &&
                        std::find(varyingParams_.begin(), varyingParams_.end(), d->name) !=
                            varyingParams_.end());
        if (t == Type::Void) {
            error(d->loc, "parameter '" + d->name + "' cannot be void");
            continue;
        }
        if (scopes_.back().count(d->name))
            error(d->loc, "parameter '" + d->name + "' is declared twice");
        int reg = newReg(t, varying, std::max(0, d->type.arraySize), d->name);
        scopes_.back()[d->name] = reg;
        p_.params.push_back(ShaderParam{d->name, reg, d->type.output, here(), here()});
        if (d->kids.empty()) {
            error(d->loc, "parameter '" + d->name + "' needs a default value");
            continue;
        }
        initialise(reg, *d->kids[0], d->kids[0]->loc);
        releaseTemps();
        p_.params.back().defaultEnd = here();
    }
    out_ = &p_.code;
    emit(Op::FuncBegin, s.loc);  // the shader body is a function: return leaves it
    functions_.push_back(FunctionContext{-1, Type::Void});
    block(*s.kids[1], false);
    functions_.pop_back();
    emit(Op::FuncEnd, s.loc);
    return diag_.errorCount() == errorsAtStart_;
}

void Gen::error(const SourceLoc& loc, const std::string& m) {
    diag_.error(loc, m);
}

int Gen::newReg(Type t, bool varying, int array, const std::string& name) {
    p_.regs.push_back(RegInfo{t, varying, array, name});
    return int(p_.regs.size()) - 1;
}

int Gen::temp(Type t, bool varying) {
    auto key = std::make_pair(int(t), varying);
    auto& free = freeTemps_[key];
    int r;
    if (!free.empty()) {
        r = free.back();
        free.pop_back();
    } else {
        r = newReg(t, varying);
    }
    stmtTemps_.push_back(r);
    return r;
}

void Gen::releaseTemps() {
    for (int r : stmtTemps_) {
        const RegInfo& ri = p_.regs[size_t(r)];
        freeTemps_[std::make_pair(int(ri.type), ri.varying)].push_back(r);
    }
    stmtTemps_.clear();
}

Instr& Gen::emit(Op op, const SourceLoc& loc, int dst, int a, int b, int c) {
    Instr ins;
    ins.op = op;
    ins.dst = dst;
    ins.a = a;
    ins.b = b;
    ins.c = c;
    ins.loc = loc;
    out_->push_back(std::move(ins));
    return out_->back();
}

int Gen::here() const {
    return int(out_->size());
}

int Gen::constant(float v) {
    auto it = floatConsts_.find(v);
    if (it != floatConsts_.end()) return it->second;
    int r = newReg(Type::Float, false);
    p_.floatConstants.emplace_back(r, std::vector<float>{v});
    floatConsts_[v] = r;
    return r;
}

int Gen::stringConstant(const std::string& s) {
    auto it = stringConsts_.find(s);
    if (it != stringConsts_.end()) return it->second;
    int r = newReg(Type::String, false);
    p_.stringConstants.emplace_back(r, s);
    stringConsts_[s] = r;
    return r;
}

Val Gen::valOf(int reg) const {
    const RegInfo& ri = p_.regs[size_t(reg)];
    return Val{reg, ri.type, ri.varying, ri.array};
}

bool Gen::convertible(const Val& v, Type to) {
    if (v.type == to) return true;
    if (v.type == Type::Float && (isTriple(to) || to == Type::Matrix)) return true;
    if (pointLike(v.type) && pointLike(to)) return true;
    if (v.tuple && isTriple(to)) return true;
    return false;
}

Val Gen::convert(const Val& v, Type to, bool varying, const SourceLoc& loc) {
    if (!v.ok()) return v;
    if (v.array) {
        error(loc, "an array cannot be used as a single value here");
        return {};
    }
    if (!convertible(v, to)) {
        error(loc, std::string("cannot use a ") + typeName(v.type) + " as a " + typeName(to));
        return {};
    }
    bool needVarying = varying && !v.varying;
    if (v.type == Type::Float && to != Type::Float) {
        int r = temp(to, v.varying || varying);
        emit(to == Type::Matrix ? Op::SplatMatrix : Op::Splat, loc, r, v.reg).comps =
            components(to);
        return valOf(r);
    }
    if (v.type == to && !needVarying) return v;
    if (!needVarying) {
        Val same = v;  // point, vector and normal share their representation
        same.type = to;
        same.tuple = false;
        return same;
    }
    int r = temp(to, true);
    if (to == Type::String)
        emit(Op::StrCopy, loc, r, v.reg);
    else
        emit(Op::Copy, loc, r, v.reg).comps = components(to);
    return valOf(r);
}

int Gen::lookup(const std::string& name) {
    for (auto it = scopes_.rbegin(); it != scopes_.rend(); ++it) {
        auto f = it->find(name);
        if (f != it->end()) return f->second;
    }
    auto g = p_.globals.find(name);
    if (g != p_.globals.end()) return g->second;
    for (const GlobalSpec& spec : globalsFor(p_.shaderType)) {
        if (name == spec.name) {
            int r = newReg(spec.type, spec.varying, 0, name);
            p_.regs[size_t(r)].global = true;
            p_.globals[name] = r;
            return r;
        }
    }
    return -1;
}

const Node* Gen::findFunction(const std::string& name) const {
    for (auto it = funcScopes_.rbegin(); it != funcScopes_.rend(); ++it) {
        auto f = it->find(name);
        if (f != it->end()) return f->second;
    }
    return nullptr;
}

}  // namespace codegen

using codegen::Gen;

std::shared_ptr<Program> generate(const Node& shader, const std::vector<const Node*>& functions,
                                  Diagnostics& diag,
                                  const std::vector<std::string>& varyingParams) {
    auto p = std::make_shared<Program>();
    Gen g(*p, diag, varyingParams);
    if (!g.shader(shader, functions)) return nullptr;
    p->written.assign(p->regs.size(), 0);
    const auto& table = builtins();
    for (const Instr& in : p->code) {
        if (in.dst >= 0 && size_t(in.dst) < p->written.size()) p->written[size_t(in.dst)] = 1;
        if (in.op != Op::Call || in.fn < 0 || size_t(in.fn) >= table.size()) continue;
        const Builtin& b = table[size_t(in.fn)];
        for (size_t a = 0; a < in.args.size() && a < b.args.size(); ++a)
            if (b.args[a] == Arg::Output && in.args[a] >= 0) p->written[size_t(in.args[a])] = 1;
    }
    return p;
}

}  // namespace reyes::sl
