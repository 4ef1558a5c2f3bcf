// The shading-language syntax tree. One node type: a kind, a location, what the kind needs
// (name, operator, number, string, type) and ordered children. Private to shading.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "shading/compiler.h"

namespace reyes::sl {

enum class Detail : uint8_t { Default, Uniform, Varying };

/// A declared type: "uniform color", "float[4]", "output varying point".
struct TypeSpec {
    Detail detail = Detail::Default;
    std::string base;      ///< float color point vector normal matrix string void
    int arraySize = -1;    ///< -1 not an array; 0 an unsized array (function parameters)
    bool output = false;   ///< output parameter
    bool isExtern = false; ///< extern (a nested function's access to an outer variable)
    std::string str() const;
};

enum class NodeKind : uint8_t {
    Program,     // kids: Shader / Function definitions
    Shader,      // name, text = shader type; kids: Params, Block
    Function,    // name, type = return type; kids: Params, Block
    Params,      // kids: VarDecl
    VarDecl,     // name, type; kids: [initialiser]
    DeclStmt,    // kids: VarDecl (one declaration statement)
    Block,       // kids: statements
    ExprStmt,    // kids: expression
    If,          // kids: condition, then, [else]
    While,       // kids: condition, body
    For,         // kids: init (ExprStmt/DeclStmt/Empty), condition (or Empty), step (or Empty), body
    Break,       // number = levels
    Continue,    // number = levels
    Return,      // kids: [value]
    Illuminance, // kids: args..., body (last)
    Illuminate,  // kids: args..., body (last)
    Solar,       // kids: args..., body (last)
    Gather,      // kids: args..., body, [else body]; text = "else" when it has one
    Empty,       // an empty statement or a missing for-clause
    // Expressions
    Number,      // number
    String,      // text
    Ident,       // name
    Call,        // name; kids: arguments
    Index,       // kids: array, index
    Unary,       // op (- ! +); kids: operand
    Binary,      // op (+ - * / . ^ == != < <= > >= && || ); kids: lhs, rhs
    Assign,      // op (= += -= *= /=); kids: target, value
    Ternary,     // kids: condition, then, else
    Tuple,       // kids: 3 or 16 components
    Cast,        // type (base only), text = space ("" none); kids: operand
};

const char* nodeKindName(NodeKind k);

struct Node {
    NodeKind kind;
    SourceLoc loc;
    std::string name;  ///< identifiers, called functions, declared names
    std::string op;    ///< operators
    std::string text;  ///< string literals, shader type, cast space
    double number = 0;
    TypeSpec type;
    std::vector<std::unique_ptr<Node>> kids;

    Node(NodeKind k, SourceLoc l) : kind(k), loc(std::move(l)) {}
    Node* add(std::unique_ptr<Node> n) {
        kids.push_back(std::move(n));
        return kids.back().get();
    }
};

using NodePtr = std::unique_ptr<Node>;

/// The tree as indented text, one node per line (what `slc --dump` prints).
std::string dump(const Node& n);

}  // namespace reyes::sl
