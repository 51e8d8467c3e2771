// Shared pieces of the `syclop` subcommands.
#include "cli_common.hpp"

#include <charconv>
#include <cmath>
#include <iostream>
#include <sstream>

#include "syclop/formats/text_parse.hpp"

namespace syclop::cli {

std::string rangeText(const NumberRange& range) {
  return formatNumber(range.min) + ".." + formatNumber(range.max) + " " + range.unit;
}

namespace {

bool inRange(double value, const NumberRange& range) {
  // Written so that NaN fails: every comparison with it is false.
  if (!(value >= range.min && value <= range.max)) return false;
  return !range.whole || value == std::trunc(value);
}

std::string notInRange(const NumberRange& range) {
  return std::string(range.whole ? "is not a whole number in " : "is not a number in ") +
         rangeText(range);
}

}  // namespace

CLI::Validator numberIn(const NumberRange& range) {
  return CLI::Validator(
      [range](std::string& text) -> std::string {
        const std::optional<double> value = parseFinite(text);
        if (value && inRange(*value, range)) return "";
        return "'" + text + "' " + notInRange(range);
      },
      rangeText(range));
}

CLI::Option* addSeedOption(CLI::App* cmd, const std::string& name, std::uint64_t& value,
                           const std::string& help) {
  const CLI::Validator wholeNumber(
      [](std::string& text) -> std::string {
        std::uint64_t parsed = 0;
        const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), parsed);
        if (error == std::errc() && end == text.data() + text.size()) return "";
        return "'" + text + "' is not a whole number in 0..18446744073709551615";
      },
      "0..2^64-1");
  return cmd->add_option(name, value, help)->check(wholeNumber);
}

std::optional<Error> checkNumber(double value, const std::string& option, const char* what,
                                 const NumberRange& range) {
  if (inRange(value, range)) return std::nullopt;
  return Error{option + " " + what + " '" + formatNumber(value) + "' " + notInRange(range)};
}

Result<Pose<double>> parsePose(const std::string& text, const std::string& option) {
  double v[6];
  std::string reason;
  if (!parseNumberList(text, ',', v, &reason))
    return Error{option + " '" + text + "': " + reason +
                 " (expected X,Y,Z,RX,RY,RZ in mm and degrees)"};
  constexpr NumberRange kPositionRange{-kMaxCoordinateMm, kMaxCoordinateMm, "mm"};
  constexpr NumberRange kAngleRange{-kMaxAngleDeg, kMaxAngleDeg, "degrees"};
  constexpr const char* kNames[6] = {"X", "Y", "Z", "RX", "RY", "RZ"};
  for (int k = 0; k < 6; ++k)
    if (auto bad = checkNumber(v[k], option, kNames[k], k < 3 ? kPositionRange : kAngleRange))
      return *bad;
  Pose<double> p;
  p.t << v[0], v[1], v[2];
  p.r << degToRad(v[3]), degToRad(v[4]), degToRad(v[5]);
  return p;
}

Result<std::vector<std::string>> readStdinLines() {
  std::string text;
  std::vector<char> chunk(1 << 16);
  while (std::cin.read(chunk.data(), std::streamsize(chunk.size())) || std::cin.gcount() > 0) {
    text.append(chunk.data(), std::size_t(std::cin.gcount()));
    if (text.size() > kMaxStdinBytes)
      return Error{"stdin: more than " + std::to_string(kMaxStdinBytes) + " bytes"};
  }
  if (std::cin.bad()) return Error{"stdin: read error"};
  std::istringstream in(text);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

int fail(const Error& e) {
  std::cerr << "syclop: " << e.message << "\n";
  return kExitDataError;
}

namespace {

// Option `name` ("--subposes") of the deepest command given on the line, or nullptr.
const CLI::Option* givenOption(CLI::App& app, const std::string& name) {
  for (CLI::App* sub : app.get_subcommands())
    if (const CLI::Option* o = givenOption(*sub, name)) return o;
  return app.get_option_no_throw(name);
}

// CLI11 says "Could not convert: --subposes = 99999999999" for a number its type cannot hold;
// the option's own description has the range, so the line gives it.
std::string describeConversionError(CLI::App& app, const CLI::ConversionError& e) {
  const std::string what = e.what();
  const std::string prefix = "Could not convert: ";
  const std::size_t eq = what.find(" = ");
  if (what.rfind(prefix, 0) != 0 || eq == std::string::npos) return what;
  const std::string name = what.substr(prefix.size(), eq - prefix.size());
  const CLI::Option* option = givenOption(app, name);
  if (option == nullptr || option->get_description().empty()) return what;
  return name + " " + what.substr(eq + 3) + ": not a value of this option (" +
         option->get_description() + ")";
}

}  // namespace

std::optional<int> parseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are "errors" with exit code 0: CLI11 prints what was asked.
    if (e.get_exit_code() == 0) return app.exit(e);
    const auto* conversion = dynamic_cast<const CLI::ConversionError*>(&e);
    std::cerr << "syclop: " << (conversion ? describeConversionError(app, *conversion) : e.what())
              << " (--help lists the options)\n";
    // A value outside its range or not of its type is bad input like any other; the rest
    // (an unknown option, a missing one) is the command line's shape.
    const bool badValue =
        dynamic_cast<const CLI::ValidationError*>(&e) != nullptr || conversion != nullptr;
    return badValue ? kExitDataError : kExitUsageError;
  }
  return std::nullopt;
}

}  // namespace syclop::cli
