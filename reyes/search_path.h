// Search paths of RIB options (Option "searchpath" "shader" | "procedural" ...): the folders to
// look in, in order.
#pragma once

#include <string>
#include <vector>

#include "ribparse/diagnostics.h"

namespace reyes {

/// The folders of the ':'-separated `path`: '@' stands for `shipped`; relative folders are
/// tried from the working directory, then again from the folder of the RIB file of `loc`.
std::vector<std::string> searchFolders(const std::string& path, const SourceLoc& loc,
                                       const std::string& shipped = {});

}  // namespace reyes
