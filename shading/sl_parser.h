// The shading-language parser: preprocessed tokens to a syntax tree (RISpec 3.2 §11-§14
// grammar: shader and function definitions, declarations, statements, expressions with RSL's
// precedence, where '.' (dot product) binds tighter than '*' and '^' (cross product) sits
// between '*' and '+'). Private to shading.
#pragma once

#include <vector>

#include "shading/sl_ast.h"
#include "shading/sl_lexer.h"

namespace reyes::sl {

/// Parses a whole shader file. Errors are reported and parsing resumes at the next statement
/// or definition; the tree then holds what could be read.
NodePtr parse(const std::vector<Token>& tokens, Diagnostics& diag);

}  // namespace reyes::sl
