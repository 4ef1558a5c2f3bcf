#include "shading/sl_preprocessor.h"

#include <algorithm>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace reyes::sl {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxIncludeDepth = 64;
constexpr size_t kMaxExpansions = 1000000;  // a runaway macro is an error, not a hang

struct Macro {
    bool function = false;
    std::vector<std::string> params;
    std::vector<Token> body;
    SourceLoc loc;
};

struct Conditional {
    bool active;    // this branch is being read
    bool taken;     // some branch of this #if has been taken (or the whole #if is skipped)
    bool elseSeen;
    SourceLoc loc;
};

class Preprocessor {
public:
  Preprocessor(const SlCompileOptions& options, Diagnostics& diag)
      : options_(options), diag_(diag) {
      for (const auto& [name, value] : options.defines) {
          Macro m;
          auto file = std::make_shared<const std::string>("<command line>");
          std::vector<Token> toks = lex(value.empty() ? "1" : value, file, diag_);
          toks.pop_back();
          m.body = std::move(toks);
          macros_[name] = std::move(m);
      }
  }

    void file(const std::string& text, const std::string& name, int depth) {
        auto fileName = std::make_shared<const std::string>(name);
        std::vector<Token> toks = lex(text, fileName, diag_);
        dirs_.push_back(fs::path(name).parent_path().string());
        size_t pos = 0;
        std::deque<Token> pending;
        const size_t conditionalsAtStart = conds_.size();
        // The next token: from a macro expansion, else from the file.
        auto next = [&](bool fromFileOnly) -> Token {
            if (!fromFileOnly && !pending.empty()) {
                Token t = std::move(pending.front());
                pending.pop_front();
                return t;
            }
            return toks[std::min(pos++, toks.size() - 1)];
        };
        auto peekIsParen = [&]() {
            if (!pending.empty()) return pending.front().is("(");
            return toks[std::min(pos, toks.size() - 1)].is("(");
        };
        for (;;) {
            if (pending.empty()) {
                const Token& t = toks[std::min(pos, toks.size() - 1)];
                if (t.kind == Tok::End) break;
                if (t.kind == Tok::Hash) {
                    ++pos;
                    directive(toks, pos, depth);
                    continue;
                }
                if (!active()) {
                    ++pos;
                    continue;
                }
            }
            Token t = next(false);
            if (t.kind == Tok::Identifier && expandable(t)) {
                const Macro& m = macros_.at(t.text);
                if (m.function && !peekIsParen()) {
                    out_.push_back(std::move(t));
                    continue;
                }
                std::vector<std::vector<Token>> args;
                if (m.function) {
                    next(false);  // (
                    if (!readArgs(next, args, t)) continue;
                    if (args.size() == 1 && args[0].empty() && m.params.empty()) args.clear();
                    if (args.size() != m.params.size()) {
                        diag_.error(t.loc, "macro '" + t.text + "' takes " +
                                               std::to_string(m.params.size()) +
                                               " arguments, given " + std::to_string(args.size()));
                        continue;
                    }
                }
                if (++expansions_ > kMaxExpansions) {
                    if (expansions_ == kMaxExpansions + 1)
                        diag_.error(t.loc, "too many macro expansions (recursive macro?)");
                    continue;
                }
                std::vector<Token> result = substitute(m, args, t);
                pending.insert(pending.begin(), std::make_move_iterator(result.begin()),
                               std::make_move_iterator(result.end()));
                continue;
            }
            out_.push_back(std::move(t));
        }
        while (conds_.size() > conditionalsAtStart) {
            diag_.error(conds_.back().loc, "#if without #endif");
            conds_.pop_back();
        }
        dirs_.pop_back();
        if (depth == 0) endLoc_ = toks.back().loc;
    }

    std::vector<Token> take() {
        Token end;
        end.kind = Tok::End;
        end.loc = endLoc_;
        out_.push_back(end);
        return std::move(out_);
    }

private:
    bool active() const { return conds_.empty() || conds_.back().active; }

    bool expandable(const Token& t) const {
        if (!macros_.count(t.text)) return false;
        if (t.hidden && std::find(t.hidden->begin(), t.hidden->end(), t.text) != t.hidden->end())
            return false;
        return true;
    }

    template <class Next>
    bool readArgs(Next& next, std::vector<std::vector<Token>>& args, const Token& use) {
        args.emplace_back();
        int depth = 1;
        for (;;) {
            Token a = next(false);
            if (a.kind == Tok::End) {
                diag_.error(use.loc, "unterminated arguments of macro '" + use.text + "'");
                return false;
            }
            if (a.is("(")) ++depth;
            if (a.is(")") && --depth == 0) return true;
            if (a.is(",") && depth == 1) {
                args.emplace_back();
                continue;
            }
            args.back().push_back(std::move(a));
        }
    }

