// Fuzz target: syclopd's configuration file (TOML). A refusal is one line naming the file; an
// accepted configuration has every value within the range its key documents, and its relative
// paths resolved against the file's folder.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "daemon_config.hpp"
#include "fuzz_contract.hpp"

namespace {

bool within(double v, double lo, double hi) {
  return std::isfinite(v) && v >= lo && v <= hi;
}

// A path the file gave: empty (not given) or absolute once resolved.
bool resolved(const std::string& path) {
  return path.empty() || path.front() == '/';
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using syclop::fuzz::require;
  const auto config = syclop::fuzz::acceptedOrRefused(data, size, "/etc/syclop/fuzz.toml",
                                                      syclop::parseDaemonConfig);
  if (!config) return 0;
  const syclop::DaemonConfig& c = *config;
  require(!c.sensorFile.empty());
  require(resolved(c.sensorFile) && resolved(c.mapDir) && resolved(c.baseFile));
  require(resolved(c.replayDir) && resolved(c.logFile));
  require(c.buffers >= 2 && c.buffers <= 32);
  require(within(c.rateHz, 0, 1000));
  require(within(c.triggerPeriodMs, 1, 60000));
  require(within(c.triggerFrameTimeoutMs, 1, 10000));
  require(c.debounceUs >= 0 && c.debounceUs <= 1000000);
  require(c.baseId <= 0x7F9);
  require(c.interface.size() >= 1 && c.interface.size() <= 15);
  require(within(c.cycleDeadlineMs, 1, 60000) && within(c.maxLatencyMs, 1, 60000));
  require(within(c.startupGraceMs, 0, 600000) && within(c.statusPeriodMs, 10, 600000));
  require(within(c.trackingMaxAgeMs, 0, 600000));
  require(c.priority >= 0 && c.priority <= 99);
  for (const int cpu : c.cpus) require(cpu >= 0 && cpu <= 1023);
  require(c.camera != syclop::CameraKind::kReplay || !c.replayDir.empty());
  return 0;
}
