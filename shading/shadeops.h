// Built-in functions of the shading language (RISpec 3.2 §15): their signatures, for the code
// generator, and their grid implementations, for the interpreter. Each shadeop is a free
// function over the active points of a grid, grouped by category in shadeops_<category>.cpp.
// Private to shading.
#pragma once

#include <atomic>
#include <cstdio>
#include <string>
#include <vector>

#include "shading/shading.h"
#include "shading/sl_program.h"
#include "util/diagnostics.h"

namespace reyes::sl {

class Vm;
using ShadeOp = void (*)(Vm& vm, const Instr& call);

/// Argument and result kinds of a signature.
enum class Arg : uint8_t {
    Float,
    Color,
    Point,   ///< point, vector or normal
    Triple,  ///< any triple; a result of this kind has the first triple argument's type
    Matrix,
    String,
    Void,
    Output,  ///< a variable of any type the call writes (attribute(), option(), ...)
};

struct Builtin {
    const char* name;
    Arg result;
    std::vector<Arg> args;
    ShadeOp op;
    /// The result is varying whatever the arguments (it reads lights or the grid).
    bool alwaysVarying = false;
    /// Extra trailing arguments are accepted ("name", value pairs of texture calls).
    bool optionalPairs = false;
    /// Any number of extra arguments of any type (printf, format, concat).
    bool variadic = false;
};

/// Moves a grid's border points a quarter of a micropolygon inwards (`points[k]` belongs to
/// grid point `active[k]`; `grid` is the grid's P or Pbase): rays leaving a concave crease
/// then meet the neighbouring face ahead of them instead of at their origin.
void stepOffBorders(const reyes::ShadingGrid& g, const std::vector<reyes::ShadeVec>& grid,
                    const std::vector<size_t>& active, std::vector<reyes::ShadeVec>& points);

/// A run-time warning at the call's place, once per shadeop `site` in the run (to the
/// renderer's diagnostics: "file:line:col: warning: message").
inline void warnOnce(const char* site, const SourceLoc& loc, const std::string& message) {
    runtimeWarningOnce(std::string("shadeop ") + site, loc, message);
}

/// Every built-in, overloads next to each other.
const std::vector<Builtin>& builtins();

// The category tables that builtins() joins.
void addMathBuiltins(std::vector<Builtin>& out);
void addGeometryBuiltins(std::vector<Builtin>& out);
void addMoreGeometryBuiltins(std::vector<Builtin>& out);
void addLightingBuiltins(std::vector<Builtin>& out);
void addNoiseBuiltins(std::vector<Builtin>& out);
void addSplineBuiltins(std::vector<Builtin>& out);
void addMessageBuiltins(std::vector<Builtin>& out);
void addTextureBuiltins(std::vector<Builtin>& out);
void addStringBuiltins(std::vector<Builtin>& out);

}  // namespace reyes::sl
