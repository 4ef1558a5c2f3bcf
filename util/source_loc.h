// Where something came from in the input (a RIB file, a shader's source): the file that holds
// it and its 1-based line and column. Shared by every module that reports problems.
#pragma once

#include <memory>
#include <string>

namespace reyes {

struct SourceLoc {
    std::shared_ptr<const std::string> file;
    int line = 0;
    int col = 0;

    /// "file:line:col", or "" when there is no file.
    std::string str() const;
    const std::string& fileName() const;
};

}  // namespace reyes