    std::vector<Token> substitute(const Macro& m, const std::vector<std::vector<Token>>& args,
                                  const Token& use) {
        auto hidden = std::make_shared<std::vector<std::string>>();
        if (use.hidden) *hidden = *use.hidden;
        hidden->push_back(use.text);
        std::vector<Token> result;
        for (size_t b = 0; b < m.body.size(); ++b) {
            const Token& bt = m.body[b];
            // name ## name pastes two tokens into one identifier or number.
            if (bt.is("##") && !result.empty() && b + 1 < m.body.size()) {
                Token rhs = m.body[++b];
                std::vector<Token> rhsTokens{rhs};
                if (rhs.kind == Tok::Identifier)
                    for (size_t p = 0; p < m.params.size(); ++p)
                        if (m.params[p] == rhs.text) rhsTokens = args[p];
                if (!rhsTokens.empty()) {
                    result.back().text += rhsTokens.front().text;
                    for (size_t k = 1; k < rhsTokens.size(); ++k) result.push_back(rhsTokens[k]);
                }
                continue;
            }
            bool replaced = false;
            if (bt.kind == Tok::Identifier)
                for (size_t p = 0; p < m.params.size(); ++p)
                    if (m.params[p] == bt.text) {
                        result.insert(result.end(), args[p].begin(), args[p].end());
                        replaced = true;
                        break;
                    }
            if (!replaced) result.push_back(bt);
        }
        auto shared = std::shared_ptr<const std::vector<std::string>>(hidden);
        for (Token& r : result) {
            r.loc = use.loc;
            r.lineStart = false;
            if (r.hidden && r.hidden != shared) {
                auto merged = std::make_shared<std::vector<std::string>>(*shared);
                merged->insert(merged->end(), r.hidden->begin(), r.hidden->end());
                r.hidden = merged;
            } else {
                r.hidden = shared;
            }
        }
        return result;
    }

    // The rest of the directive's logical line.
    static std::vector<Token> lineOf(const std::vector<Token>& toks, size_t& pos) {
        std::vector<Token> line;
        while (pos < toks.size() && toks[pos].kind != Tok::End && !toks[pos].lineStart)
            line.push_back(toks[pos++]);
        return line;
    }

    void directive(const std::vector<Token>& toks, size_t& pos, int depth) {
        SourceLoc at = toks[pos - 1].loc;
        std::vector<Token> line = lineOf(toks, pos);
        if (line.empty()) return;  // a lone '#'
        const std::string& name = line[0].text;
        std::vector<Token> rest(line.begin() + 1, line.end());
        if (name == "if" || name == "ifdef" || name == "ifndef") {
            bool cond = false;
            if (active()) {
                if (name == "if") {
                    cond = evaluate(rest, line[0].loc) != 0;
                } else if (rest.empty() || rest[0].kind != Tok::Identifier) {
                    diag_.error(line[0].loc, "#" + name + " needs a macro name");
                } else {
                    cond = macros_.count(rest[0].text) != 0;
                    if (name == "ifndef") cond = !cond;
                }
            }
            bool outer = active();
            conds_.push_back(Conditional{outer && cond, !outer || cond, false, at});
            return;
        }
        if (name == "elif" || name == "else" || name == "endif") {
            if (conds_.empty()) {
                diag_.error(at, "#" + name + " without #if");
                return;
            }
            Conditional& c = conds_.back();
            if (name == "endif") {
                conds_.pop_back();
                return;
            }
            if (c.elseSeen) {
                diag_.error(at, "#" + name + " after #else");
                return;
            }
            bool outer = conds_.size() < 2 || conds_[conds_.size() - 2].active;
            if (name == "else") {
                c.elseSeen = true;
                c.active = outer && !c.taken;
                c.taken = true;
            } else {
                c.active = false;
                if (outer && !c.taken) {
                    c.active = evaluate(rest, line[0].loc) != 0;
                    c.taken = c.active;
                }
            }
            return;
        }
        if (!active()) return;
        if (name == "define") {
            define(rest, line[0].loc);
        } else if (name == "undef") {
            if (rest.empty() || rest[0].kind != Tok::Identifier)
                diag_.error(line[0].loc, "#undef needs a macro name");
            else
                macros_.erase(rest[0].text);
        } else if (name == "include") {
            include(rest, line[0].loc, depth);
        } else if (name == "error") {
            std::string text;
            for (const Token& t : rest) text += (text.empty() ? "" : " ") + t.text;
            diag_.error(at, "#error " + text);
        } else if (name == "warning") {
            std::string text;
            for (const Token& t : rest) text += (text.empty() ? "" : " ") + t.text;
            diag_.warning(at, "#warning " + text);
        } else if (name == "pragma" || name == "line" || line[0].kind == Tok::Number) {
            // Accepted and ignored (cpp's "# 12 file" line markers included).
        } else {
            diag_.error(line[0].loc, "unknown preprocessor directive '#" + name + "'");
        }
    }

