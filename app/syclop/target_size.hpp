// The documented rule for a landmark target's square size when the map does not give one:
// seen from the farthest range, every square must span at least kMinSquarePx pixels.
#pragma once

#include "syclop/algo/core/map.hpp"
#include "syclop/algo/core/result.hpp"
#include "syclop/algo/sensor/sensor.hpp"

namespace syclop::cli {

inline constexpr double kMinSquarePx = 6;
inline constexpr double kDefaultMaxRangeMm = 4000;  // about paper-lab's diagonal (3.5 x 2 m)

// Where the rule looks from: a sensor upright at `sensorHeightMm` above the floor, the target
// facing it at `maxRangeMm` horizontal distance.
struct RangeRule {
  double maxRangeMm = kDefaultMaxRangeMm;
  double sensorHeightMm = 0;
};

struct SquareSize {
  double widthMm = 0;   // along the wall
  double heightMm = 0;  // vertical
};

// The smallest square (whole mm) for a landmark at `landmark.position.z()`: a square of width w
// beside the landmark point, at the rule's range and any azimuth about the sensor (the camera
// is off the cone axis, so 36 azimuths are tried and the worst counts), has its two vertical
// edges at least kMinSquarePx apart in the image (exact model, SPEC §4); likewise the squares
// above and below the point for the height. Fails with one line when the mirror does not show
// the landmark from that range or no square up to the range itself is large enough.
Result<SquareSize> squareSizeForRange(const SensorModel<double>& sensor, const RangeRule& rule,
                                      const Landmark& landmark);

}  // namespace syclop::cli
