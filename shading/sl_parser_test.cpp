// The shading-language front end: lexer, preprocessor and parser, on the standard library,
// precedence, the preprocessor's directives, and a corpus of broken shaders with their messages.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <random>

#include "shading/compiler.h"
#include "shading/sl_parser.h"
#include "shading/sl_preprocessor.h"

using namespace reyes;
using namespace reyes::sl;
namespace fs = std::filesystem;

namespace {

NodePtr parseText(const std::string& text, Diagnostics& diag, SlCompileOptions options = {}) {
    return parse(preprocess(text, "t.sl", options, diag), diag);
}

// An expression tree in prefix form: (+ a (* b c)).
std::string sexpr(const Node& n) {
    switch (n.kind) {
        case NodeKind::Number: {
            std::ostringstream s;
            s << n.number;
            return s.str();
        }
        case NodeKind::String: return "\"" + n.text + "\"";
        case NodeKind::Ident: return n.name;
        default: break;
    }
    std::string head;
    switch (n.kind) {
        case NodeKind::Unary:
        case NodeKind::Binary:
        case NodeKind::Assign: head = n.op; break;
        case NodeKind::Call: head = "call " + n.name; break;
        case NodeKind::Cast: head = "cast " + n.type.base + (n.text.empty() ? "" : " " + n.text); break;
        case NodeKind::Ternary: head = "?"; break;
        case NodeKind::Tuple: head = "tuple"; break;
        case NodeKind::Index: head = "[]"; break;
        default: head = nodeKindName(n.kind); break;
    }
    std::string s = "(" + head;
    for (const auto& k : n.kids) s += " " + sexpr(*k);
    return s + ")";
}

// The expression of "surface s() { EXPR; }".
std::string exprOf(const std::string& expr) {
    Diagnostics diag{Collect{}};
    NodePtr p = parseText("surface s() { " + expr + "; }", diag);
    INFO(diag.text());
    REQUIRE(diag.errorCount() == 0);
    const Node& body = *p->kids.at(0)->kids.at(1);
    return sexpr(*body.kids.at(0)->kids.at(0));
}

// The first error line for `source`.
std::string firstError(const std::string& source) {
    Diagnostics diag{Collect{}};
    parseText(source, diag);
    return diag.lines().empty() ? std::string() : diag.lines().front();
}

}  // namespace

TEST_CASE("the standard shader library parses", "[shading][sl]") {
    fs::path dir = fs::path(REYES_SOURCE_DIR) / "shading" / "shaders";
    int count = 0;
    for (const auto& entry : fs::directory_iterator(dir)) {
        if (entry.path().extension() != ".sl") continue;
        Diagnostics diag{Collect{}};
        std::string tree;
        bool ok = checkShaderFile(entry.path().string(), {}, diag, &tree);
        INFO(entry.path().string() << "\n" << diag.text());
        CHECK(ok);
        CHECK(tree.find("shader ") != std::string::npos);
        ++count;
    }
    CHECK(count >= 14);
}

TEST_CASE("expressions follow RSL precedence", "[shading][sl]") {
    CHECK(exprOf("x = a + b * c") == "(= x (+ a (* b c)))");
    // '.' (dot product) binds tighter than '*', '^' (cross product) sits between '*' and '+'.
    CHECK(exprOf("x = a * b . c") == "(= x (* a (. b c)))");
    CHECK(exprOf("x = a + b ^ c * d") == "(= x (+ a (^ b (* c d))))");
    CHECK(exprOf("x = -N . L") == "(= x (. (- N) L))");
    CHECK(exprOf("x = a - b - c") == "(= x (- (- a b) c))");
    CHECK(exprOf("a = b = c") == "(= a (= b c))");
    CHECK(exprOf("x += a < b && c != d || !e") ==
          "(+= x (|| (&& (< a b) (!= c d)) (! e)))");
    CHECK(exprOf("x = c ? a : b + 1") == "(= x (? c a (+ b 1)))");
    CHECK(exprOf("Ci = color \"hsv\" (0.5, 1, 1)") ==
          "(= Ci (cast color hsv (tuple 0.5 1 1)))");
    CHECK(exprOf("P = point \"world\" (0, 0, 0) + vector N") ==
          "(= P (+ (cast point world (tuple 0 0 0)) (cast vector N)))");
    CHECK(exprOf("x = float texture(\"map.tx\"[1], s, t)") ==
          "(= x (cast float (call texture ([] \"map.tx\" 1) s t)))");
    CHECK(exprOf("a[i + 1] = mix(a[i], 2, .25)") ==
          "(= ([] a (+ i 1)) (call mix ([] a i) 2 0.25))");
    CHECK(exprOf("x = (a + b) * c") == "(= x (* (+ a b) c))");
}

