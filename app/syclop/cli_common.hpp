// Shared pieces of the `syclop` subcommands: option parsing and error reporting.
#pragma once

#include <CLI/CLI.hpp>

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "syclop/algo/core/pose.hpp"
#include "syclop/algo/core/result.hpp"

namespace syclop::cli {

// The exit codes of every subcommand (README, "What the programs accept").
// 1: bad input (a file, a line, an option's value out of its range or not of its type), a
// failed computation or a failed write; 2: a command line of the wrong shape (an unknown
// option or subcommand, a required option missing).
inline constexpr int kExitDataError = 1;
inline constexpr int kExitUsageError = 2;

// The values a number option accepts, in its unit; `whole` for counts (held in an int).
struct NumberRange {
  double min;
  double max;
  const char* unit;
  bool whole = false;
};

inline constexpr NumberRange kThreadsRange{1, 256, "threads", true};
inline constexpr NumberRange kSupersampleRange{1, 16, "samples per pixel side", true};
// A position on the floor or in the room: a kilometre either way covers any building.
inline constexpr double kMaxCoordinateMm = 1e6;
// Angles wrap, and a heading summed over a drive passes 360 (the walkthrough's reaches 432): a
// hundred turns either way, far inside what a double holds to the microdegree.
inline constexpr double kMaxAngleDeg = 36000;

// "1..256 threads", "a number in -1000000..1000000 mm": the range as the help and errors say it.
std::string rangeText(const NumberRange& range);

// Checks an option's text against `range` as a double, before CLI11 converts it to the
// option's type: nan, inf, 1e300, 2.5 for a count or 99999999999 for an int are refused, so no
// value outside the range reaches the program or is narrowed. CLI11 then reports
// "--threads: '100000' is not a whole number in 1..256 threads".
CLI::Validator numberIn(const NumberRange& range);

// Adds a number option with its range checked (numberIn); --help shows the range.
template <typename T>
CLI::Option* addNumberOption(CLI::App* cmd, const std::string& name, T& value,
                             const std::string& help, const NumberRange& range) {
  static_assert(std::is_arithmetic_v<T>);
  // A range wider than the type would let CLI11's conversion narrow a value that passed.
  assert(range.min >= double(std::numeric_limits<T>::lowest()));
  assert(range.max <= double(std::numeric_limits<T>::max()));
  assert(range.whole == std::is_integral_v<T>);
  return cmd->add_option(name, value, help)->check(numberIn(range));
}

// Adds a seed option: a whole number 0..2^64-1 (CLI11 alone would take "-1" as 2^64-1).
CLI::Option* addSeedOption(CLI::App* cmd, const std::string& name, std::uint64_t& value,
                           const std::string& help);

// One value of a list option ("--area" X) checked the same way; `option` and `what` name it
// in the error: "--area XMIN '1e9' is not a number in -1000000..1000000 mm".
std::optional<Error> checkNumber(double value, const std::string& option, const char* what,
                                 const NumberRange& range);

// "X,Y,Z,RX,RY,RZ" in mm and degrees, X,Y,Z within +-kMaxCoordinateMm and the angles within
// +-kMaxAngleDeg; the result is in radians. `option` names the flag.
Result<Pose<double>> parsePose(const std::string& text, const std::string& option);

// Points and pixels on stdin: 64 MiB is about two million lines, far more than any use.
inline constexpr std::size_t kMaxStdinBytes = std::size_t(64) << 20;

// All of stdin split into lines (a final newline ends the last line, it does not start one);
// more than kMaxStdinBytes (/dev/zero, say) is refused once that much has been read.
Result<std::vector<std::string>> readStdinLines();

// Prints "syclop: <message>" on stderr and returns the exit code for a data error.
int fail(const Error& e);

// Parses the command line; a bad one gives one line on stderr and kExitDataError (a bad value)
// or kExitUsageError, --help the help and 0; nullopt means run the chosen subcommand.
std::optional<int> parseCommandLine(CLI::App& app, int argc, char** argv);

}  // namespace syclop::cli
