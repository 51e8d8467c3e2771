// The JSON line of a located frame, shared by `syclop locate` and `syclop experiment`.
#pragma once

#include <string>

#include "syclop/algo/localizer.hpp"

namespace syclop::cli {

// One line of `syclop locate` output (JSON, angles in degrees).
std::string locateJson(const std::string& frame, const LocalizeResult& r, double ms);

}  // namespace syclop::cli
