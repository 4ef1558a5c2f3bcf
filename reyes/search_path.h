// Search paths of RIB options (Option "searchpath" "shader" | "procedural" ...): the folders to
// look in, in order.
#pragma once

#include <string>
#include <vector>

#include "util/diagnostics.h"

namespace reyes {

/// The folders of the ':'-separated `path`: '@' stands for `shipped` (left out when empty);
/// each relative folder is tried from the working directory, then from the folder of the RIB
/// file of `loc`. Each folder is listed once.
std::vector<std::string> searchFolders(const std::string& path, const SourceLoc& loc,
                                       const std::string& shipped = {});

/// The path a session starts with: environment variable `variable` (':'-separated, '&' for
/// `builtIn`, '@' for the shipped library), or `builtIn` when it is unset or empty.
std::string initialSearchPath(const char* variable, const std::string& builtIn);

/// `path` with every '&' replaced by `previous` (RISpec's "the previous value").
std::string expandPrevious(const std::string& path, const std::string& previous);

}  // namespace reyes
