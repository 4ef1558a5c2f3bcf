// Code generation of statements: blocks, declarations, stores, if, loops, return,
// illuminance, gather and the light blocks.
#include "shading/sl_codegen_gen.h"

namespace reyes::sl::codegen {

void Gen::block(const Node& b, bool scoped) {
    if (scoped) {
        scopes_.emplace_back();
        funcScopes_.emplace_back();
    }
    for (const auto& s : b.kids) statement(*s);
    if (scoped) {
        scopes_.pop_back();
        funcScopes_.pop_back();
    }
}

void Gen::statement(const Node& s) {
    switch (s.kind) {
        case NodeKind::Block:
            block(s);
            break;
        case NodeKind::Empty:
            break;
        case NodeKind::DeclStmt:
            for (const auto& d : s.kids) declare(*d);
            break;
        case NodeKind::ExprStmt:
            expr(*s.kids[0]);
            break;
        case NodeKind::Function:
            funcScopes_.back()[s.name] = &s;
            break;
        case NodeKind::If:
            ifStatement(s);
            break;
        case NodeKind::While:
        case NodeKind::For:
            loop(s);
            break;
        case NodeKind::Break:
        case NodeKind::Continue:
            if (loopDepth_ < int(s.number)) {
                error(s.loc, std::string(s.kind == NodeKind::Break ? "break" : "continue") +
                                 (loopDepth_ == 0 ? " outside a loop"
                                                  : " leaves more loops than there are"));
                break;
            }
            emit(s.kind == NodeKind::Break ? Op::Break : Op::Continue, s.loc, -1, -1,
                 int(s.number));
            break;
        case NodeKind::Return:
            returnStatement(s);
            break;
        case NodeKind::Illuminance:
            illuminance(s);
            break;
        case NodeKind::Gather:
            gather(s);
            break;
        case NodeKind::Illuminate:
        case NodeKind::Solar:
            lightBlock(s);
            break;
        default:
            error(s.loc, std::string("unexpected ") + nodeKindName(s.kind));
            break;
    }
    releaseTemps();
}

void Gen::declare(const Node& d) {
    Type t = typeOf(d.type.base);
    if (t == Type::Void) {
        error(d.loc, "variable '" + d.name + "' cannot be void");
        return;
    }
    if (d.type.isExtern) {
        // A nested function's access to a variable of an enclosing scope.
        if (lookup(d.name) < 0) error(d.loc, "extern '" + d.name + "': no such variable outside");
        return;
    }
    if (scopes_.back().count(d.name)) {
        // A local of the shader body named like a parameter hides it (Aqsis's compiler
        // takes it; shaders such as K-3D's mondometal declare `float roughness` again).
        const bool parameter =
            scopes_.size() == 1 &&
            std::any_of(p_.params.begin(), p_.params.end(),
                        [&](const ShaderParam& sp) { return sp.name == d.name; });
        if (!parameter) {
            error(d.loc, "'" + d.name + "' is already declared in this scope");
            return;
        }
        diag_.warning(d.loc, "'" + d.name + "' hides the shader parameter of that name");
    }
    if (d.type.arraySize == 0) {
        error(d.loc, "array '" + d.name + "' needs a size");
        return;
    }
    bool varying = d.type.detail != Detail::Uniform && t != Type::String;
    int reg = newReg(t, varying, std::max(0, d.type.arraySize), d.name);
    scopes_.back()[d.name] = reg;
    if (!d.kids.empty()) initialise(reg, *d.kids[0], d.kids[0]->loc);
}

void Gen::initialise(int reg, const Node& init, const SourceLoc& loc) {
    const RegInfo ri = p_.regs[size_t(reg)];
    if (init.kind == NodeKind::Tuple && init.text == "{}") {
        if (!ri.array) {
            error(loc, "'" + ri.name + "' is not an array: {...} cannot initialise it");
            return;
        }
        if (int(init.kids.size()) != ri.array) {
            error(loc, "'" + ri.name + "' has " + std::to_string(ri.array) + " elements, given " +
                           std::to_string(init.kids.size()));
            return;
        }
        for (size_t e = 0; e < init.kids.size(); ++e) {
            Val v = convert(expr(*init.kids[e]), ri.type, ri.varying, loc);
            if (!v.ok()) return;
            checkUniformStore(ri, v, loc);
            emit(Op::IndexSet, loc, reg, v.reg, constant(float(e))).comps = components(ri.type);
        }
        return;
    }
    // random() for a uniform variable is one number for the grid (PRMan's rule).
    bool saved = uniformWanted_;
    uniformWanted_ = !ri.varying;
    Val v = exprWanting(init, ri.type);
    uniformWanted_ = saved;
    store(reg, v, loc);
}

void Gen::checkUniformStore(const RegInfo& target, const Val& v, const SourceLoc& loc) {
    if (!target.varying && v.varying)
        error(loc, "cannot assign a varying value to uniform '" +
                       (target.name.empty() ? std::string("(a uniform result)") : target.name) +
                       "'");
}

void Gen::store(int reg, Val v, const SourceLoc& loc) {
    if (!v.ok()) return;
    const RegInfo ri = p_.regs[size_t(reg)];
    if (ri.array) {
        if (v.array != ri.array || v.type != ri.type) {
            error(loc, "cannot assign to array '" + ri.name + "' from a different value");
            return;
        }
        for (int e = 0; e < ri.array; ++e) {
            int tmp = temp(ri.type, v.varying);
            emit(Op::IndexGet, loc, tmp, v.reg, constant(float(e))).comps = components(ri.type);
            emit(Op::IndexSet, loc, reg, tmp, constant(float(e))).comps = components(ri.type);
        }
        return;
    }
    checkUniformStore(ri, v, loc);
    Val c = convert(v, ri.type, ri.varying, loc);
    if (!c.ok() || c.reg == reg) return;
    // A temporary the last instruction just made: make it there directly (no copy). Only
    // where every point the copy would write is one the instruction writes (same detail),
    // and where the instruction does not read the target (or reads it point by point).
    if (!out_->empty() && c.reg >= 0 && p_.regs[size_t(c.reg)].name.empty() &&
        out_->back().dst == c.reg && p_.regs[size_t(c.reg)].varying == ri.varying &&
        p_.regs[size_t(c.reg)].type == ri.type && !ri.array && ri.type != Type::String &&
        out_->back().op != Op::IndexGet) {
        Instr& last = out_->back();
        bool readsTarget = last.a == reg || last.b == reg || last.c == reg;
        for (int r : last.args) readsTarget = readsTarget || r == reg;
        if (!readsTarget || isElementwise(last.op)) {
            last.dst = reg;
            return;
        }
    }
    if (ri.type == Type::String)
        emit(Op::StrCopy, loc, reg, c.reg);
    else
        emit(Op::Copy, loc, reg, c.reg).comps = components(ri.type);
}

bool Gen::isElementwise(Op op) {
    return op == Op::Add || op == Op::Sub || op == Op::Mul || op == Op::Div || op == Op::Neg ||
           op == Op::Copy;
}

void Gen::ifStatement(const Node& s) {
    Val c = condition(*s.kids[0]);
    if (!c.ok()) return;
    if (!c.varying) {
        int jump = here();
        emit(Op::JumpIfNot, s.loc, -1, c.reg);
        statement(*s.kids[1]);
        if (s.kids.size() > 2) {
            int skip = here();
            emit(Op::Jump, s.loc);
            (*out_)[size_t(jump)].target = here();
            statement(*s.kids[2]);
            (*out_)[size_t(skip)].target = here();
        } else {
            (*out_)[size_t(jump)].target = here();
        }
        return;
    }
    int begin = here();
    emit(Op::IfBegin, s.loc, -1, c.reg);
    ++varyingDepth_;
    statement(*s.kids[1]);
    int elseAt = here();
    emit(Op::Else, s.loc, -1, c.reg);
    (*out_)[size_t(begin)].target = elseAt;
    if (s.kids.size() > 2) statement(*s.kids[2]);
    --varyingDepth_;
    (*out_)[size_t(elseAt)].target = here();
    emit(Op::IfEnd, s.loc);
}

Val Gen::condition(const Node& e) {
    Val c = expr(e);
    if (!c.ok()) return c;
    if (c.type != Type::Float || c.array) {
        error(e.loc,
              std::string("a condition must be a float (a comparison), not a ") + typeName(c.type));
        return {};
    }
    return c;
}

void Gen::loop(const Node& s) {
    const bool isFor = s.kind == NodeKind::For;
    scopes_.emplace_back();
    if (isFor) statement(*s.kids[0]);
    emit(Op::LoopBegin, s.loc);
    int condAt = here();
    const Node& condNode = isFor ? *s.kids[1] : *s.kids[0];
    Val c;
    if (condNode.kind == NodeKind::Empty)
        c = valOf(constant(1));
    else
        c = condition(condNode);
    if (!c.ok()) {
        scopes_.pop_back();
        return;
    }
    int test = here();
    emit(Op::LoopCond, s.loc, -1, c.reg);
    releaseTemps();
    ++loopDepth_;
    if (c.varying) ++varyingDepth_;
    // A uniform condition may still meet varying breaks: the frame keeps masks either way.
    statement(isFor ? *s.kids[3] : *s.kids[1]);
    emit(Op::LoopStep, s.loc);
    if (isFor) statement(*s.kids[2]);
    if (c.varying) --varyingDepth_;
    --loopDepth_;
    emit(Op::Jump, s.loc).target = condAt;
    (*out_)[size_t(test)].target = here();
    emit(Op::LoopEnd, s.loc);
    scopes_.pop_back();
}

void Gen::returnStatement(const Node& s) {
    if (functions_.empty()) return;
    const FunctionContext f = functions_.back();  // a copy: expr() may grow the stack
    if (!s.kids.empty()) {
        if (f.type == Type::Void) {
            error(s.loc, "a void function or shader returns no value");
            return;
        }
        store(f.result, expr(*s.kids[0]), s.loc);
    } else if (f.type != Type::Void) {
        error(s.loc, std::string("return needs a ") + typeName(f.type) + " value");
    }
    emit(Op::Return, s.loc);
}

void Gen::illuminance(const Node& s) {
    if (p_.shaderType != "surface" && p_.shaderType != "volume") {
        error(s.loc, "illuminance is for surface and volume shaders");
        return;
    }
    // (P), (P, axis, angle), ("category", P), ("category", P, axis, angle)
    size_t nargs = s.kids.size() - 1;
    std::vector<Val> a;
    for (size_t k = 0; k < nargs; ++k) a.push_back(expr(*s.kids[k]));
    for (const Val& v : a)
        if (!v.ok()) return;
    int category = -1;
    size_t first = 0;
    if (!a.empty() && a[0].type == Type::String) {
        category = a[0].reg;
        first = 1;
    }
    size_t rest = a.size() - first;
    if (rest != 1 && rest != 3) {
        error(s.loc,
              "illuminance takes (position) or (position, axis, angle), after an "
              "optional category");
        return;
    }
    Val P = convert(a[first], Type::Point, true, s.loc);
    Val axis, angle;
    if (rest == 3) {
        axis = convert(a[first + 1], Type::Vector, true, s.loc);
        angle = convert(a[first + 2], Type::Float, false, s.loc);
        if (!axis.ok() || !angle.ok()) return;
    }
    lookup("L");
    lookup("Cl");
    lookup("Ol");
    Instr& begin = emit(Op::IllumBegin, s.loc);
    begin.args = {category, P.reg, axis.ok() ? axis.reg : -1, angle.ok() ? angle.reg : -1};
    int next = here();
    emit(Op::IllumNext, s.loc);
    ++varyingDepth_;
    releaseTemps();
    // The operands must outlive the loop: keep them out of the free lists.
    statement(*s.kids.back());
    --varyingDepth_;
    emit(Op::Jump, s.loc).target = next;
    (*out_)[size_t(next)].target = here();
    emit(Op::IllumEnd, s.loc);
}

void Gen::gather(const Node& s) {
    if (p_.shaderType != "surface" && p_.shaderType != "volume" && p_.shaderType != "light") {
        error(s.loc, "gather is for surface, volume and light shaders");
        return;
    }
    const bool hasElse = s.text == "else";
    const size_t nargs = s.kids.size() - (hasElse ? 2 : 1);
    if (nargs < 5 || (nargs - 5) % 2 != 0) {
        error(s.loc,
              "gather takes (category, P, dir, angle, samples) and then "
              "\"name\", variable pairs");
        return;
    }
    Val category = expr(*s.kids[0]);
    if (category.ok() && category.type != Type::String) {
        error(s.kids[0]->loc, "gather's category must be a string");
        return;
    }
    Val P = convert(expr(*s.kids[1]), Type::Point, true, s.loc);
    Val dir = convert(expr(*s.kids[2]), Type::Vector, true, s.loc);
    Val angle = convert(expr(*s.kids[3]), Type::Float, false, s.loc);
    Val samples = convert(expr(*s.kids[4]), Type::Float, false, s.loc);
    if (!P.ok() || !dir.ok() || !angle.ok() || !samples.ok()) return;
    std::vector<int> args = {P.reg, dir.reg, angle.reg, samples.reg};
    static const struct {
        const char* name;
        GatherOutput what;
        Type type;
    } kOutputs[] = {{"surface:Ci", GatherOutput::SurfaceCi, Type::Color},
                    {"surface:Oi", GatherOutput::SurfaceOi, Type::Color},
                    {"ray:length", GatherOutput::RayLength, Type::Float},
                    {"ray:direction", GatherOutput::RayDirection, Type::Vector},
                    {"primitive:P", GatherOutput::HitP, Type::Point}};
    for (size_t k = 5; k + 1 < nargs + 1; k += 2) {
        const Node& name = *s.kids[k];
        const Node& var = *s.kids[k + 1];
        if (name.kind != NodeKind::String) {
            error(name.loc, "gather's outputs are named by string literals");
            return;
        }
        int found = -1;
        for (size_t o = 0; o < std::size(kOutputs); ++o)
            if (name.text == kOutputs[o].name) found = int(o);
        if (found < 0) {
            error(name.loc,
                  "gather knows the outputs \"surface:Ci\", \"surface:Oi\", "
                  "\"ray:length\", \"ray:direction\" and \"primitive:P\", not \"" +
                      name.text + "\"");
            return;
        }
        int reg = var.kind == NodeKind::Ident ? lookup(var.name) : -1;
        if (reg < 0) {
            error(var.loc, "gather's \"" + name.text + "\" needs a variable to set");
            return;
        }
        const RegInfo& ri = p_.regs[size_t(reg)];
        const Type want = kOutputs[found].type;
        const bool triple = want != Type::Float;
        if (!ri.varying || ri.elements() != 1 ||
            (triple ? components(ri.type) != 3 : ri.type != Type::Float)) {
            error(var.loc,
                  "gather's \"" + name.text + "\" needs a varying " + typeName(want) + " variable");
            return;
        }
        args.push_back(int(kOutputs[found].what));
        args.push_back(reg);
    }
    Instr& begin = emit(Op::GatherBegin, s.loc);
    begin.args = args;
    const int beginAt = here() - 1;
    const int next = here();
    emit(Op::GatherNext, s.loc);
    ++varyingDepth_;
    releaseTemps();
    statement(*s.kids[nargs]);
    const int elseAt = here();
    emit(Op::GatherElse, s.loc);
    if (hasElse) statement(*s.kids[nargs + 1]);
    --varyingDepth_;
    const int back = here();
    emit(Op::Jump, s.loc).target = next;
    (*out_)[size_t(next)].target = here();
    (*out_)[size_t(next)].b = elseAt;
    (*out_)[size_t(elseAt)].target = back;
    (*out_)[size_t(beginAt)].target = here();
    emit(Op::GatherEnd, s.loc);
}

void Gen::lightBlock(const Node& s) {
    const bool solar = s.kind == NodeKind::Solar;
    if (p_.shaderType != "light") {
        error(s.loc, std::string(solar ? "solar" : "illuminate") + " is for light shaders");
        return;
    }
    std::vector<Val> a;
    for (size_t k = 0; k + 1 < s.kids.size(); ++k) a.push_back(expr(*s.kids[k]));
    for (const Val& v : a)
        if (!v.ok()) return;
    size_t want0 = solar ? 0 : 1;
    if (a.size() != want0 && a.size() != want0 + 2) {
        error(s.loc, solar ? "solar takes () or (axis, angle)"
                           : "illuminate takes (position) or (position, axis, angle)");
        return;
    }
    std::vector<int> regs;
    if (!solar) regs.push_back(convert(a[0], Type::Point, false, s.loc).reg);
    if (a.size() == want0 + 2) {
        regs.push_back(convert(a[want0], Type::Vector, false, s.loc).reg);
        regs.push_back(convert(a[want0 + 1], Type::Float, false, s.loc).reg);
    } else {
        regs.push_back(-1);
        regs.push_back(-1);
    }
    lookup("L");
    lookup("Ps");
    lookup("Cl");
    Instr& begin = emit(solar ? Op::SolarBegin : Op::IlluminateBegin, s.loc);
    begin.args = regs;
    ++varyingDepth_;
    releaseTemps();
    statement(*s.kids.back());
    --varyingDepth_;
    emit(Op::LightEnd, s.loc);
}

}  // namespace reyes::sl::codegen
