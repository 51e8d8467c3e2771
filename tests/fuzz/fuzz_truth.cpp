// Fuzz target: truth.csv of recorded frames. A refusal is one line naming the file; accepted
// poses have unique frame numbers in range, finite positions and angles within the documented
// ranges, and an image path in the folder given.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>

#include "fuzz_contract.hpp"
#include "syclop/algo/core/types.hpp"
#include "syclop/formats/truth_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using syclop::fuzz::require;
  // A folder that does not exist: no frame image is found, so every path ends in .pgm.
  const std::string dir = "/nonexistent/fuzz";
  const auto parse = [&](const std::string& text, const std::string& name) {
    return syclop::parseTruth(text, dir, name);
  };
  const auto truth = syclop::fuzz::acceptedOrRefused(data, size, "fuzz", parse);
  if (!truth) return 0;
  require(!truth->empty());
  std::set<int> frames;
  for (const syclop::TruthPose& t : *truth) {
    require(t.frame >= 0 && t.frame <= syclop::kMaxTruthFrame && frames.insert(t.frame).second);
    require(t.pose.t.allFinite() && t.pose.r.allFinite());
    require(t.pose.t.cwiseAbs().maxCoeff() <= syclop::kMaxTruthPositionMm);
    require(t.pose.r.cwiseAbs().maxCoeff() <= syclop::degToRad(syclop::kMaxTruthAngleDeg) + 1e-12);
    require(t.image.rfind(dir + "/frame_", 0) == 0);
  }
  return 0;
}
