// Whether the sensor at a pose can use a landmark: the mirror shows it, its target is large
// enough in the image to be found, and nothing of the scene stands between the two.
#pragma once

#include <cstdint>
#include <functional>

#include "syclop/algo/core/map.hpp"
#include "syclop/algo/core/pose.hpp"
#include "syclop/algo/sensor/sensor.hpp"
#include "syclop/algo/simulator/bvh.hpp"

namespace syclop {

enum class Sight : std::uint8_t {
  kVisible,
  kOffMirror,  // the exact model finds no image of it (SPEC §4: off or behind the mirror)
  kTooSmall,   // its target's squares span fewer than minSquarePx pixels
  kHidden,     // the line from the mirror's reflection point to it meets the scene
};
const char* sightName(Sight s);

struct SightOptions {
  // A square of the target, projected, must span at least this (the extractor's window needs
  // it; board/maps/README.md's rule for targets uses the same figure).
  double minSquarePx = 6;
  // The square used when the map does not give the landmark's (mm).
  double defaultSquareWidthMm = 130;
  // The sight line stops this short of the landmark: the target it is the centre of lies on a
  // plane 1 mm in front of its wall, and must not hide itself (mm).
  double standoffMm = 3;
};

// How the sensor at `pose` sees `landmark`; `pixel`, if given, receives its exact projection
// when it is visible. The square's size is taken across the line of sight, horizontally (the
// best case: a target facing the sensor); the wall's own angle is left to the occlusion test,
// which hides a target seen from behind its wall. `bvh` may be empty (no occlusion).
Sight landmarkSight(const SensorModel<double>& sensor, const Bvh& bvh, const Pose<double>& pose,
                    const Landmark& landmark, const SightOptions& options = {},
                    Vec2<double>* pixel = nullptr);

// The base builder's sight test (image_base.hpp's SightTest): landmarkSight is kVisible. Both
// arguments are borrowed and must outlive the function.
std::function<bool(const Pose<double>&, const Landmark&, Vec2<double>*)> sceneSight(
    const SensorModel<double>& sensor, const Bvh& bvh, const SightOptions& options = {});

}  // namespace syclop
