// Parameter lists of RIB requests: typed, declared tokens with their values.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace reyes {

/// Storage classes of primitive variables (RISpec 3.2 §5.x, plus PRMan's facevertex).
enum class StorageClass : uint8_t { Constant, Uniform, Varying, Vertex, FaceVarying, FaceVertex };

/// Value types of tokens. Color has as many components as ColorSamples says (3 by default).
enum class ParamType : uint8_t {
    Float,
    Integer,
    String,
    Color,
    Point,
    Vector,
    Normal,
    HPoint,
    Matrix,
    MPoint,
};

const char* storageClassName(StorageClass c);
const char* paramTypeName(ParamType t);
/// Numbers per element of the type (color: nColor).
int componentCount(ParamType t, int nColor = 3);
/// True for the types whose values are stored as floats.
bool isFloatType(ParamType t);

/// A declaration: "[class] type['[' n ']']", as in Declare "st" "varying float[2]".
struct TypeDecl {
    StorageClass storage = StorageClass::Uniform;
    ParamType type = ParamType::Float;
    int arraySize = 1;    ///< n of type[n]; 1 when not an array
    bool isArray = false; ///< written with [n]

    /// Numbers (or strings) per element of the declared variable: components x arraySize.
    int elementSize(int nColor = 3) const { return componentCount(type, nColor) * arraySize; }
    /// Canonical text: "uniform float[2]".
    std::string str() const;
    bool operator==(const TypeDecl&) const = default;
};

/// Parses "[class] [type] ['[' n ']'] [name]". With `name` null, a name is an error (Declare's
/// form); otherwise the trailing name is stored there (inline declarations). On failure returns
/// nullopt and says why in `error`.
std::optional<TypeDecl> parseTypeDecl(std::string_view text, std::string* name,
                                      std::string* error);

/// True when a parameter token string carries an inline declaration ("uniform float foo").
bool isInlineDeclaration(std::string_view token);

/// One parameter of a request. Exactly one of the value vectors is used, as `decl.type` says.
struct Param {
    std::string name;         ///< the bare name ("Kd", "st")
    TypeDecl decl;
    bool inlineDecl = false;  ///< the token carried its own declaration
    /// False for tokens that were not declared anywhere (accepted only on shader calls, where
    /// the shader's own parameter list gives the type): values are then as they appeared.
    bool typed = true;
    std::vector<float> floats;
    std::vector<int> ints;
    std::vector<std::string> strings;

    /// Number of stored values (floats, ints or strings).
    size_t valueCount() const;
    bool isString() const { return decl.type == ParamType::String; }
    bool isInt() const { return decl.type == ParamType::Integer; }
    bool isFloat() const { return isFloatType(decl.type); }
    /// The token as it would be written: "Kd" or "uniform float Kd".
    std::string token() const;
    bool operator==(const Param&) const = default;
};

/// The parameter list of a request, in order of appearance.
class ParamList {
public:
    std::vector<Param> items;

    const Param* find(std::string_view name) const;
    Param* find(std::string_view name);
    bool empty() const { return items.empty(); }
    size_t size() const { return items.size(); }
    auto begin() const { return items.begin(); }
    auto end() const { return items.end(); }
    auto begin() { return items.begin(); }
    auto end() { return items.end(); }

    /// Typed lookups with defaults, for single-valued parameters of the right type.
    float getFloat(std::string_view name, float fallback) const;
    int getInt(std::string_view name, int fallback) const;
    std::string getString(std::string_view name, const std::string& fallback) const;

    bool operator==(const ParamList&) const = default;
};

}  // namespace reyes
