// The RIB tokenizer: ASCII RIB and binary RIB (RISpec 3.2 Appendix C), freely mixed, streamed
// from a ByteSource through a fixed window. Private to ribparse.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "source.h"
#include "util/diagnostics.h"

namespace reyes {

enum class TokenKind : uint8_t {
    End,         ///< end of input
    Request,     ///< a request name (bareword or binary encoded request)
    String,      ///< a quoted, binary or interpolated defined string
    Number,      ///< an ASCII or binary integer, fixed-point or float
    ArrayBegin,  ///< '['
    ArrayEnd,    ///< ']'
    FloatArray,  ///< a binary float array (a complete array, no brackets)
    Invalid,     ///< a byte that starts no token; errorMessage() says which
};

/// A comment met while tokenizing: "#text" (comment) or "##text" (structure).
struct Comment {
    bool structure;
    std::string text;
    SourceLoc loc;
};

class Lexer {
public:
    /// Longest string token kept (longer ones are an error and skipped).
    static constexpr size_t kMaxString = size_t(16) << 20;
    /// Longest request name kept for messages (longer names are unknown requests anyway).
    static constexpr size_t kMaxWord = 256;

    Lexer(std::unique_ptr<ByteSource> source, std::shared_ptr<const std::string> fileName);

    /// Skips white space and comments and returns the kind of the next token, unconsumed.
    TokenKind peek();
    /// Location of the token found by the last peek().
    SourceLoc tokenLoc() const { return locAt(tokenStart_); }
    SourceLoc here() const { return locAt(offset()); }
    const std::shared_ptr<const std::string>& fileName() const { return file_; }

    // Each take*() consumes the token peek() just classified and returns false on a malformed
    // token (errorMessage() then says why; the token is consumed).
    /// The request name; `truncated` is set when the name was longer than kMaxWord.
    bool takeRequest(std::string& name, size_t* fullLength = nullptr);
    bool takeString(std::string& out);
    bool takeNumber(double& value, bool& isInteger);
    /// A number as a float, parsed as one (no double rounding).
    bool takeFloat(float& value);
    void takeArrayBegin() { ++p_; }
    void takeArrayEnd() { ++p_; }
    bool takeFloatArray(std::vector<float>& out);
    /// Consumes the next token whatever it is (for resynchronisation).
    void skipToken();

    // Array bodies, after takeArrayBegin(): read elements up to and including ']'. On a bad
    // element they return false with the element consumed; the array is not finished.
    bool readFloatsUntilEnd(std::vector<float>& out);
    bool readIntsUntilEnd(std::vector<int>& out);
    bool readStringsUntilEnd(std::vector<std::string>& out);

    const std::string& errorMessage() const { return error_; }
    const SourceLoc& errorLoc() const { return errorLoc_; }
    /// The input ended because of a read or decompression error: what went wrong.
    const std::string& inputError() const { return source_->error(); }

    /// Comments met since the last call, in order.
    std::vector<Comment> takeComments();
    bool hasComments() const { return !comments_.empty(); }

    uint64_t rawBytes() const { return source_->rawBytes(); }
    uint64_t rawSize() const { return source_->rawSize(); }
    /// Bytes of (decompressed) RIB consumed so far.
    uint64_t offset() const { return base_ + uint64_t(p_ - buf_.get()); }

private:
    bool fill(size_t need);
    bool skipSpaceAndComments();
    void readComment();
    bool binaryBytes(size_t n, uint64_t& value);
    bool readBinaryString(size_t length, std::string* out);
    bool readStringBody(std::string& out);
    bool readDefinition();
    bool scanNumber(std::string_view& token, bool& isInteger);
    template <class T>
    bool convertNumber(std::string_view token, T& value);
    bool binaryNumber(double& value, bool& isInteger);
    void skipInvalid();
    bool fail(std::string message);
    bool failAt(uint64_t offset, std::string message);
    SourceLoc locAt(uint64_t offset) const;
    void newlineAt(const char* afterNewline) {
        ++line_;
        lineStart_ = base_ + uint64_t(afterNewline - buf_.get());
    }

    std::unique_ptr<ByteSource> source_;
    std::shared_ptr<const std::string> file_;
    std::unique_ptr<char[]> buf_;
    size_t bufSize_;
    char* p_;
    char* end_;
    uint64_t base_ = 0;  // input offset of buf_[0]
    bool eof_ = false;
    bool invalidConsumed_ = false;  // the last Invalid token needs no skipping
    int line_ = 1;
    uint64_t lineStart_ = 0;
    uint64_t tokenStart_ = 0;
    std::string error_;
    std::string numberText_;
    SourceLoc errorLoc_;
    std::vector<Comment> comments_;
    size_t pendingCommentBytes_ = 0;
    std::array<std::string, 256> requestCodes_;
    std::vector<std::string> definedStrings_;
    std::vector<bool> definedFlags_;
};

}  // namespace reyes
