// Shading-language tokens and the lexer (RISpec 3.2 §11-§12 lexical rules, C-style comments).
// Private to shading.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "shading/compiler.h"

namespace reyes::sl {

enum class Tok : uint8_t {
    End,
    Identifier,
    Number,
    String,
    Punct,  ///< operators and separators, in `text`
    Hash,   ///< '#' first on its line: a preprocessor directive follows
};

struct Token {
    Tok kind = Tok::End;
    std::string text;  ///< identifier, punctuation, the decoded string, or the number as written
    double number = 0;
    SourceLoc loc;
    bool lineStart = false;  ///< first token of its (logical) line
    /// Macros this token came out of (no macro expands inside its own expansion).
    std::shared_ptr<const std::vector<std::string>> hidden;

    bool is(const char* punct) const { return kind == Tok::Punct && text == punct; }
    bool isIdent(const char* name) const { return kind == Tok::Identifier && text == name; }
};

/// Splits one source text into tokens. Errors (an unterminated string or comment, a stray
/// character) are reported and lexing goes on.
std::vector<Token> lex(const std::string& text, std::shared_ptr<const std::string> file,
                       Diagnostics& diag);

}  // namespace reyes::sl
