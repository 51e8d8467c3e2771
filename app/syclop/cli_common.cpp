// Shared pieces of the `syclop` subcommands.
#include "cli_common.hpp"

#include <iostream>

#include "syclop/formats/text_parse.hpp"

namespace syclop::cli {

Result<Pose<double>> parsePose(const std::string& text, const std::string& option) {
  double v[6];
  std::string reason;
  if (!parseNumberList(text, ',', v, &reason))
    return Error{option + " '" + text + "': " + reason +
                 " (expected X,Y,Z,RX,RY,RZ in mm and degrees)"};
  Pose<double> p;
  p.t << v[0], v[1], v[2];
  p.r << degToRad(v[3]), degToRad(v[4]), degToRad(v[5]);
  return p;
}

std::vector<std::string> readStdinLines() {
  std::vector<std::string> lines;
  for (std::string line; std::getline(std::cin, line);) lines.push_back(line);
  return lines;
}

int fail(const Error& e) {
  std::cerr << "syclop: " << e.message << "\n";
  return kExitDataError;
}

}  // namespace syclop::cli
