#include "reyes/search_path.h"

#include <filesystem>

namespace reyes {

namespace fs = std::filesystem;

std::vector<std::string> searchFolders(const std::string& path, const SourceLoc& loc,
                                       const std::string& shipped) {
    std::vector<std::string> dirs;
    for (size_t a = 0; a <= path.size();) {
        size_t e = std::min(path.find(':', a), path.size());
        std::string d = path.substr(a, e - a);
        if (d == "@") d = shipped;
        if (!d.empty()) dirs.push_back(d);
        a = e + 1;
    }
    if (loc.file) {
        fs::path ribDir = fs::path(*loc.file).parent_path();
        size_t n = dirs.size();
        for (size_t i = 0; i < n; ++i)
            if (fs::path(dirs[i]).is_relative()) dirs.push_back((ribDir / dirs[i]).string());
    }
    return dirs;
}

}  // namespace reyes
