#include "conditional.h"

#include <cctype>
#include <charconv>
#include <cmath>

#include "util/diagnostics.h"

namespace reyes {

namespace {

constexpr int kMaxDepth = 200;

class ConditionParser {
public:
    ConditionParser(std::string_view text, const ConditionLookup& lookup)
        : s_(text), lookup_(lookup) {}

    std::optional<ExprValue> parseAll() {
        auto v = parseOr();
        if (!v) return v;
        skipSpace();
        if (pos_ != s_.size()) return fail("unexpected '" + std::string(s_.substr(pos_, 10)) + "'");
        return v;
    }
    const std::string& error() const { return error_; }

    static bool truthy(const ExprValue& v) { return v.isString ? !v.text.empty() : v.number != 0; }

private:
    std::optional<ExprValue> fail(std::string why) {
        if (error_.empty()) error_ = std::move(why);
        return std::nullopt;
    }
    void skipSpace() {
        while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    }
    bool accept(std::string_view op) {
        skipSpace();
        if (s_.substr(pos_, op.size()) == op) {
            pos_ += op.size();
            return true;
        }
        return false;
    }
    static ExprValue number(double v) { return ExprValue{false, v, {}}; }
    static ExprValue boolean(bool b) { return number(b ? 1 : 0); }
    static std::string asText(const ExprValue& v) {
        if (v.isString) return v.text;
        char buf[64];
        auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v.number);
        return std::string(buf, p);
    }

    struct DepthGuard {
        int& depth;
        explicit DepthGuard(int& d) : depth(d) { ++depth; }
        ~DepthGuard() { --depth; }
    };

    std::optional<ExprValue> parseOr() {
        DepthGuard guard(depth_);
        if (depth_ > kMaxDepth) return fail("expression nested too deeply");
        auto left = parseAnd();
        while (left && accept("||")) {
            auto right = parseAnd();
            if (!right) return right;
            left = boolean(truthy(*left) || truthy(*right));
        }
        return left;
    }
    std::optional<ExprValue> parseAnd() {
        auto left = parseCompare();
        while (left && accept("&&")) {
            auto right = parseCompare();
            if (!right) return right;
            left = boolean(truthy(*left) && truthy(*right));
        }
        return left;
    }
    std::optional<ExprValue> parseCompare() {
        auto left = parseSum();
        if (!left) return left;
        static constexpr std::string_view ops[] = {"==", "!=", "<=", ">=", "=~", "<", ">"};
        for (std::string_view op : ops) {
            if (!accept(op)) continue;
            auto right = parseSum();
            if (!right) return right;
            if (op == "=~") return boolean(globMatch(asText(*right), asText(*left)));
            int cmp;
            if (!left->isString && !right->isString) {
                cmp = left->number < right->number ? -1 : left->number > right->number ? 1 : 0;
            } else {
                cmp = asText(*left).compare(asText(*right));
                cmp = cmp < 0 ? -1 : cmp > 0 ? 1 : 0;
            }
            if (op == "==") return boolean(cmp == 0);
            if (op == "!=") return boolean(cmp != 0);
            if (op == "<=") return boolean(cmp <= 0);
            if (op == ">=") return boolean(cmp >= 0);
            if (op == "<") return boolean(cmp < 0);
            return boolean(cmp > 0);
        }
        return left;
    }
    std::optional<ExprValue> parseSum() {
        auto left = parseProduct();
        for (;;) {
            if (!left) return left;
            bool plus = accept("+");
            if (!plus && !accept("-")) return left;
            auto right = parseProduct();
            if (!right) return right;
            if (left->isString || right->isString) return fail("arithmetic on a string");
            left = number(plus ? left->number + right->number : left->number - right->number);
        }
    }
    std::optional<ExprValue> parseProduct() {
        auto left = parseUnary();
        for (;;) {
            if (!left) return left;
            bool times = accept("*");
            if (!times && !accept("/")) return left;
            auto right = parseUnary();
            if (!right) return right;
            if (left->isString || right->isString) return fail("arithmetic on a string");
            if (!times && right->number == 0) return fail("division by zero");
            left = number(times ? left->number * right->number : left->number / right->number);
        }
    }
    std::optional<ExprValue> parseUnary() {
        DepthGuard guard(depth_);
        if (depth_ > kMaxDepth) return fail("expression nested too deeply");
        skipSpace();
        if (pos_ < s_.size() && s_[pos_] == '!' && s_.substr(pos_, 2) != "!=") {
            ++pos_;
            auto v = parseUnary();
            if (!v) return v;
            return boolean(!truthy(*v));
        }
        if (accept("-")) {
            auto v = parseUnary();
            if (!v) return v;
            if (v->isString) return fail("'-' before a string");
            return number(-v->number);
        }
        return parsePrimary();
    }
    static bool isNameChar(char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == ':' || c == '.';
    }
    std::string_view readName() {
        size_t start = pos_;
        while (pos_ < s_.size() && isNameChar(s_[pos_])) ++pos_;
        return s_.substr(start, pos_ - start);
    }
    std::optional<ExprValue> variable(std::string_view name) {
        if (name.empty()) return fail("'$' without a variable name");
        auto v = lookup_(name);
        if (!v) return fail("unknown variable $" + std::string(name));
        return v;
    }
    std::optional<ExprValue> parsePrimary() {
        skipSpace();
        if (pos_ >= s_.size()) return fail("expression ends early");
        char c = s_[pos_];
        if (c == '(') {
            ++pos_;
            auto v = parseOr();
            if (!v) return v;
            if (!accept(")")) return fail("missing ')'");
            return v;
        }
        if (c == '\'' || c == '"') {
            size_t end = s_.find(c, pos_ + 1);
            if (end == std::string_view::npos) return fail("unterminated string in expression");
            ExprValue v{true, 0, std::string(s_.substr(pos_ + 1, end - pos_ - 1))};
            pos_ = end + 1;
            return v;
        }
        if (c == '$') {
            ++pos_;
            bool braced = pos_ < s_.size() && s_[pos_] == '{';
            if (braced) ++pos_;
            std::string_view name = readName();
            if (braced && !accept("}")) return fail("missing '}'");
            return variable(name);
        }
        if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
            double v;
            auto [p, ec] = std::from_chars(s_.data() + pos_, s_.data() + s_.size(), v);
            if (ec != std::errc()) return fail("malformed number");
            pos_ = size_t(p - s_.data());
            return number(v);
        }
        if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
            std::string_view name = readName();
            if (!accept("(")) {
                if (name == "true") return boolean(true);
                if (name == "false") return boolean(false);
                return ExprValue{true, 0, std::string(name)};  // a bare word is a string
            }
            return call(name);
        }
        return fail(std::string("unexpected '") + c + "'");
    }
    std::optional<ExprValue> call(std::string_view fn) {
        if (fn == "defined") {
            skipSpace();
            if (pos_ < s_.size() && s_[pos_] == '$') ++pos_;
            std::string_view name = readName();
            if (!accept(")")) return fail("missing ')' after defined(");
            return boolean(lookup_(name).has_value());
        }
        if (fn == "concat") {
            std::string out;
            if (accept(")")) return ExprValue{true, 0, out};
            do {
                auto v = parseOr();
                if (!v) return v;
                out += asText(*v);
            } while (accept(","));
            if (!accept(")")) return fail("missing ')' after concat(");
            return ExprValue{true, 0, out};
        }
        return fail("unknown function " + std::string(fn) + "()");
    }

    std::string_view s_;
    const ConditionLookup& lookup_;
    size_t pos_ = 0;
    int depth_ = 0;
    std::string error_;
};

