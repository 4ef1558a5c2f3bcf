// The shading-language compiler's public interface: RSL source (RISpec 3.2 §11-§15, with the
// preprocessor) in, diagnostics as "file.sl:LINE:COL: error: message" out.
//
// Today it reads, preprocesses and parses shaders into a syntax tree (dumped by `slc --dump`);
// type checking, code generation and the grid-SIMD interpreter follow behind the same calls.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace reyes {

/// Where something is in shader source: the file holding it and its 1-based line and column.
struct SlLoc {
    std::shared_ptr<const std::string> file;
    int line = 0;
    int col = 0;
    std::string str() const;  ///< "file:line:col"
};

/// Compile errors and warnings, each a "file:line:col: error|warning: message" line.
class SlDiagnostics {
public:
    void error(const SlLoc& loc, const std::string& message);
    void warning(const SlLoc& loc, const std::string& message);
    int errorCount() const { return errors_; }
    const std::vector<std::string>& lines() const { return lines_; }
    /// All lines, each ended by a newline.
    std::string text() const;
    /// After this many errors the rest are counted but not kept.
    static constexpr int kMaxLines = 200;

private:
    std::vector<std::string> lines_;
    int errors_ = 0;
};

struct SlCompileOptions {
    std::vector<std::string> includePath;                        ///< for #include "..." / <...>
    std::vector<std::pair<std::string, std::string>> defines;    ///< -D name=value
};

/// Reads, preprocesses and parses `path`. False when errors were reported. `dump`, when given,
/// receives the syntax tree as indented text.
bool checkShaderFile(const std::string& path, const SlCompileOptions& options,
                     SlDiagnostics& diag, std::string* dump = nullptr);
/// The same for source text; `name` is used in diagnostics and to resolve relative #includes.
bool checkShaderSource(const std::string& source, const std::string& name,
                       const SlCompileOptions& options, SlDiagnostics& diag,
                       std::string* dump = nullptr);

}  // namespace reyes
