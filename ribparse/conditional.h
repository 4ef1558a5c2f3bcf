// Conditional RIB: the expression language of IfBegin/ElseIf (PRMan-style), e.g.
//   IfBegin "$Frame >= 10 && $user:pass == 'beauty'"
//   IfBegin "defined(user:quality) && $user:layer =~ 'key*'"
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace reyes {

/// A value in a condition: a number or a string.
struct ExprValue {
    bool isString = false;
    double number = 0;
    std::string text;
};

/// Looks up "$name" (without the '$'): "Frame", "user:pass", "Attribute:identifier:name".
using ConditionLookup = std::function<std::optional<ExprValue>(std::string_view name)>;

/// Evaluates `expr`. Operators: || && ! == != < <= > >= =~ (glob match: * ? [set]) + - * /,
/// parentheses, 'strings', numbers, $variables, defined(name), concat(a, ...). Returns nullopt
/// on a syntax error or an unknown variable, with the reason in `error`.
std::optional<bool> evaluateCondition(std::string_view expr, const ConditionLookup& lookup,
                                      std::string* error);

/// Glob match: '*' any run, '?' one character, '[abc]'/'[a-z]'/'[!a]' sets.
bool globMatch(std::string_view pattern, std::string_view text);

}  // namespace reyes
