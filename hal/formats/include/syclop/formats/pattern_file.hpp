// The calibration pattern file (TOML, board/maps/calib-box/pattern.toml): [pattern] square
// columns rows black_parity, one [[face]] per inner face (name, origin, column_direction,
// row_direction, normal; mm, box frame), [reference] face column row shape diameter colour.
#pragma once

#include <string>

#include "syclop/algo/calibration/calib_pattern.hpp"
#include "syclop/algo/core/result.hpp"

namespace syclop {

// The range of a face's columns and of its rows: a million squares a face at most, which keeps
// every corner index and the corner count of a pattern well inside int.
inline constexpr int kMinPatternSquares = 3;
inline constexpr int kMaxPatternSquares = 1000;

// Reads and checks a pattern file. Every key is required and no other key is allowed; the
// reference mark must be a white disc (the only mark the detector knows). Errors name the file,
// the line and the key.
Result<CalibrationPattern> loadPatternFile(const std::string& path);

// Parses pattern-file text; `name` stands for the file in error messages.
Result<CalibrationPattern> parsePatternFile(const std::string& text, const std::string& name);

}  // namespace syclop