TEST_CASE("statements, parameters and nested functions", "[shading][sl]") {
    Diagnostics diag{Collect{}};
    NodePtr p = parseText(R"(
        float helper(float x; output float y) { y = x * 2; return y + 1; }
        surface test(float Ka = 1, Kd = .5; output varying color aov = 0;
                     uniform string map = ""; float weights[3] = {1, 2, 3}) {
            varying float i, sum = 0;
            for (i = 0; i < 10; i += 1) {
                if (i > 5) break;
                else if (i == 2) continue;
                while (sum < 100) { sum += i; if (sum > 50) break 2; }
            }
            for (uniform float k = 0; k < 3; k += 1) sum += weights[k];
            color C = 0;
            illuminance ("specular", P, N, PI / 2) { C += Cl * (normalize(L) . N); }
            illuminance (P) C += Cl;
            float nested(float a) { extern float sum; return a + sum; }
            Ci = C * nested(Kd);
            ;
        }
        light l(point from = point "shader" (0, 0, 0)) {
            illuminate (from) Cl = 1;
            solar () Cl = 1;
            solar (vector (0, 0, 1), 0) Cl = 1;
        })",
                          diag);
    INFO(diag.text());
    REQUIRE(diag.errorCount() == 0);
    REQUIRE(p->kids.size() == 3);
    const Node& fn = *p->kids[0];
    CHECK(fn.kind == NodeKind::Function);
    CHECK(fn.type.base == "float");
    REQUIRE(fn.kids[0]->kids.size() == 2);
    CHECK(fn.kids[0]->kids[1]->type.output);
    const Node& shader = *p->kids[1];
    CHECK(shader.text == "surface");
    const Node& params = *shader.kids[0];
    REQUIRE(params.kids.size() == 5);
    CHECK(params.kids[1]->name == "Kd");
    CHECK(params.kids[1]->type.base == "float");
    CHECK(params.kids[2]->type.str() == "output varying color");
    CHECK(params.kids[4]->type.arraySize == 3);
    std::string tree = dump(*p);
    CHECK(tree.find("break 2") != std::string::npos);
    CHECK(tree.find("illuminance") != std::string::npos);
    CHECK(tree.find("function float nested") != std::string::npos);
    CHECK(tree.find("var extern float sum") != std::string::npos);
}

TEST_CASE("the preprocessor: macros, conditionals, includes", "[shading][sl][preprocessor]") {
    fs::path dir = fs::temp_directory_path() / ("reyes_sl_" + std::to_string(::getpid()));
    fs::create_directories(dir / "lib");
    std::ofstream(dir / "lib" / "patterns.h")
        << "#ifndef PATTERNS_H\n#define PATTERNS_H\n"
           "#define repeat(x, freq) (mod((x) * (freq), 1.0))\n"
           "#define pulse(a, b, fuzz, x) (smoothstep((a)-(fuzz),(a),(x)) - "
           "smoothstep((b)-(fuzz),(b),(x)))\n#endif\n";
    std::ofstream(dir / "main.sl")
        << "#include \"patterns.h\"\n#include <patterns.h>\n"
           "#define SCALE 2\n#define TWICE(v) ((v) * SCALE)\n"
           "#if defined(SCALE) && SCALE > 1\n#define BIG 1\n#elif 1\n#error not here\n#else\n"
           "#error nor here\n#endif\n"
           "surface s() {\n  float ss = repeat(s, TWICE(3));\n"
           "#ifdef BIG\n  Ci = pulse(.2, .8, .05, ss);\n#else\n  Ci = 0;\n#endif\n"
           "#undef SCALE\n#ifdef SCALE\n  broken here\n#endif\n}\n";
    SlCompileOptions options;
    options.includePath.push_back((dir / "lib").string());
    Diagnostics diag{Collect{}};
    std::string tree;
    bool ok = checkShaderFile((dir / "main.sl").string(), options, diag, &tree);
    INFO(diag.text() << tree);
    CHECK(ok);
    CHECK(tree.find("call mod") != std::string::npos);
    CHECK(tree.find("call smoothstep") != std::string::npos);
    CHECK(tree.find("number 2") != std::string::npos);  // SCALE expanded inside TWICE

    // Errors: a self-including file, a missing include, #if without #endif; a macro that
    // expands to itself stays as it is.
    std::ofstream(dir / "self.sl") << "#include \"self.sl\"\n";
    Diagnostics d2{Collect{}};
    checkShaderSource("#define loop loop + 1\nsurface s() { float x = loop; }\n#include \"self.sl\"\n"
                      "#include \"missing.h\"\n#if 1\n",
                      (dir / "x.sl").string(), {}, d2);
    std::string text = d2.text();
    CHECK(text.find("nested more than 64 deep") != std::string::npos);
    CHECK(text.find("cannot find \"missing.h\"") != std::string::npos);
    CHECK(text.find("#if without #endif") != std::string::npos);
    CHECK(text.find("x.sl:1:") == std::string::npos);  // 'loop' is not re-expanded forever
    fs::remove_all(dir);
}

