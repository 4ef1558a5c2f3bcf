#include "shading/sl_parser.h"

#include <cmath>

namespace reyes::sl {

namespace {

bool isTypeName(const std::string& s) {
    return s == "float" || s == "color" || s == "point" || s == "vector" || s == "normal" ||
           s == "matrix" || s == "string" || s == "void";
}

bool isShaderType(const std::string& s) {
    return s == "surface" || s == "displacement" || s == "light" || s == "volume" ||
           s == "imager" || s == "transformation";
}

bool isReserved(const std::string& s) {
    static const char* const words[] = {
        "break", "continue", "else", "extern", "for", "gather", "if", "illuminance", "illuminate",
        "output", "return", "solar", "uniform", "varying", "while", "float", "color",
        "point", "vector", "normal", "matrix", "string", "void", "surface", "displacement",
        "light", "volume", "imager"};
    for (const char* w : words)
        if (s == w) return true;
    return false;
}

// Thrown to abandon a construct after an error; caught where parsing can resume.
struct SyntaxError {};

class Parser {
  public:
    Parser(const std::vector<Token>& toks, Diagnostics& diag)
        : t_(toks), diag_(diag), errorsAtStart_(diag.errorCount()) {}

    NodePtr program() {
        auto prog = std::make_unique<Node>(NodeKind::Program, peek().loc);
        while (peek().kind != Tok::End) {
            size_t before = p_;
            try {
                prog->add(definition());
            } catch (SyntaxError&) {
                skipDefinition();
            }
            if (p_ == before) ++p_;  // never stall
            if (tooManyErrors()) break;
        }
        return prog;
    }

  private:
    const Token& peek(size_t ahead = 0) const {
        size_t i = std::min(p_ + ahead, t_.size() - 1);
        return t_[i];
    }
    const Token& take() {
        const Token& t = t_[std::min(p_, t_.size() - 1)];
        if (p_ < t_.size() - 1) ++p_;
        return t;
    }
    bool accept(const char* punct) {
        if (peek().is(punct)) {
            take();
            return true;
        }
        return false;
    }
    static std::string describe(const Token& t) {
        switch (t.kind) {
            case Tok::End: return "the end of the file";
            case Tok::Identifier: return "'" + t.text + "'";
            case Tok::Number: return "the number " + t.text;
            case Tok::String: return "a string";
            case Tok::Punct: return "'" + t.text + "'";
            case Tok::Hash: return "'#'";
        }
        return "?";
    }
    [[noreturn]] void fail(const std::string& expected) {
        diag_.error(peek().loc, "expected " + expected + ", found " + describe(peek()));
        throw SyntaxError{};
    }
    void expect(const char* punct, const char* what = nullptr) {
        if (!accept(punct)) fail(what ? what : (std::string("'") + punct + "'").c_str());
    }
    // The shader types are words only where a definition starts: inside one they may name
    // variables (`color light = ...`, which PRMan's compiler takes).
    std::string identifier(const char* what) {
        if (peek().kind != Tok::Identifier ||
            (isReserved(peek().text) && !isShaderType(peek().text)))
            fail(what);
        return take().text;
    }

    // Skips to the end of a definition: past its closing brace at depth 0.
    void skipDefinition() {
        int depth = 0;
        while (peek().kind != Tok::End) {
            const Token& t = take();
            if (t.is("{")) ++depth;
            if (t.is("}") && --depth <= 0) return;
        }
    }
    // Skips the rest of a broken statement: to a ';' (taken) or a '}' (left) at depth 0.
    void skipStatement() {
        int depth = 0;
        while (peek().kind != Tok::End) {
            if (peek().is("}") && depth == 0) return;
            const Token& t = take();
            if (t.is("{") || t.is("(")) ++depth;
            if ((t.is("}") || t.is(")")) && depth > 0) --depth;
            if (t.is(";") && depth == 0) return;
            if (t.is("}") && depth == 0) return;
        }
    }

    bool startsType(size_t ahead = 0) const {
        const Token& t = peek(ahead);
        return t.kind == Tok::Identifier &&
               (isTypeName(t.text) || t.text == "uniform" || t.text == "varying" ||
                t.text == "output" || t.text == "extern");
    }

    TypeSpec typeSpec() {
        TypeSpec ts;
        for (;;) {
            if (peek().isIdent("output")) {
                take();
                ts.output = true;
            } else if (peek().isIdent("extern")) {
                take();
                ts.isExtern = true;
            } else if (peek().isIdent("uniform")) {
                take();
                ts.detail = Detail::Uniform;
            } else if (peek().isIdent("varying")) {
                take();
                ts.detail = Detail::Varying;
            } else {
                break;
            }
        }
        if (peek().kind != Tok::Identifier || !isTypeName(peek().text))
            fail("a type (float, color, point, vector, normal, matrix, string)");
        ts.base = take().text;
        return ts;
    }