bool matchSet(std::string_view pattern, size_t& i, char c) {
    // pattern[i] is '['; on return i is past the closing ']'.
    size_t j = i + 1;
    bool negate = j < pattern.size() && (pattern[j] == '!' || pattern[j] == '^');
    if (negate) ++j;
    bool found = false;
    bool first = true;
    while (j < pattern.size() && (first || pattern[j] != ']')) {
        first = false;
        char lo = pattern[j];
        if (j + 2 < pattern.size() && pattern[j + 1] == '-' && pattern[j + 2] != ']') {
            if (c >= lo && c <= pattern[j + 2]) found = true;
            j += 3;
        } else {
            if (c == lo) found = true;
            ++j;
        }
    }
    i = j < pattern.size() ? j + 1 : j;
    return found != negate;
}

}  // namespace

bool globMatch(std::string_view pattern, std::string_view text) {
    // Iterative matcher with one backtrack point for the last '*': linear in practice and no
    // recursion, so hostile patterns cannot blow the stack.
    size_t p = 0, t = 0;
    size_t starP = std::string_view::npos, starT = 0;
    while (t < text.size()) {
        if (p < pattern.size() && pattern[p] == '*') {
            starP = p++;
            starT = t;
            continue;
        }
        if (p < pattern.size()) {
            if (pattern[p] == '?') {
                ++p;
                ++t;
                continue;
            }
            if (pattern[p] == '[') {
                size_t q = p;
                if (matchSet(pattern, q, text[t])) {
                    p = q;
                    ++t;
                    continue;
                }
            } else if (pattern[p] == text[t]) {
                ++p;
                ++t;
                continue;
            }
        }
        if (starP == std::string_view::npos) return false;
        p = starP + 1;
        t = ++starT;
    }
    while (p < pattern.size() && pattern[p] == '*') ++p;
    return p == pattern.size();
}

std::optional<bool> evaluateCondition(std::string_view expr, const ConditionLookup& lookup,
                                      std::string* error) {
    ConditionParser parser(expr, lookup);
    auto v = parser.parseAll();
    if (!v) {
        if (error) *error = parser.error();
        return std::nullopt;
    }
    return ConditionParser::truthy(*v);
}

}  // namespace reyes
