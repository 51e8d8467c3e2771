// The image base (SPEC §7, in the rotation-invariant form of issue 13): for sensor positions on a
// floor grid, the landmarks visible there and their images at one orientation, the table the
// global search turns and scans. Building and indexing; the file is in hal.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "syclop/algo/core/map.hpp"
#include "syclop/algo/core/pose.hpp"
#include "syclop/algo/matching/hausdorff.hpp"
#include "syclop/algo/sensor/sensor.hpp"

namespace syclop {

// Sensor positions of a base: x0 + i step, y0 + j step (i < nx, j < ny; mm, world frame), height
// z, level. Position order: i, then j (j fastest). The base stores each position once, at
// rz = 0 (a turn of the sensor about its axis turns the image about the apex image, almost
// rigidly); the search tries `orientations` turns of it, rz = k 360 / orientations degrees.
struct BaseGrid {
  double x0 = 0;
  double y0 = 0;
  double step = 500;
  double z = 0;
  int nx = 0;
  int ny = 0;
  int orientations = 720;

  std::size_t positionCount() const { return std::size_t(nx) * std::size_t(ny); }
  double orientationStep() const { return 2 * kPi<double> / orientations; }  // radians
  // Position p at rz = 0.
  Pose<double> pose(std::size_t position) const;
  // The position nearest to (x, y), clamped to the grid.
  std::size_t nearest(double x, double y) const;
};

// The windows of `step` mm that tile [xmin, xmax] x [ymin, ymax], a pose at each centre (the
// paper's 500 mm windows).
BaseGrid gridForArea(double xmin, double xmax, double ymin, double ymax, double step, double z,
                     int orientations);

// The defaults of `syclop base build`: the paper's 500 mm windows over the landmarks' extent in
// x and y, 720 orientations (0.5 degrees), the sensor 511.5 mm above the floor; visibility
// cells of 100 mm over that extent and the localizer's reach beyond it.
inline constexpr double kDefaultGridMm = 500;
inline constexpr double kDefaultOrientStepDeg = 0.5;
inline constexpr double kDefaultHeightMm = 511.5;
inline constexpr double kDefaultCellMm = 100;
inline constexpr double kCellMarginMm = 400;
BaseGrid gridForLandmarks(std::span<const Landmark> landmarks, double gridMm = kDefaultGridMm,
                          double orientStepDeg = kDefaultOrientStepDeg,
                          double heightMm = kDefaultHeightMm);
// The visibility cells for a base grid: `cellMm` apart over the grid's positions and
// kCellMarginMm beyond them (one orientation).
BaseGrid cellsForGrid(const BaseGrid& grid, double cellMm = kDefaultCellMm);

// Which map landmarks one position uses: slot i is landmark id[i] (an index into the map's
// landmark list), kNoLandmark for an unused slot. Used slots come first, by increasing index.
inline constexpr std::uint16_t kNoLandmark = 0xFFFF;
struct BaseSlots16 {
  std::array<std::uint16_t, kEntryPoints> id;
  BaseSlots16() { id.fill(kNoLandmark); }
  int count() const {
    int n = 0;
    while (n < kEntryPoints && id[n] != kNoLandmark) ++n;
    return n;
  }
};
static_assert(sizeof(BaseSlots16) == 32);

// A base in memory (typically a read-only mapping of the flashed file): per position, the
// landmarks it sees (slots) and their images at rz = 0 (entries, slot for slot); per visibility
// cell, the landmarks seen from its centre, for the localizer's own positions between those of
// the grid (a doorway changes what is seen within a few centimetres).
struct ImageBaseView {
  BaseGrid grid;
  BaseGrid cells;
  int landmarkCount = 0;  // of the map
  std::span<const BaseEntry16> entries;
  std::span<const BaseSlots16> slots;
  std::span<const BaseSlots16> cellSlots;
};

// Whether the sensor at a pose can use a landmark, its exact image, and how large its target is
// in the image (px; larger is found more surely) when it can: the base builder's question (the
// simulator answers it with the scene's walls, landmarkSight).
using SightTest = std::function<bool(const Pose<double>& pose, const Landmark& landmark,
                                     Vec2<double>* px, double* sizePx)>;
// Without a scene: the exact model shows it inside the image; its size, that of a 100 mm square
// facing the sensor.
SightTest imageSight(const SensorModel<double>& sensor);

// The landmarks `sight` accepts from `pose`, of `candidates` (map indices; empty: all), the
// kEntryPoints largest in the image when there are more, those nearer than nearMm only when the
// others are too few; in slots. Entry (if given) receives their images, seen (if given) every
// landmark accepted.
BaseSlots16 visibleFrom(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                        const SightTest& sight, const Pose<double>& pose, double nearMm,
                        BaseEntry16* entry = nullptr,
                        std::span<const std::uint16_t> candidates = {},
                        std::vector<std::uint16_t>* seen = nullptr);
// A grid position lists the landmarks nearer than this many grid steps last: the image of a
// near one moves most between the position and the sensor up to half a step away, where the
// global scan must still recognise it. The visibility cells list the largest.
// In the office floor's corridor, with 2 (1 m on its 500 mm grid), landmarks 1 to 1.5 m away
// moved by 10 px between a position and the sensor 125 mm from it, and 3 of 118 level frames
// rendered there and at its doorways were refused; with 3 none was (and 79 of 80 degraded
// frames drawn over the whole floor, against 77). Farther still leaves the landmarks nearest
// the horizon, which a tilt moves most: with 4, the point-level office tests lost 17 of 200
// poses tilted up to 2.4 degrees and a pose tilted 3 degrees came out wrong.
inline constexpr double kCoarseNearSteps = 3;

// Whether the sensor can stand at a position (the robot clear of the walls): a position or cell
// where it cannot lists no landmark, so that no search ends there. Empty: everywhere.
using FloorTest = std::function<bool(const Vec2<double>& at)>;

// A base built in memory; view() borrows it.
struct ImageBase {
  BaseGrid grid;
  BaseGrid cells;
  int landmarkCount = 0;
  std::vector<BaseEntry16> entries;
  std::vector<BaseSlots16> slots;
  std::vector<BaseSlots16> cellSlots;
  // While it is built: every landmark each grid position sees. A cell tries only those seen from
  // the 3 x 3 positions about it (its neighbourhood of a grid step and a half), not the whole
  // map: the build grows with the area, not with the area times the landmarks.
  std::vector<std::vector<std::uint16_t>> seenFrom;
  ImageBaseView view() const { return {grid, cells, landmarkCount, entries, slots, cellSlots}; }
  // Sized for grid and cells, every slot empty.
  static ImageBase empty(const BaseGrid& grid, const BaseGrid& cells, int landmarkCount);
  // Work items [0, workCount()): the grid's positions, then the cells; every position must be
  // built before any cell.
  std::size_t workCount() const { return entries.size() + cellSlots.size(); }
  std::size_t positionItems() const { return entries.size(); }
};
// Fills work items [begin, end) of `base`. Pure per item: safe on disjoint ranges from several
// threads, positions first (a cell reads the positions' seenFrom).
void buildBaseItems(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                    const SightTest& sight, const FloorTest& floor, std::size_t begin,
                    std::size_t end, ImageBase* base);
// The whole base on one thread (tests; the tools build on several, hal's buildBaseParallel).
ImageBase buildImageBase(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                         const BaseGrid& grid, const BaseGrid& cells, const SightTest& sight,
                         const FloorTest& floor = {});
// Its size as the file stores it (bytes, header and CRC aside).
double baseBytes(const BaseGrid& grid, const BaseGrid& cells);

// Digests that tie a base to the sensor and the landmarks it was built for (FNV-1a 64 over the
// parameters' bits): a base made for another sensor or map is refused.
std::uint64_t sensorDigest(const SensorParams<double>& sensor);
std::uint64_t landmarkDigest(std::span<const Landmark> landmarks);

}  // namespace syclop
