// A compiled shader: typed registers (uniform: one value per grid, varying: one per point) and
// instructions that each run over every active point of a grid. Control flow is structured:
// varying conditions narrow the run mask, uniform ones jump. User functions are inlined.
// Private to shading.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "shading/compiler.h"

namespace reyes::sl {

enum class Type : uint8_t { Float, Color, Point, Vector, Normal, Matrix, String, Void };

const char* typeName(Type t);
inline bool isTriple(Type t) {
    return t == Type::Color || t == Type::Point || t == Type::Vector || t == Type::Normal;
}
/// Floats per value: 1, 3 or 16 (strings and void: 0).
inline int components(Type t) {
    return t == Type::Float ? 1 : isTriple(t) ? 3 : t == Type::Matrix ? 16 : 0;
}

struct RegInfo {
    Type type = Type::Float;
    bool varying = false;
    int array = 0;  ///< elements; 0: not an array
    std::string name;  ///< variables and parameters; empty for temporaries
    bool global = false;  ///< a global variable (P, N, Ci...): bound to the grid at each run
    int elements() const { return array > 0 ? array : 1; }
};

enum class Op : uint8_t {
    Copy,        // dst = a
    Make3,       // dst (triple) = (a, b, c)
    MakeMatrix,  // dst (matrix) = the 16 floats of args
    Splat,       // dst (triple) = a (float) in every component
    SplatMatrix, // dst (matrix) = a (float) times the identity
    Neg, Add, Sub, Mul, Div,  // component by component over `comps`
    Dot,         // dst float = a . b (triples)
    Cross,       // dst = a ^ b
    MatMul, MatDiv,  // matrix product, a * inverse(b)
    Lt, Le, Gt, Ge,  // floats
    Eq, Ne,      // over `comps` (all components equal)
    StrEq, StrNe,  // strings
    And, Or, Not,
    Select,      // dst = a ? b : c
    StrCopy,     // dst = a (strings)
    IndexGet,    // dst = a[b]
    IndexSet,    // dst[b] = a
    Call,        // dst = builtin `fn` (args)
    Jump,        // to target
    JumpIfNot,   // uniform a false: to target
    IfBegin,     // varying a: mask &= a; none left: to target (the Else)
    Else,        // mask = saved & !a; none left: to target (the IfEnd)
    IfEnd,
    LoopBegin,   // a loop frame (break and continue masks)
    LoopCond,    // mask &= a; none left: to target (LoopEnd)
    LoopStep,    // continue point: points that continued run again
    LoopEnd,
    Break,       // `b` levels: the active points leave
    Continue,    // `b` levels
    FuncBegin,   // an inlined function's frame (for return)
    Return,
    FuncEnd,
    IllumBegin,  // illuminance: args = {category or -1, P, axis or -1, angle or -1}; target: end
    IllumNext,   // the next light: sets L, Cl; none left: to target (end)
    IllumEnd,
    GatherBegin,  // gather: args = {P, dir, angle, samples, then (GatherOutput, reg) pairs}
    GatherNext,   // the next ray of each point: outputs set, mask = hits; none left: to target
                  // (the GatherEnd); no hits: to `b` (the GatherElse)
    GatherElse,   // mask = the misses; none: to target (the jump back)
    GatherEnd,
    IlluminateBegin,  // light shaders: args = {from, axis or -1, angle or -1}
    SolarBegin,       // args = {axis or -1, angle or -1}
    LightEnd,
};

const char* opName(Op op);

/// What a gather() output variable receives from each ray.
enum class GatherOutput : int {
    SurfaceCi = 0,  ///< "surface:Ci": the colour the hit surface's shader gives
    SurfaceOi,      ///< "surface:Oi": its opacity (1: opaque)
    RayLength,      ///< "ray:length"
    RayDirection,   ///< "ray:direction" (current space, unit length)
    HitP,           ///< "primitive:P": where the ray hit
};

struct Instr {
    Op op = Op::Copy;
    int dst = -1, a = -1, b = -1, c = -1;
    int target = -1;   ///< jumps: the instruction to go to
    int fn = -1;       ///< Call: the builtin
    int comps = 1;
    /// Arithmetic: a float operand used in every component (no splat first).
    bool scalarA = false, scalarB = false;
    std::vector<int> args;
    SourceLoc loc;
};

struct ShaderParam {
    std::string name;
    int reg = -1;
    bool output = false;
    /// Its default's instructions in Program::defaults: [begin, end). A bound value makes them
    /// unnecessary.
    int defaultBegin = 0, defaultEnd = 0;
};

struct Program {
    std::string name;        ///< the shader's name
    std::string shaderType;  ///< surface, displacement, light, volume, imager
    std::vector<RegInfo> regs;
    /// Parameter defaults: run first, then the bound values replace them.
    std::vector<Instr> defaults;
    std::vector<Instr> code;
    std::vector<ShaderParam> params;
    /// Constant registers and their values (floats, or a string).
    std::vector<std::pair<int, std::vector<float>>> floatConstants;
    std::vector<std::pair<int, std::string>> stringConstants;
    /// Global variables (P, N, Ci, L, Cl...) by name.
    std::map<std::string, int> globals;
    /// Per register: 1 where the body may change it (an instruction's result, or a call's
    /// output argument), so a run can tell once whether the shader writes P or I.
    std::vector<uint8_t> written;
};

/// Compiles the shader definition `shader` (with the file's functions) into a program.
/// Returns null after reporting errors.
/// `varyingParams` names parameters of default detail to make varying (primitive variables
/// that vary are bound to them).
std::shared_ptr<Program> generate(const struct Node& shader,
                                  const std::vector<const struct Node*>& functions,
                                  Diagnostics& diag,
                                  const std::vector<std::string>& varyingParams = {});

/// The program as text, one instruction per line (what `slc --dump` prints).
std::string disassemble(const Program& p);

}  // namespace reyes::sl