    NodePtr definition() {
        SourceLoc loc = peek().loc;
        if (peek().kind == Tok::Identifier && isShaderType(peek().text) &&
            peek(1).kind == Tok::Identifier && peek(2).is("(")) {
            auto shader = std::make_unique<Node>(NodeKind::Shader, loc);
            shader->text = take().text;
            shader->name = identifier("a shader name");
            expect("(");
            shader->add(formals(true));
            expect(")");
            shader->add(block());
            return shader;
        }
        if (startsType()) {
            TypeSpec ret = typeSpec();
            return function(ret, loc);
        }
        // A function without a return type is a void function (old RSL).
        if (peek().kind == Tok::Identifier && peek(1).is("(")) {
            TypeSpec ret;
            ret.base = "void";
            return function(ret, loc);
        }
        fail("a shader or function definition");
    }

    NodePtr function(const TypeSpec& ret, const SourceLoc& loc) {
        auto fn = std::make_unique<Node>(NodeKind::Function, loc);
        fn->type = ret;
        fn->name = identifier("a function name");
        expect("(");
        fn->add(formals(false));
        expect(")");
        fn->add(block());
        return fn;
    }

    // Shader parameters ("float Ka = 1, Kd = .5; output varying color c = 0") or function
    // parameters ("float x; output float y" or "float x, float y").
    NodePtr formals(bool shader) {
        auto params = std::make_unique<Node>(NodeKind::Params, peek().loc);
        while (!peek().is(")") && peek().kind != Tok::End) {
            // An empty declaration (";;", what a macro that ends in ';' leaves): nothing.
            if (accept(";")) continue;
            TypeSpec ts = typeSpec();
            for (;;) {
                params->add(declarator(ts, shader));
                if (!accept(",")) break;
                if (startsType()) {  // "float x, float y": a new group
                    ts = typeSpec();
                }
            }
            if (!accept(";") && !peek().is(")")) fail("';', ',' or ')' after a parameter");
        }
        return params;
    }

    NodePtr declarator(const TypeSpec& ts, bool initialisers) {
        auto decl = std::make_unique<Node>(NodeKind::VarDecl, peek().loc);
        decl->type = ts;
        decl->name = identifier("a variable name");
        if (accept("[")) {
            if (peek().kind == Tok::Number) {
                double n = take().number;
                if (n < 1 || n != std::floor(n)) {
                    diag_.error(decl->loc, "array size of '" + decl->name +
                                               "' must be a positive integer");
                }
                decl->type.arraySize = int(std::max(1.0, n));
            } else {
                decl->type.arraySize = 0;
            }
            expect("]");
        }
        if (accept("=")) {
            if (!initialisers) {
                // Function parameters take no defaults in RSL.
                diag_.error(decl->loc, "parameter '" + decl->name + "' of a function takes no default");
            }
            decl->add(peek().is("{") ? arrayInit() : expression());
        }
        return decl;
    }

    NodePtr arrayInit() {
        auto init = std::make_unique<Node>(NodeKind::Tuple, peek().loc);
        init->text = "{}";
        expect("{");
        if (!peek().is("}")) {
            do {
                init->add(expression());
            } while (accept(","));
        }
        expect("}");
        return init;
    }

    NodePtr block() {
        auto b = std::make_unique<Node>(NodeKind::Block, peek().loc);
        expect("{");
        while (!peek().is("}") && peek().kind != Tok::End) {
            size_t before = p_;
            try {
                b->add(statement());
            } catch (SyntaxError&) {
                skipStatement();
            }
            if (p_ == before) take();
            if (tooManyErrors()) throw SyntaxError{};
        }
        expect("}", "'}' to close the block");
        return b;
    }

