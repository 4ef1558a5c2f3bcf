// The code generator's inside (sl_codegen*.cpp; not an interface: sl_program.h's generate() is):
// the values it passes around, the globals of each shader type, and the Gen class whose
// methods are spread over sl_codegen.cpp (registers, conversions, lookups),
// sl_codegen_statements.cpp and sl_codegen_expressions.cpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "shading/shadeops.h"
#include "shading/sl_ast.h"
#include "shading/sl_program.h"

namespace reyes::sl::codegen {

inline Type typeOf(const std::string& base) {
    if (base == "float") return Type::Float;
    if (base == "color") return Type::Color;
    if (base == "point") return Type::Point;
    if (base == "vector") return Type::Vector;
    if (base == "normal") return Type::Normal;
    if (base == "matrix") return Type::Matrix;
    if (base == "string") return Type::String;
    return Type::Void;
}

inline bool pointLike(Type t) {
    return t == Type::Point || t == Type::Vector || t == Type::Normal;
}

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

inline const std::vector<GlobalSpec>& globalsFor(const std::string& shaderType) {
    static const std::vector<GlobalSpec> surface = {
        {"P", Type::Point, true},       {"N", Type::Normal, true},
        {"Ng", Type::Normal, true},     {"I", Type::Vector, true},
        {"E", Type::Point, false},      {"Cs", Type::Color, true},
        {"Os", Type::Color, true},      {"Ci", Type::Color, true},
        {"Oi", Type::Color, true},      {"s", Type::Float, true},
        {"t", Type::Float, true},       {"u", Type::Float, true},
        {"v", Type::Float, true},       {"du", Type::Float, true},
        {"dv", Type::Float, true},      {"dPdu", Type::Vector, true},
        {"dPdv", Type::Vector, true},   {"L", Type::Vector, true},
        {"Cl", Type::Color, true},      {"Ol", Type::Color, true},
        {"ncomps", Type::Float, false}, {"time", Type::Float, false},
        {"dtime", Type::Float, false},  {"dPdtime", Type::Vector, true}};
    static const std::vector<GlobalSpec> light = {
        {"P", Type::Point, true},
        {"N", Type::Normal, true},
        {"Ng", Type::Normal, true},
        {"Ps", Type::Point, true},
        {"E", Type::Point, false},
        {"s", Type::Float, true},
        {"t", Type::Float, true},
        {"u", Type::Float, true},
        {"v", Type::Float, true},
        {"du", Type::Float, true},
        {"dv", Type::Float, true},
        {"dPdu", Type::Vector, true},
        {"dPdv", Type::Vector, true},
        {"L", Type::Vector, true},
        {"Cl", Type::Color, true},
        {"Ol", Type::Color, true},
        {"ncomps", Type::Float, false},
        {"time", Type::Float, false},
        // Aqsis's and Pixie's: the normal of the surface being lit (beside Ps, the point being
        // lit) and the ray that sees it.
        {"Ns", Type::Normal, true},
        {"I", Type::Vector, true}};
    static const std::vector<GlobalSpec> displacement = {
        {"P", Type::Point, true},       {"N", Type::Normal, true},    {"Ng", Type::Normal, true},
        {"I", Type::Vector, true},      {"E", Type::Point, false},    {"Cs", Type::Color, true},
        {"Os", Type::Color, true},      {"s", Type::Float, true},     {"t", Type::Float, true},
        {"u", Type::Float, true},       {"v", Type::Float, true},     {"du", Type::Float, true},
        {"dv", Type::Float, true},      {"dPdu", Type::Vector, true}, {"dPdv", Type::Vector, true},
        {"ncomps", Type::Float, false}, {"time", Type::Float, false}};
    static const std::vector<GlobalSpec> volume = {
        {"P", Type::Point, true},
        {"I", Type::Vector, true},
        {"E", Type::Point, false},
        {"Ci", Type::Color, true},
        {"Oi", Type::Color, true},
        {"ncomps", Type::Float, false},
        {"time", Type::Float, false},
        // illuminance in volume shaders (the Advanced RenderMan book's smoke) sets these.
        {"L", Type::Vector, true},
        {"Cl", Type::Color, true},
        {"Ol", Type::Color, true}};
    static const std::vector<GlobalSpec> imager = {
        {"P", Type::Point, true},
        {"Ci", Type::Color, true},
        {"Oi", Type::Color, true},
        {"alpha", Type::Float, true},
        {"ncomps", Type::Float, false},
        {"time", Type::Float, false},
        // Aqsis's: where the pixel lies across the image, 0 to 1 (filmgrain's noise(s, t)).
        {"s", Type::Float, true},
        {"t", Type::Float, true}};
    if (shaderType == "light") return light;
    if (shaderType == "displacement") return displacement;
    if (shaderType == "volume") return volume;
    if (shaderType == "imager") return imager;
    return surface;
}

// Named constants of RSL.
inline bool namedConstant(const std::string& name, double& value) {
    if (name == "PI") {
        value = 3.14159265358979323846;
        return true;
    }
    return false;
}

class Gen {
  public:
    Gen(Program& p, Diagnostics& diag, const std::vector<std::string>& varyingParams)
        : p_(p), diag_(diag), varyingParams_(varyingParams) {}

