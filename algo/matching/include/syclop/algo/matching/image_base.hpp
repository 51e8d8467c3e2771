// The image base (SPEC §7): projected landmarks for sensor poses on a floor grid times a set of
// orientations, the table the global search scans. Building and indexing; the file is in hal.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "syclop/algo/core/map.hpp"
#include "syclop/algo/core/pose.hpp"
#include "syclop/algo/matching/hausdorff.hpp"
#include "syclop/algo/sensor/sensor.hpp"

namespace syclop {

// Sensor poses of a base: x0 + i step, y0 + j step (i < nx, j < ny; mm, world frame), height z,
// rz = k 360 / orientations degrees (k < orientations), rx = ry = 0. Entry order: i, then j,
// then k (k fastest), so one position's orientations are contiguous.
struct BaseGrid {
  double x0 = 0;
  double y0 = 0;
  double step = 500;
  double z = 0;
  int nx = 0;
  int ny = 0;
  int orientations = 720;

  std::size_t entryCount() const { return std::size_t(nx) * std::size_t(ny) * orientations; }
  std::size_t index(int i, int j, int k) const {
    return (std::size_t(i) * ny + std::size_t(j)) * orientations + std::size_t(k);
  }
  double orientationStep() const { return 2 * kPi<double> / orientations; }  // radians
  Pose<double> pose(std::size_t index) const;
};

// The windows of `step` mm that tile [xmin, xmax] x [ymin, ymax], a pose at each centre (the
// paper's 500 mm windows).
BaseGrid gridForArea(double xmin, double xmax, double ymin, double ymax, double step, double z,
                     int orientations);

// The defaults of `syclop base build`: the paper's 500 mm windows over the landmarks' extent in
// x and y, 720 orientations (0.5 degrees), the sensor 511.5 mm above the floor.
inline constexpr double kDefaultGridMm = 500;
inline constexpr double kDefaultOrientStepDeg = 0.5;
inline constexpr double kDefaultHeightMm = 511.5;
BaseGrid gridForLandmarks(std::span<const Landmark> landmarks, double gridMm = kDefaultGridMm,
                          double orientStepDeg = kDefaultOrientStepDeg,
                          double heightMm = kDefaultHeightMm);

// A base in memory (typically a read-only mapping of the flashed file).
struct ImageBaseView {
  BaseGrid grid;
  int landmarkCount = 0;  // slots used per entry, slot i = landmark i of the map
  std::span<const BaseEntry16> entries;
};

// Fills entries [begin, end) with the exact projections (SPEC §4) of the landmarks (at most
// kEntryPoints), kNotSeen where the mirror does not show one. Pure: safe to run on disjoint
// ranges from several threads.
void buildBaseEntries(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                      const BaseGrid& grid, std::size_t begin, std::size_t end, BaseEntry16* out);

// Digests that tie a base to the sensor and the landmarks it was built for (FNV-1a 64 over the
// parameters' bits): a base made for another sensor or map is refused.
std::uint64_t sensorDigest(const SensorParams<double>& sensor);
std::uint64_t landmarkDigest(std::span<const Landmark> landmarks);

}  // namespace syclop
