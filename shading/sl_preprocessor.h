// The shading-language preprocessor: #include, #define (object- and function-like macros),
// #undef, #if/#ifdef/#ifndef/#elif/#else/#endif, #error; #pragma and #line are accepted and
// ignored. It works on tokens, so every token keeps the file and line it came from (a macro's
// tokens are reported where the macro is used). Private to shading.
#pragma once

#include <string>
#include <vector>

#include "shading/sl_lexer.h"

namespace reyes::sl {

/// The tokens of `text` (read from `name`) after preprocessing, ending with an End token.
std::vector<Token> preprocess(const std::string& text, const std::string& name,
                              const SlCompileOptions& options, Diagnostics& diag);

}  // namespace reyes::sl
