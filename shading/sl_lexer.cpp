#include "shading/sl_lexer.h"

#include <cctype>
#include <cstdlib>

namespace reyes::sl {

namespace {

bool identStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool identChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// Two-character operators first, then single ones.
const char* const kPuncts2[] = {"+=", "-=", "*=", "/=", "==", "!=", "<=", ">=", "&&", "||", "##"};
const char kPuncts1[] = "+-*/^.=<>!?:;,(){}[]%&|~";

}  // namespace

std::vector<Token> lex(const std::string& text, std::shared_ptr<const std::string> file,
                       Diagnostics& diag) {
    std::vector<Token> out;
    size_t i = 0, n = text.size();
    int line = 1, col = 1;
    bool lineStart = true;  // no token yet on this logical line
    auto loc = [&] { return SourceLoc{file, line, col}; };
    auto advance = [&](size_t k) {
        for (size_t e = i + k; i < e && i < n; ++i) {
            if (text[i] == '\n') {
                ++line;
                col = 1;
            } else {
                ++col;
            }
        }
    };
    while (i < n) {
        char c = text[i];
        if (c == '\n') {
            advance(1);
            lineStart = true;
            continue;
        }
        if (c == '\\' && i + 1 < n && (text[i + 1] == '\n' || text[i + 1] == '\r')) {
            // Line continuation: the logical line goes on.
            advance(text[i + 1] == '\r' && i + 2 < n && text[i + 2] == '\n' ? 3 : 2);
            continue;
        }
        if (std::isspace(static_cast<unsigned char>(c))) {
            advance(1);
            continue;
        }
        if (c == '/' && i + 1 < n && text[i + 1] == '/') {
            while (i < n && text[i] != '\n') advance(1);
            continue;
        }
        if (c == '/' && i + 1 < n && text[i + 1] == '*') {
            SourceLoc start = loc();
            advance(2);
            while (i < n && !(text[i] == '*' && i + 1 < n && text[i + 1] == '/')) advance(1);
            if (i >= n) {
                diag.error(start, "unterminated comment");
                break;
            }
            advance(2);
            continue;
        }
        Token t;
        t.loc = loc();
        t.lineStart = lineStart;
        lineStart = false;
        if (c == '#' && t.lineStart) {
            t.kind = Tok::Hash;
            t.text = "#";
            advance(1);
        } else if (identStart(c)) {
            size_t e = i;
            while (e < n && identChar(text[e])) ++e;
            t.kind = Tok::Identifier;
            t.text = text.substr(i, e - i);
            advance(e - i);
        } else if (std::isdigit(static_cast<unsigned char>(c)) ||
                   (c == '.' && i + 1 < n && std::isdigit(static_cast<unsigned char>(text[i + 1])))) {
            const char* begin = text.c_str() + i;
            char* end = nullptr;
            t.number = std::strtod(begin, &end);
            size_t len = size_t(end - begin);
            // strtod reads hex and "inf"; RSL numbers are decimal only.
            size_t e = i;
            while (e < n && (std::isdigit(static_cast<unsigned char>(text[e])) || text[e] == '.')) ++e;
            if (e < n && (text[e] == 'e' || text[e] == 'E')) {
                size_t x = e + 1;
                if (x < n && (text[x] == '+' || text[x] == '-')) ++x;
                if (x < n && std::isdigit(static_cast<unsigned char>(text[x]))) {
                    e = x;
                    while (e < n && std::isdigit(static_cast<unsigned char>(text[e]))) ++e;
                }
            }
            if (len != e - i) t.number = std::strtod(text.substr(i, e - i).c_str(), nullptr);
            t.kind = Tok::Number;
            t.text = text.substr(i, e - i);
            advance(e - i);
            // C's float suffix (0.5f): Aqsis's and 3Delight's compilers read it as the number.
            if (i < n && (text[i] == 'f' || text[i] == 'F') && !(i + 1 < n && identChar(text[i + 1])))
                advance(1);
            if (i < n && identChar(text[i])) {
                diag.error(loc(), "malformed number '" + t.text + text[i] + "'");
                while (i < n && identChar(text[i])) advance(1);
            }
        } else if (c == '"') {
            t.kind = Tok::String;
            advance(1);
            bool closed = false;
            while (i < n) {
                char d = text[i];
                if (d == '"') {
                    closed = true;
                    advance(1);
                    break;
                }
                if (d == '\n') break;
                if (d == '\\' && i + 1 < n) {
                    char e = text[i + 1];
                    switch (e) {
                        case 'n': t.text += '\n'; break;
                        case 't': t.text += '\t'; break;
                        case 'r': t.text += '\r'; break;
                        case '\\': t.text += '\\'; break;
                        case '"': t.text += '"'; break;
                        case '\n': break;  // continued string
                        default: t.text += e; break;
                    }
                    advance(2);
                    continue;
                }
                t.text += d;
                advance(1);
            }
            if (!closed) diag.error(t.loc, "unterminated string");
        } else {
            bool matched = false;
            for (const char* p : kPuncts2) {
                if (i + 1 < n && text[i] == p[0] && text[i + 1] == p[1]) {
                    t.kind = Tok::Punct;
                    t.text = p;
                    advance(2);
                    matched = true;
                    break;
                }
            }
            if (!matched) {
                for (const char* p = kPuncts1; *p; ++p) {
                    if (c == *p) {
                        t.kind = Tok::Punct;
                        t.text = std::string(1, c);
                        advance(1);
                        matched = true;
                        break;
                    }
                }
            }
            if (!matched) {
                std::string shown = std::isprint(static_cast<unsigned char>(c))
                                        ? std::string("'") + c + "'"
                                        : "byte " + std::to_string(int(static_cast<unsigned char>(c)));
                diag.error(t.loc, "unexpected character " + shown);
                advance(1);
                continue;
            }
        }
        out.push_back(std::move(t));
    }
    Token end;
    end.kind = Tok::End;
    end.loc = loc();
    end.lineStart = true;
    out.push_back(end);
    return out;
}

}  // namespace reyes::sl
