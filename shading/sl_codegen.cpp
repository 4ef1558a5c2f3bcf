// Type checking and code generation: a shader's syntax tree to a Program. Types follow RISpec
// 3.2 §11: float promotes to any triple, point, vector and normal convert to each other, colour
// stays colour; uniform values promote to varying, never the reverse. Parameters are uniform
// and locals varying unless declared otherwise. User functions are inlined at each call.
#include <algorithm>
#include <cmath>
#include <map>

#include "shading/sl_ast.h"
#include "shading/shadeops.h"
#include "shading/sl_program.h"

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

namespace {

Type typeOf(const std::string& base) {
    if (base == "float") return Type::Float;
    if (base == "color") return Type::Color;
    if (base == "point") return Type::Point;
    if (base == "vector") return Type::Vector;
    if (base == "normal") return Type::Normal;
    if (base == "matrix") return Type::Matrix;
    if (base == "string") return Type::String;
    return Type::Void;
}

bool pointLike(Type t) { return t == Type::Point || t == Type::Vector || t == Type::Normal; }

struct Val {
    int reg = -1;
    Type type = Type::Void;
    bool varying = false;
    int array = 0;
    bool tuple = false;  // an untyped (x, y, z): converts to any triple
    bool ok() const { return reg >= 0; }
};

// The global variables of each shader type (RISpec 3.2 §11.3) and whether they are varying.
struct GlobalSpec {
    const char* name;
    Type type;
    bool varying;
};

const std::vector<GlobalSpec>& globalsFor(const std::string& shaderType) {
    static const std::vector<GlobalSpec> surface = {
        {"P", Type::Point, true},      {"N", Type::Normal, true},      {"Ng", Type::Normal, true},
        {"I", Type::Vector, true},     {"E", Type::Point, false},      {"Cs", Type::Color, true},
        {"Os", Type::Color, true},     {"Ci", Type::Color, true},      {"Oi", Type::Color, true},
        {"s", Type::Float, true},      {"t", Type::Float, true},       {"u", Type::Float, true},
        {"v", Type::Float, true},      {"du", Type::Float, true},      {"dv", Type::Float, true},
        {"dPdu", Type::Vector, true},  {"dPdv", Type::Vector, true},   {"L", Type::Vector, true},
        {"Cl", Type::Color, true},     {"Ol", Type::Color, true},      {"ncomps", Type::Float, false},
        {"time", Type::Float, false},  {"dtime", Type::Float, false},  {"dPdtime", Type::Vector, true}};
    static const std::vector<GlobalSpec> light = {
        {"P", Type::Point, true},     {"N", Type::Normal, true},     {"Ng", Type::Normal, true},
        {"Ps", Type::Point, true},    {"E", Type::Point, false},     {"s", Type::Float, true},
        {"t", Type::Float, true},     {"u", Type::Float, true},      {"v", Type::Float, true},
        {"du", Type::Float, true},    {"dv", Type::Float, true},     {"dPdu", Type::Vector, true},
        {"dPdv", Type::Vector, true}, {"L", Type::Vector, true},     {"Cl", Type::Color, true},
        {"Ol", Type::Color, true},    {"ncomps", Type::Float, false}, {"time", Type::Float, false},
        // Aqsis's and Pixie's: the normal of the surface being lit (beside Ps, the point being
        // lit) and the ray that sees it.
        {"Ns", Type::Normal, true}, {"I", Type::Vector, true}};
    static const std::vector<GlobalSpec> displacement = {
        {"P", Type::Point, true},      {"N", Type::Normal, true},    {"Ng", Type::Normal, true},
        {"I", Type::Vector, true},     {"E", Type::Point, false},    {"Cs", Type::Color, true},
        {"Os", Type::Color, true},     {"s", Type::Float, true},     {"t", Type::Float, true},
        {"u", Type::Float, true},      {"v", Type::Float, true},     {"du", Type::Float, true},
        {"dv", Type::Float, true},     {"dPdu", Type::Vector, true}, {"dPdv", Type::Vector, true},
        {"ncomps", Type::Float, false}, {"time", Type::Float, false}};
    static const std::vector<GlobalSpec> volume = {
        {"P", Type::Point, true},  {"I", Type::Vector, true}, {"E", Type::Point, false},
        {"Ci", Type::Color, true}, {"Oi", Type::Color, true}, {"ncomps", Type::Float, false},
        {"time", Type::Float, false},
        // illuminance in volume shaders (the Advanced RenderMan book's smoke) sets these.
        {"L", Type::Vector, true}, {"Cl", Type::Color, true}, {"Ol", Type::Color, true}};
    static const std::vector<GlobalSpec> imager = {
        {"P", Type::Point, true},  {"Ci", Type::Color, true}, {"Oi", Type::Color, true},
        {"alpha", Type::Float, true}, {"ncomps", Type::Float, false},
        {"time", Type::Float, false},
        // Aqsis's: where the pixel lies across the image, 0 to 1 (filmgrain's noise(s, t)).
        {"s", Type::Float, true}, {"t", Type::Float, true}};
    if (shaderType == "light") return light;
    if (shaderType == "displacement") return displacement;
    if (shaderType == "volume") return volume;
    if (shaderType == "imager") return imager;
    return surface;
}

// Named constants of RSL.
bool namedConstant(const std::string& name, double& value) {
    if (name == "PI") {
        value = 3.14159265358979323846;
        return true;
    }
    return false;
}

class Gen {
public:
    Gen(Program& p, SlDiagnostics& diag, const std::vector<std::string>& varyingParams)
        : p_(p), diag_(diag), varyingParams_(varyingParams) {}