    NodePtr statement() {
        const Token& t = peek();
        SourceLoc loc = t.loc;
        if (t.is("{")) return block();
        if (t.is(";")) {
            take();
            return std::make_unique<Node>(NodeKind::Empty, loc);
        }
        if (t.isIdent("if")) {
            take();
            auto n = std::make_unique<Node>(NodeKind::If, loc);
            expect("(");
            n->add(expression());
            expect(")");
            n->add(statement());
            if (peek().isIdent("else")) {
                take();
                n->add(statement());
            }
            return n;
        }
        if (t.isIdent("while")) {
            take();
            auto n = std::make_unique<Node>(NodeKind::While, loc);
            expect("(");
            n->add(expression());
            expect(")");
            n->add(statement());
            return n;
        }
        if (t.isIdent("for")) {
            take();
            auto n = std::make_unique<Node>(NodeKind::For, loc);
            expect("(");
            if (peek().is(";")) {
                n->add(std::make_unique<Node>(NodeKind::Empty, peek().loc));
                take();
            } else if (startsType()) {
                n->add(declaration(typeSpec(), loc));  // takes the ';'
            } else {
                auto init = std::make_unique<Node>(NodeKind::ExprStmt, peek().loc);
                init->add(expression());
                n->add(std::move(init));
                expect(";");
            }
            if (peek().is(";")) n->add(std::make_unique<Node>(NodeKind::Empty, peek().loc));
            else n->add(expression());
            expect(";");
            if (peek().is(")")) {
                n->add(std::make_unique<Node>(NodeKind::Empty, peek().loc));
            } else {
                auto step = std::make_unique<Node>(NodeKind::ExprStmt, peek().loc);
                step->add(expression());
                n->add(std::move(step));
            }
            expect(")");
            n->add(statement());
            return n;
        }
        if (t.isIdent("break") || t.isIdent("continue")) {
            auto n = std::make_unique<Node>(t.text == "break" ? NodeKind::Break : NodeKind::Continue,
                                            loc);
            take();
            n->number = 1;
            if (peek().kind == Tok::Number) {
                double levels = take().number;
                if (levels < 1 || levels != std::floor(levels))
                    diag_.error(loc, n->kind == NodeKind::Break
                                         ? "break needs a positive whole number of levels"
                                         : "continue needs a positive whole number of levels");
                n->number = std::max(1.0, std::floor(levels));
            }
            expect(";");
            return n;
        }
        if (t.isIdent("return")) {
            take();
            auto n = std::make_unique<Node>(NodeKind::Return, loc);
            if (!peek().is(";")) n->add(expression());
            expect(";");
            return n;
        }
        if (t.isIdent("illuminance") || t.isIdent("illuminate") || t.isIdent("solar") ||
            t.isIdent("gather")) {
            NodeKind k = t.text == "illuminance"  ? NodeKind::Illuminance
                         : t.text == "illuminate" ? NodeKind::Illuminate
                         : t.text == "gather"     ? NodeKind::Gather
                                                  : NodeKind::Solar;
            take();
            auto n = std::make_unique<Node>(k, loc);
            expect("(");
            if (!peek().is(")")) {
                do {
                    n->add(expression());
                } while (accept(","));
            }
            expect(")");
            n->add(statement());
            if (k == NodeKind::Gather && peek().isIdent("else")) {
                take();
                n->add(statement());
                n->text = "else";
            }
            return n;
        }
        if (startsType()) {
            TypeSpec ts = typeSpec();
            // A nested function definition: type name ( ...
            if (peek().kind == Tok::Identifier && peek(1).is("(")) return function(ts, loc);
            return declaration(ts, loc);
        }
        if (t.isIdent("else")) fail("a statement ('else' without 'if')");
        auto n = std::make_unique<Node>(NodeKind::ExprStmt, loc);
        n->add(expression());
        expect(";", "';' after the expression");
        return n;
    }

    NodePtr declaration(const TypeSpec& ts, const SourceLoc& loc) {
        auto d = std::make_unique<Node>(NodeKind::DeclStmt, loc);
        if (ts.output) diag_.error(loc, "'output' is only for shader and function parameters");
        do {
            d->add(declarator(ts, true));
        } while (accept(","));
        expect(";", "';' after the declaration");
        return d;
    }

    // Expressions, lowest precedence first.
    NodePtr expression() { return assignment(); }

    NodePtr assignment() {
        NodePtr lhs = ternary();
        const Token& t = peek();
        if (t.is("=") || t.is("+=") || t.is("-=") || t.is("*=") || t.is("/=")) {
            SourceLoc loc = t.loc;
            std::string op = take().text;
            if (lhs->kind != NodeKind::Ident && lhs->kind != NodeKind::Index) {
                diag_.error(loc, "the left of '" + op + "' must be a variable or an array element");
            }
            auto n = std::make_unique<Node>(NodeKind::Assign, loc);
            n->op = op;
            n->add(std::move(lhs));
            n->add(assignment());
            return n;
        }
        return lhs;
    }

    NodePtr ternary() {
        NodePtr c = binary(0);
        if (peek().is("?")) {
            SourceLoc loc = take().loc;
            auto n = std::make_unique<Node>(NodeKind::Ternary, loc);
            n->add(std::move(c));
            n->add(assignment());
            expect(":", "':' of the '?' expression");
            n->add(assignment());
            return n;
        }
        return c;
    }

