#include "shading/compiler.h"

#include <fstream>
#include <sstream>

#include "shading/sl_ast.h"
#include "shading/sl_parser.h"
#include "shading/sl_preprocessor.h"

namespace reyes {

namespace {
// "file:line:col", with "<shader>" for source that came from no file.
std::string where(const SourceLoc& loc) {
    return (loc.file ? *loc.file : std::string("<shader>")) + ":" + std::to_string(loc.line) + ":" +
           std::to_string(loc.col);
}
}  // namespace

void SlDiagnostics::error(const SourceLoc& loc, const std::string& message) {
    if (++errors_ <= kMaxLines) lines_.push_back(where(loc) + ": error: " + message);
}

void SlDiagnostics::warning(const SourceLoc& loc, const std::string& message) {
    if (lines_.size() < size_t(kMaxLines)) lines_.push_back(where(loc) + ": warning: " + message);
}

std::string SlDiagnostics::text() const {
    std::string out;
    for (const std::string& l : lines_) out += l + "\n";
    if (errors_ > kMaxLines)
        out += std::to_string(errors_ - kMaxLines) + " more errors not shown\n";
    return out;
}

bool checkShaderSource(const std::string& source, const std::string& name,
                       const SlCompileOptions& options, SlDiagnostics& diag, std::string* dump) {
    int before = diag.errorCount();
    std::vector<sl::Token> tokens = sl::preprocess(source, name, options, diag);
    sl::NodePtr tree = sl::parse(tokens, diag);
    if (dump) *dump = sl::dump(*tree);
    return diag.errorCount() == before;
}

bool checkShaderFile(const std::string& path, const SlCompileOptions& options,
                     SlDiagnostics& diag, std::string* dump) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        diag.error(SourceLoc{std::make_shared<const std::string>(path), 0, 0},
                   "cannot open the file");
        return false;
    }
    std::stringstream ss;
    ss << in.rdbuf();
    return checkShaderSource(ss.str(), path, options, diag, dump);
}

}  // namespace reyes