    void define(const std::vector<Token>& rest, const SourceLoc& loc) {
        if (rest.empty() || rest[0].kind != Tok::Identifier) {
            diag_.error(loc, "#define needs a macro name");
            return;
        }
        Macro m;
        m.loc = rest[0].loc;
        size_t b = 1;
        // Function-like only when '(' follows the name with no space between.
        if (rest.size() > 1 && rest[1].is("(") && rest[1].loc.line == rest[0].loc.line &&
            rest[1].loc.col == rest[0].loc.col + int(rest[0].text.size())) {
            m.function = true;
            b = 2;
            bool ok = false;
            while (b < rest.size()) {
                if (rest[b].is(")")) {
                    ok = true;
                    ++b;
                    break;
                }
                if (rest[b].kind == Tok::Identifier) m.params.push_back(rest[b].text);
                else if (!rest[b].is(","))
                    break;
                ++b;
            }
            if (!ok) {
                diag_.error(rest[1].loc, "bad parameter list of macro '" + rest[0].text + "'");
                return;
            }
        }
        m.body.assign(rest.begin() + long(b), rest.end());
        macros_[rest[0].text] = std::move(m);
    }

    void include(const std::vector<Token>& rest, const SourceLoc& loc, int depth) {
        std::string target;
        bool quoted = false;
        if (!rest.empty() && rest[0].kind == Tok::String) {
            target = rest[0].text;
            quoted = true;
        } else if (!rest.empty() && rest[0].is("<")) {
            for (size_t k = 1; k < rest.size() && !rest[k].is(">"); ++k) target += rest[k].text;
        }
        if (target.empty()) {
            diag_.error(loc, "#include needs \"file\" or <file>");
            return;
        }
        if (depth >= kMaxIncludeDepth) {
            diag_.error(loc, "#include nested more than " + std::to_string(kMaxIncludeDepth) +
                                 " deep (does \"" + target + "\" include itself?)");
            return;
        }
        std::vector<std::string> dirs;
        if (quoted) dirs.push_back(dirs_.back().empty() ? "." : dirs_.back());
        dirs.insert(dirs.end(), options_.includePath.begin(), options_.includePath.end());
        // <file> too, last, in the including file's folder: shader collections write
        // <rmannotes.sl> for the header beside them (Aqsis's and PRMan's compilers find it).
        if (!quoted) dirs.push_back(dirs_.back().empty() ? "." : dirs_.back());
        std::error_code ec;
        for (const std::string& d : dirs) {
            fs::path p = fs::path(target).is_absolute() ? fs::path(target) : fs::path(d) / target;
            if (fs::is_regular_file(p, ec)) {
                std::ifstream in(p, std::ios::binary);
                std::stringstream ss;
                ss << in.rdbuf();
                file(ss.str(), p.lexically_normal().string(), depth + 1);
                return;
            }
        }
        diag_.error(loc, "#include: cannot find \"" + target + "\"");
    }

    // #if expressions: C integer arithmetic (in doubles) over numbers, defined(), macros.
    double evaluate(const std::vector<Token>& raw, const SourceLoc& loc) {
        std::vector<Token> toks;
        for (size_t k = 0; k < raw.size(); ++k) {
            if (raw[k].isIdent("defined")) {
                bool paren = k + 1 < raw.size() && raw[k + 1].is("(");
                size_t nameAt = k + (paren ? 2 : 1);
                Token v;
                v.kind = Tok::Number;
                v.loc = raw[k].loc;
                if (nameAt < raw.size() && raw[nameAt].kind == Tok::Identifier)
                    v.number = macros_.count(raw[nameAt].text) ? 1 : 0;
                else
                    diag_.error(raw[k].loc, "defined() needs a macro name");
                k = nameAt + (paren ? 1 : 0);
                toks.push_back(v);
                continue;
            }
            toks.push_back(raw[k]);
        }
        // Expand macros (object-like only: enough for conditions) until none are left.
        for (int round = 0; round < 64; ++round) {
            bool any = false;
            std::vector<Token> expanded;
            for (const Token& t : toks) {
                auto it = t.kind == Tok::Identifier ? macros_.find(t.text) : macros_.end();
                if (it != macros_.end() && !it->second.function) {
                    expanded.insert(expanded.end(), it->second.body.begin(),
                                    it->second.body.end());
                    any = true;
                } else {
                    expanded.push_back(t);
                }
            }
            toks = std::move(expanded);
            if (!any) break;
        }
        size_t p = 0;
        bool bad = false;
        double v = condExpr(toks, p, bad);
        if (bad || p != toks.size()) {
            diag_.error(loc, "bad #if expression");
            return 0;
        }
        return v;
    }

