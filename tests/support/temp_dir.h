// A folder of its own for a test's files, removed afterwards.
#pragma once

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace reyes::test {

/// A folder of its own for a test's files (named after `what`), removed afterwards.
struct TempDir {
    std::filesystem::path path;
    explicit TempDir(const std::string& what = "test") {
        static int count = 0;
        path = std::filesystem::temp_directory_path() /
               ("reyes_" + what + "_" + std::to_string(::getpid()) + "_" + std::to_string(++count));
        std::filesystem::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
    /// The path of `name` in the folder.
    std::string operator/(const std::string& name) const { return (path / name).string(); }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    /// Writes `text` to `name` in the folder; returns its path.
    std::string write(const std::string& name, const std::string& text,
                      bool executable = false) const {
        std::filesystem::path p = path / name;
        std::filesystem::create_directories(p.parent_path());
        std::ofstream(p, std::ios::binary) << text;
        if (executable) ::chmod(p.c_str(), 0755);
        return p.string();
    }
};

/// A whole file's bytes ("" when it cannot be read).
inline std::string readFile(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

}  // namespace reyes::test
