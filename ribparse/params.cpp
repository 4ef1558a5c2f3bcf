#include "params.h"

#include <cctype>
#include <charconv>

namespace reyes {

const char* storageClassName(StorageClass c) {
    switch (c) {
        case StorageClass::Constant: return "constant";
        case StorageClass::Uniform: return "uniform";
        case StorageClass::Varying: return "varying";
        case StorageClass::Vertex: return "vertex";
        case StorageClass::FaceVarying: return "facevarying";
        case StorageClass::FaceVertex: return "facevertex";
    }
    return "?";
}

const char* paramTypeName(ParamType t) {
    switch (t) {
        case ParamType::Float: return "float";
        case ParamType::Integer: return "integer";
        case ParamType::String: return "string";
        case ParamType::Color: return "color";
        case ParamType::Point: return "point";
        case ParamType::Vector: return "vector";
        case ParamType::Normal: return "normal";
        case ParamType::HPoint: return "hpoint";
        case ParamType::Matrix: return "matrix";
        case ParamType::MPoint: return "mpoint";
    }
    return "?";
}

int componentCount(ParamType t, int nColor) {
    switch (t) {
        case ParamType::Float:
        case ParamType::Integer:
        case ParamType::String: return 1;
        case ParamType::Color: return nColor;
        case ParamType::Point:
        case ParamType::Vector:
        case ParamType::Normal: return 3;
        case ParamType::HPoint: return 4;
        case ParamType::Matrix:
        case ParamType::MPoint: return 16;
    }
    return 1;
}

bool isFloatType(ParamType t) { return t != ParamType::Integer && t != ParamType::String; }

std::string TypeDecl::str() const {
    std::string s = storageClassName(storage);
    s += ' ';
    s += paramTypeName(type);
    if (isArray) {
        s += '[';
        s += std::to_string(arraySize);
        s += ']';
    }
    return s;
}

namespace {

std::optional<StorageClass> classFromWord(std::string_view w) {
    if (w == "constant") return StorageClass::Constant;
    if (w == "uniform") return StorageClass::Uniform;
    if (w == "varying") return StorageClass::Varying;
    if (w == "vertex") return StorageClass::Vertex;
    if (w == "facevarying") return StorageClass::FaceVarying;
    if (w == "facevertex") return StorageClass::FaceVertex;
    return std::nullopt;
}

std::optional<ParamType> typeFromWord(std::string_view w) {
    if (w == "float") return ParamType::Float;
    if (w == "integer" || w == "int") return ParamType::Integer;
    if (w == "string") return ParamType::String;
    if (w == "color") return ParamType::Color;
    if (w == "point") return ParamType::Point;
    if (w == "vector") return ParamType::Vector;
    if (w == "normal") return ParamType::Normal;
    if (w == "hpoint") return ParamType::HPoint;
    if (w == "matrix") return ParamType::Matrix;
    if (w == "mpoint") return ParamType::MPoint;
    return std::nullopt;
}

// Splits a declaration into words and "[n]" groups; "[" "]" are words of their own.
std::vector<std::string_view> declWords(std::string_view text) {
    std::vector<std::string_view> words;
    size_t i = 0;
    while (i < text.size()) {
        char c = text[i];
        if (std::isspace(static_cast<unsigned char>(c))) {
            ++i;
        } else if (c == '[' || c == ']') {
            words.push_back(text.substr(i, 1));
            ++i;
        } else {
            size_t j = i;
            while (j < text.size() && !std::isspace(static_cast<unsigned char>(text[j])) &&
                   text[j] != '[' && text[j] != ']')
                ++j;
            words.push_back(text.substr(i, j - i));
            i = j;
        }
    }
    return words;
}

}  // namespace

bool isInlineDeclaration(std::string_view token) {
    for (char c : token)
        if (std::isspace(static_cast<unsigned char>(c)) || c == '[') return true;
    return false;
}

std::optional<TypeDecl> parseTypeDecl(std::string_view text, std::string* name,
                                      std::string* error) {
    auto fail = [&](std::string why) -> std::optional<TypeDecl> {
        if (error) *error = std::move(why);
        return std::nullopt;
    };
    std::vector<std::string_view> words = declWords(text);
    TypeDecl decl;
    size_t i = 0;
    bool haveType = false;
    if (i < words.size()) {
        if (auto c = classFromWord(words[i])) {
            decl.storage = *c;
            ++i;
        }
    }
    if (i < words.size()) {
        if (auto t = typeFromWord(words[i])) {
            decl.type = *t;
            haveType = true;
            ++i;
        }
    }
    if (!haveType) {
        if (i < words.size())
            return fail("unknown type '" + std::string(words[i]) + "' in declaration");
        return fail("declaration has no type");
    }
    if (i < words.size() && words[i] == "[") {
        if (i + 2 >= words.size() || words[i + 2] != "]")
            return fail("malformed array size in declaration");
        std::string_view n = words[i + 1];
        int size = 0;
        auto [p, ec] = std::from_chars(n.data(), n.data() + n.size(), size);
        if (ec != std::errc() || p != n.data() + n.size() || size < 1)
            return fail("array size '" + std::string(n) + "' is not a positive integer");
        decl.arraySize = size;
        decl.isArray = true;
        i += 3;
    }
    if (name) {
        if (i >= words.size()) return fail("declaration has no name");
        *name = std::string(words[i]);
        ++i;
    }
    if (i < words.size())
        return fail("unexpected '" + std::string(words[i]) + "' in declaration");
    return decl;
}

size_t Param::valueCount() const {
    if (decl.type == ParamType::String) return strings.size();
    if (decl.type == ParamType::Integer) return ints.size();
    return floats.size();
}

std::string Param::token() const {
    if (!inlineDecl) return name;
    return decl.str() + " " + name;
}

const Param* ParamList::find(std::string_view name) const {
    for (const Param& p : items)
        if (p.name == name) return &p;
    return nullptr;
}

Param* ParamList::find(std::string_view name) {
    for (Param& p : items)
        if (p.name == name) return &p;
    return nullptr;
}

float ParamList::getFloat(std::string_view name, float fallback) const {
    const Param* p = find(name);
    if (p && p->isFloat() && !p->floats.empty()) return p->floats[0];
    if (p && p->isInt() && !p->ints.empty()) return float(p->ints[0]);
    return fallback;
}

int ParamList::getInt(std::string_view name, int fallback) const {
    const Param* p = find(name);
    if (p && p->isInt() && !p->ints.empty()) return p->ints[0];
    return fallback;
}

std::string ParamList::getString(std::string_view name, const std::string& fallback) const {
    const Param* p = find(name);
    if (p && p->isString() && !p->strings.empty()) return p->strings[0];
    return fallback;
}

}  // namespace reyes
