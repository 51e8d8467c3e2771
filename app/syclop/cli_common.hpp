// Shared pieces of the `syclop` subcommands: option parsing and error reporting.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "syclop/algo/core/pose.hpp"
#include "syclop/algo/core/result.hpp"

namespace syclop::cli {

// "X,Y,Z,RX,RY,RZ" in mm and degrees; the result is in radians. `option` names the flag.
Result<Pose<double>> parsePose(const std::string& text, const std::string& option);

// All of stdin split into lines (a final newline ends the last line, it does not start one).
std::vector<std::string> readStdinLines();

// Prints "syclop: <message>" on stderr and returns the exit code for a data error.
int fail(const Error& e);

inline constexpr int kExitDataError = 1;

}  // namespace syclop::cli
