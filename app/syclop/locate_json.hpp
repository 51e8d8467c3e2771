// The JSON lines the `syclop` tools print: strict JSON (nlohmann-json), numbers rounded for
// reading, null where a number is not finite.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "syclop/algo/localization/localizer.hpp"

namespace syclop::cli {

// `v` rounded to `decimals` decimals (the nearest double to that decimal, so that it prints as
// it), or null when it is not finite, which JSON cannot say.
nlohmann::ordered_json jsonNumber(double v, int decimals = 4);

// One line of `syclop locate` output (mm, angles in degrees, rz in [0, 360)).
std::string locateJson(const std::string& frame, const LocalizeResult& r, double ms);

}  // namespace syclop::cli