TEST_CASE("broken shaders get exact messages", "[shading][sl][errors]") {
    CHECK(firstError("surface s() { float x = ; }") ==
          "t.sl:1:25: error: expected an expression, found ';'");
    CHECK(firstError("surface s() { x = 1 }") ==
          "t.sl:1:21: error: expected ';' after the expression, found '}'");
    CHECK(firstError("surface s() { if x > 1 Ci = 0; }") ==
          "t.sl:1:18: error: expected '(', found 'x'");
    CHECK(firstError("surface s( { }") ==
          "t.sl:1:12: error: expected a type (float, color, point, vector, normal, matrix, "
          "string), found '{'");
    CHECK(firstError("surface s() { Ci = (1, 2); }") ==
          "t.sl:1:20: error: a tuple has 3 components (or 16 for a matrix), not 2");
    CHECK(firstError("surface s() { 1 = x; }") ==
          "t.sl:1:17: error: the left of '=' must be a variable or an array element");
    CHECK(firstError("surface s() { string a = \"open; }") ==
          "t.sl:1:26: error: unterminated string");
    CHECK(firstError("surface s() { /* never closed") == "t.sl:1:15: error: unterminated comment");
    CHECK(firstError("surface s() { x = 1 @ 2; }") == "t.sl:1:21: error: unexpected character '@'");
    CHECK(firstError("surface s() { break 0; }") ==
          "t.sl:1:15: error: break needs a positive whole number of levels");
    CHECK(firstError("surface s() { float a[0]; }") ==
          "t.sl:1:21: error: array size of 'a' must be a positive integer");
    CHECK(firstError("surface s() { else x = 1; }") ==
          "t.sl:1:15: error: expected a statement ('else' without 'if'), found 'else'");
    CHECK(firstError("#bogus\n") == "t.sl:1:2: error: unknown preprocessor directive '#bogus'");
    CHECK(firstError("#define f(a, b) a\nsurface s() { x = f(1); }") ==
          "t.sl:2:19: error: macro 'f' takes 2 arguments, given 1");
    CHECK(firstError("surface s() {") ==
          "t.sl:1:14: error: expected '}' to close the block, found the end of the file");
    // Errors are recovered from: both broken statements are reported.
    Diagnostics diag{Collect{}};
    parseText("surface s() { x = ; y = 1; z = ) ; }\nsurface t() { }", diag);
    CHECK(diag.errorCount() == 2);
}

TEST_CASE("random token soup never crashes or hangs the front end", "[shading][sl][fuzz]") {
    const char* pieces[] = {"surface", "s", "(", ")", "{", "}", ";", "float", "x", "=",
                            "1",       "+", "*", ".", "^", "if", "else", "for", "while",
                            "illuminance", "\"str\"", "[", "]", ",", "?", ":", "#define",
                            "#if", "#endif", "\n", "color", "\"rgb\"", "output", "return",
                            "break", "/*", "*/", "//", "#include \"nothing\"", "-", "!"};
    std::mt19937 rng(1234);
    for (int round = 0; round < 2000; ++round) {
        std::string src;
        int n = int(rng() % 60);
        for (int k = 0; k < n; ++k) src += std::string(pieces[rng() % std::size(pieces)]) + " ";
        Diagnostics diag{Collect{}};
        std::string tree;
        checkShaderSource(src, "soup.sl", {}, diag, &tree);
        CHECK(diag.errorCount() <= 200);  // the parser stops after 200 errors
    }
}
