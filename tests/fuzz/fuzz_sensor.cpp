// Fuzz target: the sensor file (TOML). A refusal is one line naming the file; an accepted sensor
// passes the model's own validation again, and the text formatSensorFile writes for it parses
// back to the same parameters (angles to rounding: they go through degrees and back).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_contract.hpp"
#include "syclop/formats/sensor_file.hpp"

namespace {

bool near(double a, double b) {
  return std::abs(a - b) <= 1e-12 * std::max(1.0, std::abs(b));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using syclop::fuzz::require;
  const auto sensor = syclop::fuzz::acceptedOrRefused(data, size, "fuzz", syclop::parseSensorFile);
  if (!sensor) return 0;
  require(!syclop::validateSensorParams(*sensor));
  const auto again = syclop::parseSensorFile(syclop::formatSensorFile(*sensor), "again");
  require(again.ok());
  const auto before = sensor->calibVector();
  const auto after = again->calibVector();
  for (Eigen::Index k = 0; k < before.size(); ++k) require(near(after[k], before[k]));
  require(again->width == sensor->width && again->height == sensor->height);
  require(again->mirrorRadius == sensor->mirrorRadius);
  require(again->mirrorHeight == sensor->mirrorHeight);
  return 0;
}