    bool shader(const Node& s, const std::vector<const Node*>& functions);

  private:
    struct FunctionContext {
        int result;
        Type type;
    };

    void error(const SourceLoc& loc, const std::string& m);

    int newReg(Type t, bool varying, int array = 0, const std::string& name = {});
    // Temporaries are reused once the statement that made them is done.
    int temp(Type t, bool varying);
    void releaseTemps();

    Instr& emit(Op op, const SourceLoc& loc, int dst = -1, int a = -1, int b = -1, int c = -1);
    int here() const;

    int constant(float v);
    int stringConstant(const std::string& s);

    Val valOf(int reg) const;

    // Can a value of type `from` be used where `to` is wanted?
    static bool convertible(const Val& v, Type to);

    // `v` as type `to` (and varying if asked).
    Val convert(const Val& v, Type to, bool varying, const SourceLoc& loc);

    int lookup(const std::string& name);

    const Node* findFunction(const std::string& name) const;

    // --- Statements ---

    void block(const Node& b, bool scoped = true);

    void statement(const Node& s);

    void declare(const Node& d);

    void initialise(int reg, const Node& init, const SourceLoc& loc);

    // Only a varying value cannot go into a uniform. A uniform value may, under a varying
    // condition too: every active point agrees on it (PRMan's, BMRT's and Aqsis's compilers
    // accept `uniform float i; if (s > .5) for (i = 0; i < n; i += 1) ...`).
    void checkUniformStore(const RegInfo& target, const Val& v, const SourceLoc& loc);

    void store(int reg, Val v, const SourceLoc& loc);

    // Ops whose result at a point depends only on the operands at that point and component,
    // so writing over an operand as they go is safe.
    static bool isElementwise(Op op);

    void ifStatement(const Node& s);

    Val condition(const Node& e);

    void loop(const Node& s);

    void returnStatement(const Node& s);

    void illuminance(const Node& s);

    // gather(category, P, dir, angle, samples, "name", variable, ...) statement [else statement]
    // (PRMan's ray-traced loop): `samples` rays from each point in the cone of half-angle
    // `angle` around dir; the statement runs for the rays that hit, the else for the others,
    // with the named variables set from each ray.
    void gather(const Node& s);

    void lightBlock(const Node& s);

    // --- Expressions ---

    Val expr(const Node& e);

    Val unary(const Node& e);

    Val binary(const Node& e, Type want = Type::Void);

    // The type two operands meet in: the non-float one, point types merge, colour stays.
    static Type common(const Val& a, const Val& b);

    Val assign(const Node& e);

    // Variables a shader may read but not write.
    // (RISpec 3.2 §11.3: each shader type's writable globals. Lights see the surface being lit
    // and may set only what they send to it.)
    bool isConstantGlobal(const std::string& name) const;

    Val arithmetic(const std::string& op, Val a, Val b, const SourceLoc& loc);

    Val ternary(const Node& e);

    Val tuple(const Node& e);

    Val cast(const Node& e);

    Val index(const Node& e);

    // The type the context wants from a call whose overloads differ only in their result
    // (float or color texture()), set by a cast or a typed declaration around it.
    static Arg argFor(Type t);
    Val exprWanting(const Node& e, Type want);

    // The type an expression will have, where that is known before generating it (Void
    // where it depends on the context: a call whose versions differ only in their result, a
    // bare tuple). Only used to choose among such calls' versions.
    Type typeHint(const Node& e) const;

    // What one operand of an arithmetic operator should be, given the other's type and what
    // the whole should be: beside a point or normal (Km * texture(n) * N) a float; beside a
    // colour a colour; beside a float whatever the whole is wanted as.
    static Type operandWanted(const std::string& op, Type other, Type whole);

    Val call(const Node& e);

    static bool matches(Arg want, const Val& v);
    static int exactness(Arg want, const Val& v);

    Val callBuiltin(const std::string& name, std::vector<Val>& args, const SourceLoc& loc,
                    Arg prefer = Arg::Void);

    bool readsVarying(const Node& n, int depth = 0) const;

    // Whether a function body may write the variable `name`: an assignment to it (or to an
    // element of it), or it passed where a callee sets its argument. A local of the same name
    // declared in the body hides it, which this ignores: at worst the parameter is varying.
    bool assigns(const Node& n, const std::string& name) const;

    Val inlineCall(const Node& fn, const Node& call);

    Program& p_;
    Diagnostics& diag_;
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

}  // namespace reyes::sl::codegen
