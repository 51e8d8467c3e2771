// Fuzz target: floor-plan parsing (floorplan.txt). Whatever the input, parsing must not crash;
// a refusal is one line naming the file; an accepted plan gives a scene that keeps the Scene
// invariant (every index in range, every vertex finite) and landmarks that are finite, on
// targets of a valid size.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_contract.hpp"
#include "syclop/formats/floorplan_file.hpp"
#include "syclop/formats/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using syclop::fuzz::require;
  const auto map = syclop::fuzz::acceptedOrRefused(data, size, "fuzz", syclop::parseFloorPlan);
  if (!map) return 0;
  // The plan's walls, their thickness and the enclosure around them reach past the coordinate
  // range of the plan's own points, so only a bound far beyond them is checked here.
  constexpr double kReach = syclop::kFloorPlanMaxCoordinateMm + syclop::kFloorPlanMaxThicknessMm +
                            syclop::kFloorPlanEnclosureMarginMm;
  syclop::fuzz::requireValidScene(map->scene, kReach);
  syclop::fuzz::requireValidLandmarks(map->landmarks, kReach);
  for (const syclop::Landmark& l : map->landmarks)
    require(l.squareWidthMm != 0 && l.squareHeightMm != 0);
  return 0;
}
