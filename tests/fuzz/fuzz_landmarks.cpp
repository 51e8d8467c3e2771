// Fuzz target: landmarks.csv. A refusal is one line naming the file; accepted landmarks keep
// the map's contract (unique ids in range, positions within the coordinate range, square sizes
// valid or unknown), and the text formatLandmarks writes for them reads back to the same ids,
// sizes and (to its 0.001 mm) positions.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_contract.hpp"
#include "syclop/formats/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using syclop::fuzz::require;
  const auto landmarks =
      syclop::fuzz::acceptedOrRefused(data, size, "fuzz", syclop::parseLandmarks);
  if (!landmarks) return 0;
  syclop::fuzz::requireValidLandmarks(*landmarks, syclop::kMaxMapCoordinateMm);
  const auto again = syclop::parseLandmarks(syclop::formatLandmarks(*landmarks), "again");
  require(again.ok() && again->size() == landmarks->size());
  bool allSized = true;
  for (const syclop::Landmark& l : *landmarks) allSized &= l.squareWidthMm != 0;
  for (std::size_t k = 0; k < landmarks->size(); ++k) {
    const syclop::Landmark& before = (*landmarks)[k];
    const syclop::Landmark& after = (*again)[k];
    require(after.id == before.id);
    // Written with 3 decimals: half a micrometre off at most, plus the rounding of large values.
    const double allowedMm = 0.0005 + 1e-12 * syclop::kMaxMapCoordinateMm;
    require((after.position - before.position).cwiseAbs().maxCoeff() <= allowedMm);
    // Sizes are written only when every landmark has them.
    if (allSized) require(std::abs(after.squareWidthMm - before.squareWidthMm) <= allowedMm);
    if (!allSized) require(after.squareWidthMm == 0 && after.squareHeightMm == 0);
  }
  return 0;
}
