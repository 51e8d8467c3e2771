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
  double defaultSquareHeightMm = 60;
  // The sight line stops this short of the landmark: the target it is the centre of lies on a
  // plane 1 mm in front of its wall, and must not hide itself (mm).
  double standoffMm = 3;
};

// How the sensor at `pose` sees `landmark`; `pixel`, if given, receives its exact projection
// when it is visible, `squarePx` the smaller image span of one square along its wall and up it.
// The square's size is taken in the target's plane, the wall found by the sight line just
// beyond the landmark (so a target seen obliquely, down a corridor, is as narrow as it looks);
// without a scene, or no wall there, the target is taken to face the sensor. Only the span
// along the wall must reach minSquarePx. `bvh` may be empty (no occlusion).
Sight landmarkSight(const SensorModel<double>& sensor, const Bvh& bvh, const Pose<double>& pose,
                    const Landmark& landmark, const SightOptions& options = {},
                    Vec2<double>* pixel = nullptr, double* squarePx = nullptr);

// What the image base takes as visible: squares of a third of the extractor's 6 px along their
// wall (the extractor still finds many of those seen that obliquely). The base may list a
// landmark too small to be found (the partial distance lets it miss), but one it leaves out is
// never matched: 3 px cost paper-lab's uniform-floor test one pose by its east blocks.
inline SightOptions baseSightOptions() {
  SightOptions o;
  o.minSquarePx = 2;
  return o;
}

// The base builder's sight test (image_base.hpp's SightTest): landmarkSight is kVisible. Both
// arguments are borrowed and must outlive the function.
std::function<bool(const Pose<double>&, const Landmark&, Vec2<double>*, double*)> sceneSight(
    const SensorModel<double>& sensor, const Bvh& bvh,
    const SightOptions& options = baseSightOptions());

// A position is free floor when the sensor's column stands free: nothing of the scene from just
// above the floor to above the sensor, nor within the robot's clearance around it at three
// heights.
bool isFreeFloor(const Bvh& bvh, const Vec2<double>& at, double heightMm, double clearanceMm);

// The base builder's floor test (image_base.hpp's FloorTest): isFreeFloor, or everywhere without
// a scene. `bvh` is borrowed.
inline constexpr double kBaseClearanceMm = 80;
std::function<bool(const Vec2<double>&)> floorTest(const Bvh& bvh, double heightMm,
                                                   double clearanceMm = kBaseClearanceMm);

}  // namespace syclop
