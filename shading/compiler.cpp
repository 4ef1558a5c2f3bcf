#include "shading/compiler.h"

#include <fstream>
#include <sstream>

#include "shading/sl_ast.h"
#include "shading/sl_parser.h"
#include "shading/sl_preprocessor.h"

namespace reyes {

bool checkShaderSource(const std::string& source, const std::string& name,
                       const SlCompileOptions& options, Diagnostics& diag, std::string* dump) {
    int before = diag.errorCount();
    std::vector<sl::Token> tokens = sl::preprocess(source, name, options, diag);
    sl::NodePtr tree = sl::parse(tokens, diag);
    if (dump) *dump = sl::dump(*tree);
    return diag.errorCount() == before;
}

bool checkShaderFile(const std::string& path, const SlCompileOptions& options, Diagnostics& diag,
                     std::string* dump) {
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
