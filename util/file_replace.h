// Writing a file whole or not at all: into a temporary beside it, then a rename over it, so
// that a reader (another frame, another process on the farm) never sees half a file.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace reyes {

/// Writes `path` through `write` (false from it, or a failed stream, fails the write);
/// nothing changes at `path` on failure. `error` gets why.
bool replaceFile(const std::string& path, const std::function<bool(std::ostream&)>& write,
                 std::string* error = nullptr);

}  // namespace reyes