    static int precedence(const Token& t) {
        if (t.kind != Tok::Punct) return -1;
        const std::string& s = t.text;
        if (s == "||") return 1;
        if (s == "&&") return 2;
        if (s == "==" || s == "!=") return 3;
        if (s == "<" || s == "<=" || s == ">" || s == ">=") return 4;
        if (s == "+" || s == "-") return 5;
        if (s == "^") return 6;
        if (s == "*" || s == "/") return 7;
        if (s == ".") return 8;
        return -1;
    }

    NodePtr binary(int minPrec) {
        NodePtr lhs = unary();
        for (;;) {
            int pr = precedence(peek());
            if (pr < 0 || pr < minPrec) return lhs;
            SourceLoc loc = peek().loc;
            std::string op = take().text;
            NodePtr rhs = binary(pr + 1);
            auto n = std::make_unique<Node>(NodeKind::Binary, loc);
            n->op = op;
            n->add(std::move(lhs));
            n->add(std::move(rhs));
            lhs = std::move(n);
        }
    }

    NodePtr unary() {
        const Token& t = peek();
        if (t.is("-") || t.is("!") || t.is("+")) {
            SourceLoc loc = t.loc;
            std::string op = take().text;
            auto n = std::make_unique<Node>(NodeKind::Unary, loc);
            n->op = op;
            n->add(unary());
            return n;
        }
        // Type casts: float x, color "hsv" (h, s, v), point "world" (0, 0, 0).
        if (t.kind == Tok::Identifier && isTypeName(t.text) && t.text != "void" &&
            t.text != "string") {
            SourceLoc loc = t.loc;
            auto n = std::make_unique<Node>(NodeKind::Cast, loc);
            n->type.base = take().text;
            if (peek().kind == Tok::String) n->text = take().text;
            n->add(unary());
            return n;
        }
        return postfix();
    }

    NodePtr postfix() {
        NodePtr e = primary();
        while (peek().is("[")) {
            SourceLoc loc = take().loc;
            auto n = std::make_unique<Node>(NodeKind::Index, loc);
            n->add(std::move(e));
            n->add(expression());
            expect("]");
            e = std::move(n);
        }
        return e;
    }

    NodePtr primary() {
        const Token& t = peek();
        SourceLoc loc = t.loc;
        if (t.kind == Tok::Number) {
            auto n = std::make_unique<Node>(NodeKind::Number, loc);
            n->number = take().number;
            return n;
        }
        if (t.kind == Tok::String) {
            auto n = std::make_unique<Node>(NodeKind::String, loc);
            n->text = take().text;
            return n;
        }
        // surface("name", v) and displacement(...) are message-passing calls, not definitions.
        const bool shaderWord = t.kind == Tok::Identifier && isShaderType(t.text);
        if (t.kind == Tok::Identifier && (!isReserved(t.text) || shaderWord)) {
            std::string name = take().text;
            if (accept("(")) {
                auto n = std::make_unique<Node>(NodeKind::Call, loc);
                n->name = name;
                if (!peek().is(")")) {
                    do {
                        n->add(expression());
                    } while (accept(","));
                }
                expect(")", "')' to close the call");
                return n;
            }
            auto n = std::make_unique<Node>(NodeKind::Ident, loc);
            n->name = name;
            return n;
        }
        if (t.is("(")) {
            take();
            NodePtr first = expression();
            if (accept(")")) return first;
            // A tuple: (x, y, z) or the 16 numbers of a matrix.
            auto n = std::make_unique<Node>(NodeKind::Tuple, loc);
            n->add(std::move(first));
            while (accept(",")) n->add(expression());
            expect(")", "')' to close the tuple");
            if (n->kids.size() != 3 && n->kids.size() != 16)
                diag_.error(loc, "a tuple has 3 components (or 16 for a matrix), not " +
                                     std::to_string(n->kids.size()));
            return n;
        }
        fail("an expression");
    }

    const std::vector<Token>& t_;
    size_t p_ = 0;
    Diagnostics& diag_;
    int errorsAtStart_;
    /// After this many errors in one file the rest would only repeat them: parsing stops.
    static constexpr int kMaxErrors = 200;
    bool tooManyErrors() const { return diag_.errorCount() - errorsAtStart_ >= kMaxErrors; }
};

}  // namespace

NodePtr parse(const std::vector<Token>& tokens, Diagnostics& diag) {
    Parser p(tokens, diag);
    return p.program();
}

}  // namespace reyes::sl
