// The names RISpec 3.2 gives the positional arguments of the geometric requests, in order:
// what the validator's counts and the renderer's geometry builders read them by, instead of
// by position.
#pragma once

#include <string_view>
#include <vector>

#include "ribparse/request.h"

namespace reyes {

/// The argument names of request `name` (null when it is not a geometric request).
const std::vector<std::string_view>* argumentNames(std::string_view request);
/// Argument `name` of `r` (an empty argument when `r` has none of that name).
const Arg& argument(const Request& r, std::string_view name);

}  // namespace reyes
