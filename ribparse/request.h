// A RIB request in generic form: its name, positional arguments and parameter list. The parser
// builds these, the validator checks them, and Ri::dispatch turns them into typed calls; the
// writer and the recorder receive them back through Ri::unhandled.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "params.h"
#include "util/diagnostics.h"

namespace reyes {

using Matrix = std::array<float, 16>;  ///< row-major, RISpec order (row vectors: p' = p M)
using BoundBox = std::array<float, 6>;  ///< xmin xmax ymin ymax zmin zmax

/// A light or object handle: RISpec's integer sequence number or PRMan's string name.
struct Handle {
    std::string id;
    bool numeric = false;  ///< written as a number in RIB
    bool operator==(const Handle&) const = default;
};

/// A Basis argument: a standard basis name or an explicit 4x4 matrix.
struct BasisArg {
    std::string name;  ///< empty when the matrix was given
    Matrix matrix{};
    bool operator==(const BasisArg&) const = default;
};

/// Syntactic kinds of positional arguments.
enum class ArgKind : uint8_t {
    Float,
    Int,
    String,
    FloatArray,
    IntArray,
    StringArray,
    Matrix,  ///< 16 numbers, bracketed or loose
    Bound,   ///< 6 numbers, bracketed or loose
    Handle,
    Basis,
};

const char* argKindName(ArgKind k);

/// One positional argument. Only the members its kind uses are set.
struct Arg {
    ArgKind kind = ArgKind::Float;
    float f = 0;
    int i = 0;
    std::string s;
    std::vector<float> floats;  // FloatArray, Matrix, Bound, Basis matrix
    std::vector<int> ints;
    std::vector<std::string> strings;
    bool numeric = false;  // Handle written as a number

    bool operator==(const Arg&) const = default;
};

/// A request in generic form.
struct Request {
    std::string name;
    std::vector<Arg> args;
    ParamList params;
    SourceLoc loc;

    /// Equal name, arguments and parameters (locations are not compared).
    bool sameCall(const Request& other) const {
        return name == other.name && args == other.args && params == other.params;
    }
};

}  // namespace reyes
