// C++ stand-ins for the standard shaders (RISpec 3.2 Appendix A) until the shading language
// arrives: surfaces defaultsurface, constant, matte, plastic; lights ambientlight,
// distantlight, pointlight, spotlight. They implement the same Shader/LightShader interfaces
// the shading-language interpreter will.
#pragma once

#include <memory>

#include "reyes/attributes.h"
#include "shading/shading.h"

namespace reyes {

/// The surface shader for `binding` (null: defaultsurface). Unknown names are reported once by
/// the caller and fall back to defaultsurface.
std::shared_ptr<const Shader> makeBuiltinSurface(const ShaderBinding* binding, bool* known);

/// The light for `binding`; `shaderToCamera` is its coordinate system at shutter open.
std::shared_ptr<const LightShader> makeBuiltinLight(const ShaderBinding& binding,
                                                    const Mat4& shaderToCamera, bool* known);

}  // namespace reyes
