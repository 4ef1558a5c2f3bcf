// The shading-language compiler's public interface: RSL source (RISpec 3.2 §11-§15, with the
// preprocessor) in, diagnostics as "file.sl:LINE:COL: error: message" out, reported to a
// util Diagnostics (the renderer's own, or a collecting one: Diagnostics{Collect{}}).
//
// Shaders are type-checked and compiled to programs for the grid-SIMD interpreter; bound to
// their parameter values they implement shading.h's Shader and LightShader.
#pragma once

#include <glm/mat4x4.hpp>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "util/diagnostics.h"

namespace reyes {

struct SlCompileOptions {
    std::vector<std::string> includePath;                        ///< for #include "..." / <...>
    std::vector<std::pair<std::string, std::string>> defines;    ///< -D name=value
};

class Shader;
class LightShader;
/// A compiled shader program (opaque outside shading).
struct CompiledShader;

/// Compiles `path` (its first shader definition, with the file's functions). Null after
/// reporting errors.
std::shared_ptr<const CompiledShader> compileShaderFile(const std::string& path,
                                                        const SlCompileOptions& options,
                                                        Diagnostics& diag);
std::shared_ptr<const CompiledShader> compileShaderSource(const std::string& source,
                                                          const std::string& name,
                                                          const SlCompileOptions& options,
                                                          Diagnostics& diag);
/// "surface", "displacement", "light", "volume" or "imager", and the shader's name.
const std::string& shaderType(const CompiledShader& shader);
const std::string& shaderName(const CompiledShader& shader);
/// The compiled form as text (registers and instructions).
std::string disassemble(const CompiledShader& shader);

/// A value given to a shader parameter (RIB: Surface "plastic" "Kd" [0.8]).
struct ShaderArgument {
    std::string name;
    std::vector<float> floats;
    std::vector<std::string> strings;
};

/// The shader with these parameter values, ready to run on grids: a surface, displacement or
/// volume shader. Unknown parameters and values of the wrong size are reported to `diag` (if
/// given) and left at their defaults. `shaderToCurrent` is the shader's own space ("shader":
/// where RIB declared it; identity if null): point, vector and normal values are given there.
std::shared_ptr<const Shader> bindShader(std::shared_ptr<const CompiledShader> shader,
                                         const std::vector<ShaderArgument>& arguments,
                                         Diagnostics* diag = nullptr,
                                         const glm::mat4* shaderToCurrent = nullptr);
/// The same for a light shader.
std::shared_ptr<const LightShader> bindLightShader(std::shared_ptr<const CompiledShader> shader,
                                                   const std::vector<ShaderArgument>& arguments,
                                                   Diagnostics* diag = nullptr,
                                                   const glm::mat4* shaderToCurrent = nullptr);

/// Reads, preprocesses and parses `path`. False when errors were reported. `dump`, when given,
/// receives the syntax tree as indented text.
bool checkShaderFile(const std::string& path, const SlCompileOptions& options, Diagnostics& diag,
                     std::string* dump = nullptr);
/// The same for source text; `name` is used in diagnostics and to resolve relative #includes.
bool checkShaderSource(const std::string& source, const std::string& name,
                       const SlCompileOptions& options, Diagnostics& diag,
                       std::string* dump = nullptr);

}  // namespace reyes
