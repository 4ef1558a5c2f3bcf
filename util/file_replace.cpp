#include "util/file_replace.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace reyes {

bool replaceFile(const std::string& path, const std::function<bool(std::ostream&)>& write,
                 std::string* error) {
    const std::string temp = path + ".tmp";
    std::error_code ec;
    {
        std::ofstream out(temp, std::ios::binary | std::ios::trunc);
        if (!out) {
            if (error) *error = "cannot write " + temp;
            return false;
        }
        if (!write(out) || !out.flush()) {
            if (error) *error = "writing " + temp + " failed";
            out.close();
            std::filesystem::remove(temp, ec);
            return false;
        }
    }
    std::filesystem::rename(temp, path, ec);
    if (ec) {
        if (error) *error = "cannot rename " + temp + " to " + path + ": " + ec.message();
        std::filesystem::remove(temp, ec);
        return false;
    }
    return true;
}

}  // namespace reyes