    double condExpr(const std::vector<Token>& t, size_t& p, bool& bad) {
        double c = binary(t, p, bad, 0);
        if (p < t.size() && t[p].is("?")) {
            ++p;
            double a = condExpr(t, p, bad);
            if (p < t.size() && t[p].is(":")) ++p;
            else bad = true;
            double b = condExpr(t, p, bad);
            return c != 0 ? a : b;
        }
        return c;
    }

    static int precedence(const Token& t) {
        static const std::map<std::string, int> prec = {
            {"||", 1}, {"&&", 2}, {"|", 3}, {"&", 4}, {"==", 5}, {"!=", 5}, {"<", 6},
            {"<=", 6}, {">", 6}, {">=", 6}, {"+", 7}, {"-", 7}, {"*", 8}, {"/", 8}, {"%", 8}};
        if (t.kind != Tok::Punct) return -1;
        auto it = prec.find(t.text);
        return it == prec.end() ? -1 : it->second;
    }

    // #if numbers beyond what a long holds are clamped (C would overflow).
    static long toLong(double v) {
        if (!(v == v)) return 0;
        return long(std::clamp(v, -4.0e18, 4.0e18));
    }

    double binary(const std::vector<Token>& t, size_t& p, bool& bad, int minPrec) {
        double lhs = unary(t, p, bad);
        while (p < t.size()) {
            int pr = precedence(t[p]);
            if (pr < 0 || pr <= minPrec - 1 || pr < minPrec) break;
            std::string op = t[p++].text;
            double rhs = binary(t, p, bad, pr + 1);
            long a = toLong(lhs), b = toLong(rhs);
            if (op == "||") lhs = (lhs != 0 || rhs != 0);
            else if (op == "&&") lhs = (lhs != 0 && rhs != 0);
            else if (op == "|") lhs = double(a | b);
            else if (op == "&") lhs = double(a & b);
            else if (op == "==") lhs = lhs == rhs;
            else if (op == "!=") lhs = lhs != rhs;
            else if (op == "<") lhs = lhs < rhs;
            else if (op == "<=") lhs = lhs <= rhs;
            else if (op == ">") lhs = lhs > rhs;
            else if (op == ">=") lhs = lhs >= rhs;
            else if (op == "+") lhs = lhs + rhs;
            else if (op == "-") lhs = lhs - rhs;
            else if (op == "*") lhs = lhs * rhs;
            else if (op == "/") lhs = rhs != 0 ? lhs / rhs : (bad = true, 0);
            else if (op == "%") lhs = b != 0 ? double(a % b) : (bad = true, 0);
        }
        return lhs;
    }

    double unary(const std::vector<Token>& t, size_t& p, bool& bad) {
        if (p >= t.size()) {
            bad = true;
            return 0;
        }
        const Token& k = t[p];
        if (k.is("!")) return ++p, unary(t, p, bad) == 0;
        if (k.is("-")) return ++p, -unary(t, p, bad);
        if (k.is("+")) return ++p, unary(t, p, bad);
        if (k.is("(")) {
            ++p;
            double v = condExpr(t, p, bad);
            if (p < t.size() && t[p].is(")")) ++p;
            else bad = true;
            return v;
        }
        ++p;
        if (k.kind == Tok::Number) return k.number;
        if (k.kind == Tok::Identifier) return 0;  // an undefined name is 0, as in C
        bad = true;
        return 0;
    }

    const SlCompileOptions& options_;
    Diagnostics& diag_;
    std::map<std::string, Macro> macros_;
    std::vector<Conditional> conds_;
    std::vector<std::string> dirs_;
    std::vector<Token> out_;
    size_t expansions_ = 0;
    SourceLoc endLoc_;
};

}  // namespace

std::vector<Token> preprocess(const std::string& text, const std::string& name,
                              const SlCompileOptions& options, Diagnostics& diag) {
    Preprocessor pp(options, diag);
    pp.file(text, name, 0);
    return pp.take();
}

}  // namespace reyes::sl