    bool shader(const Node& s, const std::vector<const Node*>& functions) {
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

private:
    struct FunctionContext {
        int result;
        Type type;
    };

    void error(const SourceLoc& loc, const std::string& m) { diag_.error(loc, m); }

    int newReg(Type t, bool varying, int array = 0, const std::string& name = {}) {
        p_.regs.push_back(RegInfo{t, varying, array, name});
        return int(p_.regs.size()) - 1;
    }
    // Temporaries are reused once the statement that made them is done.
    int temp(Type t, bool varying) {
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
    void releaseTemps() {
        for (int r : stmtTemps_) {
            const RegInfo& ri = p_.regs[size_t(r)];
            freeTemps_[std::make_pair(int(ri.type), ri.varying)].push_back(r);
        }
        stmtTemps_.clear();
    }

    Instr& emit(Op op, const SourceLoc& loc, int dst = -1, int a = -1, int b = -1, int c = -1) {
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
    int here() const { return int(out_->size()); }

    int constant(float v) {
        auto it = floatConsts_.find(v);
        if (it != floatConsts_.end()) return it->second;
        int r = newReg(Type::Float, false);
        p_.floatConstants.emplace_back(r, std::vector<float>{v});
        floatConsts_[v] = r;
        return r;
    }
    int stringConstant(const std::string& s) {
        auto it = stringConsts_.find(s);
        if (it != stringConsts_.end()) return it->second;
        int r = newReg(Type::String, false);
        p_.stringConstants.emplace_back(r, s);
        stringConsts_[s] = r;
        return r;
    }

    Val valOf(int reg) const {
        const RegInfo& ri = p_.regs[size_t(reg)];
        return Val{reg, ri.type, ri.varying, ri.array};
    }

    // Can a value of type `from` be used where `to` is wanted?
    static bool convertible(const Val& v, Type to) {
        if (v.type == to) return true;
        if (v.type == Type::Float && (isTriple(to) || to == Type::Matrix)) return true;
        if (pointLike(v.type) && pointLike(to)) return true;
        if (v.tuple && isTriple(to)) return true;
        return false;
    }

    // `v` as type `to` (and varying if asked).
    Val convert(const Val& v, Type to, bool varying, const SourceLoc& loc) {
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
        if (to == Type::String) emit(Op::StrCopy, loc, r, v.reg);
        else emit(Op::Copy, loc, r, v.reg).comps = components(to);
        return valOf(r);
    }

    int lookup(const std::string& name) {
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

    const Node* findFunction(const std::string& name) const {
        for (auto it = funcScopes_.rbegin(); it != funcScopes_.rend(); ++it) {
            auto f = it->find(name);
            if (f != it->end()) return f->second;
        }
        return nullptr;
    }

    // --- Statements ---

    void block(const Node& b, bool scoped = true) {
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

    void statement(const Node& s) {
        switch (s.kind) {
            case NodeKind::Block: block(s); break;
            case NodeKind::Empty: break;
            case NodeKind::DeclStmt:
                for (const auto& d : s.kids) declare(*d);
                break;
            case NodeKind::ExprStmt: expr(*s.kids[0]); break;
            case NodeKind::Function: funcScopes_.back()[s.name] = &s; break;
            case NodeKind::If: ifStatement(s); break;
            case NodeKind::While:
            case NodeKind::For: loop(s); break;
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
            case NodeKind::Return: returnStatement(s); break;
            case NodeKind::Illuminance: illuminance(s); break;
            case NodeKind::Gather: gather(s); break;
            case NodeKind::Illuminate:
            case NodeKind::Solar: lightBlock(s); break;
            default: error(s.loc, std::string("unexpected ") + nodeKindName(s.kind)); break;
        }
        releaseTemps();
    }

    void declare(const Node& d) {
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
                scopes_.size() == 1 && std::any_of(p_.params.begin(), p_.params.end(),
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

    void initialise(int reg, const Node& init, const SourceLoc& loc) {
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

    // Only a varying value cannot go into a uniform. A uniform value may, under a varying
    // condition too: every active point agrees on it (PRMan's, BMRT's and Aqsis's compilers
    // accept `uniform float i; if (s > .5) for (i = 0; i < n; i += 1) ...`).
    void checkUniformStore(const RegInfo& target, const Val& v, const SourceLoc& loc) {
        if (!target.varying && v.varying)
            error(loc, "cannot assign a varying value to uniform '" +
                           (target.name.empty() ? std::string("(a uniform result)") : target.name) +
                           "'");
    }

    void store(int reg, Val v, const SourceLoc& loc) {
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
        if (ri.type == Type::String) emit(Op::StrCopy, loc, reg, c.reg);
        else emit(Op::Copy, loc, reg, c.reg).comps = components(ri.type);
    }

    // Ops whose result at a point depends only on the operands at that point and component,
    // so writing over an operand as they go is safe.
    static bool isElementwise(Op op) {
        return op == Op::Add || op == Op::Sub || op == Op::Mul || op == Op::Div ||
               op == Op::Neg || op == Op::Copy;
    }

    void ifStatement(const Node& s) {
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

    Val condition(const Node& e) {
        Val c = expr(e);
        if (!c.ok()) return c;
        if (c.type != Type::Float || c.array) {
            error(e.loc, std::string("a condition must be a float (a comparison), not a ") +
                             typeName(c.type));
            return {};
        }
        return c;
    }

    void loop(const Node& s) {
        const bool isFor = s.kind == NodeKind::For;
        scopes_.emplace_back();
        if (isFor) statement(*s.kids[0]);
        emit(Op::LoopBegin, s.loc);
        int condAt = here();
        const Node& condNode = isFor ? *s.kids[1] : *s.kids[0];
        Val c;
        if (condNode.kind == NodeKind::Empty) c = valOf(constant(1));
        else c = condition(condNode);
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

    void returnStatement(const Node& s) {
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

    void illuminance(const Node& s) {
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
            error(s.loc, "illuminance takes (position) or (position, axis, angle), after an "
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

    // gather(category, P, dir, angle, samples, "name", variable, ...) statement [else statement]
    // (PRMan's ray-traced loop): `samples` rays from each point in the cone of half-angle
    // `angle` around dir; the statement runs for the rays that hit, the else for the others,
    // with the named variables set from each ray.
    void gather(const Node& s) {
        if (p_.shaderType != "surface" && p_.shaderType != "volume" &&
            p_.shaderType != "light") {
            error(s.loc, "gather is for surface, volume and light shaders");
            return;
        }
        const bool hasElse = s.text == "else";
        const size_t nargs = s.kids.size() - (hasElse ? 2 : 1);
        if (nargs < 5 || (nargs - 5) % 2 != 0) {
            error(s.loc, "gather takes (category, P, dir, angle, samples) and then "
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
                error(name.loc, "gather knows the outputs \"surface:Ci\", \"surface:Oi\", "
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
                error(var.loc, "gather's \"" + name.text + "\" needs a varying " +
                                   typeName(want) + " variable");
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

    void lightBlock(const Node& s) {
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

    // --- Expressions ---

    Val expr(const Node& e) {
        switch (e.kind) {
            case NodeKind::Number: return valOf(constant(float(e.number)));
            case NodeKind::String: return valOf(stringConstant(e.text));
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
            case NodeKind::Unary: return unary(e);
            case NodeKind::Binary: return binary(e);
            case NodeKind::Assign: return assign(e);
            case NodeKind::Ternary: return ternary(e);
            case NodeKind::Tuple: return tuple(e);
            case NodeKind::Cast: return cast(e);
            case NodeKind::Call: return call(e);
            case NodeKind::Index: return index(e);
            default: error(e.loc, "not an expression"); return {};
        }
    }

    Val unary(const Node& e) {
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

    Val binary(const Node& e, Type want = Type::Void) {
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
            error(e.loc, "'" + op + "' cannot combine a " + typeName(a.type) + " and a " +
                             typeName(b.type));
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
            emit(op == "<" ? Op::Lt : op == "<=" ? Op::Le : op == ">" ? Op::Gt : Op::Ge, e.loc, r,
                 a.reg, b.reg);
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

    // The type two operands meet in: the non-float one, point types merge, colour stays.
    static Type common(const Val& a, const Val& b) {
        if (a.type == b.type) return a.type;
        if (a.type == Type::Float) return b.type;
        if (b.type == Type::Float) return a.type;
        if (pointLike(a.type) && pointLike(b.type)) return a.type;
        if (a.tuple && isTriple(b.type)) return b.type;
        if (b.tuple && isTriple(a.type)) return a.type;
        return Type::Void;
    }

    Val assign(const Node& e) {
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
            Type want = lhs.ok() ? operandWanted(e.op.substr(0, 1), lhs.type, lhs.type)
                                 : Type::Void;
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
            if (global != p_.globals.end() && global->second == reg &&
                isConstantGlobal(target.name)) {
                error(target.loc, "'" + target.name + "' cannot be assigned in a " +
                                      p_.shaderType + " shader");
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
                error(target.loc, "a varying index cannot select an element of uniform '" +
                                      ri.name + "'");
            Val v = convert(value, ri.type, ri.varying, e.loc);
            if (!idx.ok() || !v.ok()) return {};
            emit(Op::IndexSet, e.loc, reg, v.reg, idx.reg).comps = components(ri.type);
            return v;
        }
        error(e.loc, "cannot assign to this");
        return {};
    }

    // Variables a shader may read but not write.
    // (RISpec 3.2 §11.3: each shader type's writable globals. Lights see the surface being lit
    // and may set only what they send to it.)
    bool isConstantGlobal(const std::string& name) const {
        if (name == "E" || name == "ncomps" || name == "time" || name == "dtime") return true;
        const std::string& t = p_.shaderType;
        // P and N in surface shaders: displacement done in the surface shader (the Advanced
        // RenderMan book's displace.h); N in lights: Pixie's arealight normalises it.
        // I too is the shader's to normalise (Pixie's mirror: I = normalize(I)).
        if (t == "surface")
            return name == "Ng" || name == "s" || name == "t" ||
                   name == "u" || name == "v" || name == "du" || name == "dv" || name == "dPdu" ||
                   name == "dPdv" || name == "L" || name == "Cl" || name == "Ol";
        if (t == "light") return name != "Cl" && name != "Ol" && name != "L" && name != "N";
        if (t == "displacement") return name != "P" && name != "N";
        if (t == "volume") return name != "Ci" && name != "Oi";
        if (t == "imager") return name != "Ci" && name != "Oi" && name != "alpha";
        return false;
    }

    Val arithmetic(const std::string& op, Val a, Val b, const SourceLoc& loc) {
        if (!a.ok() || !b.ok()) return {};
        Type t = common(a, b);
        if (t == Type::Void || t == Type::String || a.array || b.array) {
            error(loc, "'" + op + "=' cannot combine a " + std::string(typeName(a.type)) +
                           " and a " + typeName(b.type));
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

    Val ternary(const Node& e) {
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

    Val tuple(const Node& e) {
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

    Val cast(const Node& e) {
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

    Val index(const Node& e) {
        Val arr = expr(*e.kids[0]);
        if (!arr.ok()) return {};
        // "map.tx"[1]: a texture's channel (texture calls will honour it with textures).
        if (arr.type == Type::String && !arr.array) return arr;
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

    // The type the context wants from a call whose overloads differ only in their result
    // (float or color texture()), set by a cast or a typed declaration around it.
    static Arg argFor(Type t) {
        switch (t) {
            case Type::Float: return Arg::Float;
            case Type::Color: return Arg::Color;
            case Type::Point:
            case Type::Vector:
            case Type::Normal: return Arg::Point;
            case Type::Matrix: return Arg::Matrix;
            case Type::String: return Arg::String;
            default: return Arg::Void;
        }
    }
    Val exprWanting(const Node& e, Type want) {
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

    // The type an expression will have, where that is known before generating it (Void
    // where it depends on the context: a call whose versions differ only in their result, a
    // bare tuple). Only used to choose among such calls' versions.
    Type typeHint(const Node& e) const {
        switch (e.kind) {
            case NodeKind::Number: return Type::Float;
            case NodeKind::String: return Type::String;
            case NodeKind::Ident: {
                for (auto it = scopes_.rbegin(); it != scopes_.rend(); ++it)
                    if (auto f = it->find(e.name); f != it->end())
                        return p_.regs[size_t(f->second)].type;
                for (const GlobalSpec& spec : globalsFor(p_.shaderType))
                    if (e.name == spec.name) return spec.type;
                double c;
                return namedConstant(e.name, c) ? Type::Float : Type::Void;
            }
            case NodeKind::Cast: return typeOf(e.type.base);
            case NodeKind::Index: return e.kids.empty() ? Type::Void : typeHint(*e.kids[0]);
            case NodeKind::Unary: return e.op == "!" ? Type::Float : typeHint(*e.kids[0]);
            case NodeKind::Assign: return typeHint(*e.kids[0]);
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
                    if (first) only = t;
                    else if (only != t) only = Type::Void;
                    first = false;
                }
                return only;
            }
            case NodeKind::Binary: {
                const std::string& op = e.op;
                if (op == "." || op == "==" || op == "!=" || op == "<" || op == "<=" ||
                    op == ">" || op == ">=" || op == "&&" || op == "||")
                    return Type::Float;
                if (op == "^") return Type::Vector;
                Type a = typeHint(*e.kids[0]), b = typeHint(*e.kids[1]);
                if (pointLike(a)) return a;
                if (pointLike(b)) return b;
                if (a == Type::Color || b == Type::Color) return Type::Color;
                if (a == Type::Matrix || b == Type::Matrix) return Type::Matrix;
                return a == Type::Float && b == Type::Float ? Type::Float : Type::Void;
            }
            default: return Type::Void;
        }
    }

    // What one operand of an arithmetic operator should be, given the other's type and what
    // the whole should be: beside a point or normal (Km * texture(n) * N) a float; beside a
    // colour a colour; beside a float whatever the whole is wanted as.
    static Type operandWanted(const std::string& op, Type other, Type whole) {
        if (op == "." || op == "^") return Type::Vector;
        if (op != "+" && op != "-" && op != "*" && op != "/") return Type::Void;
        if (pointLike(other)) return (op == "*" || op == "/") ? Type::Float : other;
        if (other == Type::Color) return Type::Color;
        if (other == Type::Float || other == Type::Void) return whole;
        return Type::Void;
    }

    Val call(const Node& e) {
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

    static bool matches(Arg want, const Val& v) {
        if (want == Arg::Output) return true;  // any variable, arrays too
        if (v.array) return false;
        switch (want) {
            case Arg::Float: return v.type == Type::Float;
            case Arg::Color: return v.type == Type::Color || v.type == Type::Float || v.tuple;
            case Arg::Point: return pointLike(v.type) || v.type == Type::Float;
            case Arg::Triple: return isTriple(v.type) || v.type == Type::Float;
            case Arg::Matrix: return v.type == Type::Matrix;
            case Arg::String: return v.type == Type::String;
            case Arg::Void: return false;
            case Arg::Output: return true;  // checked to be a variable below
        }
        return false;
    }
    static int exactness(Arg want, const Val& v) {
        switch (want) {
            case Arg::Float: return v.type == Type::Float ? 2 : 0;
            case Arg::Color: return v.type == Type::Color ? 2 : v.tuple ? 1 : 0;
            case Arg::Point: return pointLike(v.type) ? 2 : 0;
            case Arg::Triple: return isTriple(v.type) ? 2 : 0;
            default: return 2;
        }
    }

    Val callBuiltin(const std::string& name, std::vector<Val>& args, const SourceLoc& loc,
                    Arg prefer = Arg::Void) {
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
            else if (prefer == Arg::Point && b.result == Arg::Float) score += 50;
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
                    case Arg::Float: v = convert(v, Type::Float, false, loc); break;
                    case Arg::Color: v = convert(v, Type::Color, false, loc); break;
                    case Arg::Point:
                        if (v.type == Type::Float) v = convert(v, Type::Point, false, loc);
                        break;
                    case Arg::Triple:
                        if (!isTriple(v.type)) v = convert(v, firstTriple, false, loc);
                        break;
                    default: break;
                }
            }
            if (!v.ok()) return {};
            // What a call sets does not make its result vary.
            if (!(i < b.args.size() && b.args[i] == Arg::Output)) varying = varying || v.varying;
            regs.push_back(v.reg);
        }
        Type rt = Type::Void;
        switch (b.result) {
            case Arg::Float: rt = Type::Float; break;
            case Arg::Color: rt = Type::Color; break;
            case Arg::Point: rt = Type::Point; break;
            case Arg::Triple: rt = firstTriple; break;
            case Arg::Matrix: rt = Type::Matrix; break;
            case Arg::String: rt = Type::String; break;
            case Arg::Void:
            case Arg::Output: rt = Type::Void; break;
        }
        if (rt == Type::String) varying = false;
        // Results of vector-valued geometry keep point/vector/normal as RSL types them.
        if (name == "normalize" || name == "faceforward" || name == "reflect" ||
            name == "refract" || name == "calculatenormal")
            rt = name == "calculatenormal" ? Type::Normal
                 : name == "faceforward"   ? (isTriple(args[0].type) ? args[0].type : Type::Vector)
                 : name == "normalize"     ? (args[0].type == Type::Point ? Type::Vector
                                                                          : args[0].type)
                                           : Type::Vector;
        int dst = rt == Type::Void ? -1 : temp(rt, varying);
        Instr& ins = emit(Op::Call, loc, dst);
        ins.fn = best;
        ins.args = regs;
        ins.comps = components(rt);
        return dst < 0 ? Val{constant(0), Type::Void, false, 0} : valOf(dst);
    }

    bool readsVarying(const Node& n, int depth = 0) const {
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
            case NodeKind::Solar: return true;
            default: break;
        }
        for (const auto& k : n.kids)
            if (readsVarying(*k, depth)) return true;
        return false;
    }

    // Whether a function body may write the variable `name`: an assignment to it (or to an
    // element of it), or it passed where a callee sets its argument. A local of the same name
    // declared in the body hides it, which this ignores: at worst the parameter is varying.
    bool assigns(const Node& n, const std::string& name) const {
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
                    if (n.name == b.name && i < b.args.size() && b.args[i] == Arg::Output)
                        return true;
                if (const Node* f = findFunction(n.name))
                    if (i < f->kids[0]->kids.size() && f->kids[0]->kids[i]->type.output)
                        return true;
            }
        }
        for (const auto& k : n.kids)
            if (assigns(*k, name)) return true;
        return false;
    }

    Val inlineCall(const Node& fn, const Node& call) {
        const auto& formals = fn.kids[0]->kids;
        if (formals.size() != call.kids.size()) {
            error(call.loc, "'" + fn.name + "' takes " + std::to_string(formals.size()) +
                                " arguments, given " + std::to_string(call.kids.size()));
            return {};
        }
        if (++inlineDepth_ > 64) {
            --inlineDepth_;
            error(call.loc, "'" + fn.name + "' calls itself (shading-language functions cannot "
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
                    error(arg.loc, "output parameter '" + f.name + "' of '" + fn.name +
                                       "' needs a variable");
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
            bool varying = f.type.detail == Detail::Varying ||
                           (f.type.detail == Detail::Default &&
                            (a.varying || assigns(*fn.kids[1], f.name)));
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
            bool varying = fn.type.detail == Detail::Varying ||
                           (fn.type.detail == Detail::Default &&
                            (anyVarying || readsVarying(*fn.kids[1])));
            result = newReg(rt, varying);
        }
        // The body sees only its parameters and the variables of where it was defined (extern).
        scopes_.push_back(std::move(scope));
        funcScopes_.emplace_back();
        functions_.push_back(FunctionContext{result, rt});
        int savedLoops = loopDepth_;
        loopDepth_ = 0;
        emit(Op::FuncBegin, call.loc);
        for (const auto& s : fn.kids[1]->kids) statement(*s);
        emit(Op::FuncEnd, call.loc);
        loopDepth_ = savedLoops;
        functions_.pop_back();
        funcScopes_.pop_back();
        scopes_.pop_back();
        --inlineDepth_;
        if (result < 0) return Val{constant(0), Type::Void, false, 0};
        return valOf(result);
    }

    Program& p_;
    SlDiagnostics& diag_;
    int errorsAtStart_ = diag_.errorCount();
    std::vector<Instr>* out_ = nullptr;
    std::vector<std::map<std::string, int>> scopes_;
    std::vector<std::map<std::string, const Node*>> funcScopes_;
    std::vector<FunctionContext> functions_;
    std::map<std::pair<int, bool>, std::vector<int>> freeTemps_;
    std::vector<int> stmtTemps_;
    std::map<float, int> floatConsts_;
    std::map<std::string, int> stringConsts_;
    int loopDepth_ = 0, varyingDepth_ = 0, inlineDepth_ = 0;
    Arg preferResult_ = Arg::Void;
    Type wantUnary_ = Type::Void;
    bool uniformWanted_ = false;  // generating the value of a uniform variable
    std::vector<std::string> varyingParams_;
};

}  // namespace

std::shared_ptr<Program> generate(const Node& shader, const std::vector<const Node*>& functions,
                                  SlDiagnostics& diag, const std::vector<std::string>& varyingParams) {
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

const char* opName(Op op) {
    switch (op) {
        case Op::Copy: return "copy";
        case Op::Make3: return "make3";
        case Op::MakeMatrix: return "makematrix";
        case Op::Splat: return "splat";
        case Op::SplatMatrix: return "splatmatrix";
        case Op::Neg: return "neg";
        case Op::Add: return "add";
        case Op::Sub: return "sub";
        case Op::Mul: return "mul";
        case Op::Div: return "div";
        case Op::Dot: return "dot";
        case Op::Cross: return "cross";
        case Op::MatMul: return "matmul";
        case Op::MatDiv: return "matdiv";
        case Op::Lt: return "lt";
        case Op::Le: return "le";
        case Op::Gt: return "gt";
        case Op::Ge: return "ge";
        case Op::Eq: return "eq";
        case Op::Ne: return "ne";
        case Op::StrEq: return "streq";
        case Op::StrNe: return "strne";
        case Op::And: return "and";
        case Op::Or: return "or";
        case Op::Not: return "not";
        case Op::Select: return "select";
        case Op::StrCopy: return "strcopy";
        case Op::IndexGet: return "indexget";
        case Op::IndexSet: return "indexset";
        case Op::Call: return "call";
        case Op::Jump: return "jump";
        case Op::JumpIfNot: return "jumpifnot";
        case Op::IfBegin: return "if";
        case Op::Else: return "else";
        case Op::IfEnd: return "endif";
        case Op::LoopBegin: return "loop";
        case Op::LoopCond: return "loopcond";
        case Op::LoopStep: return "loopstep";
        case Op::LoopEnd: return "endloop";
        case Op::Break: return "break";
        case Op::Continue: return "continue";
        case Op::FuncBegin: return "func";
        case Op::Return: return "return";
        case Op::FuncEnd: return "endfunc";
        case Op::IllumBegin: return "illuminance";
        case Op::IllumNext: return "nextlight";
        case Op::IllumEnd: return "endilluminance";
        case Op::GatherBegin: return "gather";
        case Op::GatherNext: return "nextray";
        case Op::GatherElse: return "gatherelse";
        case Op::GatherEnd: return "endgather";
        case Op::IlluminateBegin: return "illuminate";
        case Op::SolarBegin: return "solar";
        case Op::LightEnd: return "endlight";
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
