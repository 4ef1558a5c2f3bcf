// Shaders by name for a render: found on Option "searchpath" "shader" (':'-separated folders,
// '@' the shipped library, relative folders from the working directory and then from the RIB
// file's folder; by default ".:@", or $REYES_SHADER_PATH), compiled once at first use, and
// bound to each Surface/LightSource call's parameters. A shader that is missing or does not compile is reported and replaced by
// defaultsurface (surfaces) or left dark (lights): the render goes on.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "reyes/attributes.h"
#include "shading/compiler.h"
#include "shading/shading.h"
#include "util/diagnostics.h"

namespace reyes {

class ShaderLibrary {
public:
    ShaderLibrary(std::string searchPath, Diagnostics& diag);

    /// The surface, displacement or volume shader `binding` names, bound to its parameters;
    /// `wantType` is the kind the request needs ("surface", "displacement").
    std::shared_ptr<const Shader> shader(const ShaderBinding& binding, const std::string& wantType,
                                         const Mat4& shaderToCamera);
    /// The light shader `binding` names, or null (reported).
    std::shared_ptr<const LightShader> light(const ShaderBinding& binding,
                                             const Mat4& shaderToCamera);
    /// defaultsurface, for primitives without a Surface.
    std::shared_ptr<const Shader> defaultSurface();

    /// The folder of the shipped shader library ('@').
    static std::string shippedFolder();

private:
    std::shared_ptr<const CompiledShader> compiled(const std::string& name, const SourceLoc& loc);
    std::string find(const std::string& name, const SourceLoc& loc) const;
    static std::vector<ShaderArgument> arguments(const ParamList& params);
    void reportBinding(const Diagnostics& sd, const ShaderBinding& b);

    std::string searchPath_;
    Diagnostics& diag_;
    std::mutex mutex_;
    std::map<std::string, std::shared_ptr<const CompiledShader>> cache_;
    std::shared_ptr<const Shader> default_;
};

}  // namespace reyes
