// Image base: grid indexing, building entries from the exact model, digests.
#include "syclop/algo/matching/image_base.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {

Pose<double> BaseGrid::pose(std::size_t position) const {
  const std::size_t j = position % std::size_t(ny);
  const std::size_t i = position / std::size_t(ny);
  Pose<double> p;
  p.t << x0 + double(i) * step, y0 + double(j) * step, z;
  return p;
}

std::size_t BaseGrid::nearest(double x, double y) const {
  const auto index = [&](double v, double origin, int n) {
    const double k = std::round((v - origin) / step);
    return std::size_t(std::clamp(std::isfinite(k) ? k : 0.0, 0.0, double(n - 1)));
  };
  return index(x, x0, nx) * std::size_t(ny) + index(y, y0, ny);
}

BaseGrid gridForArea(double xmin, double xmax, double ymin, double ymax, double step, double z,
                     int orientations) {
  BaseGrid g;
  g.step = step;
  g.z = z;
  g.orientations = orientations;
  g.nx = std::max(1, int(std::ceil((xmax - xmin) / step - 1e-9)));
  g.ny = std::max(1, int(std::ceil((ymax - ymin) / step - 1e-9)));
  // Centre the windows on the area.
  g.x0 = 0.5 * (xmin + xmax) - 0.5 * (g.nx - 1) * step;
  g.y0 = 0.5 * (ymin + ymax) - 0.5 * (g.ny - 1) * step;
  return g;
}

BaseGrid gridForLandmarks(std::span<const Landmark> landmarks, double gridMm, double orientStepDeg,
                          double heightMm) {
  double xmin = 1e300;
  double xmax = -1e300;
  double ymin = 1e300;
  double ymax = -1e300;
  for (const Landmark& l : landmarks) {
    xmin = std::min(xmin, l.position.x());
    xmax = std::max(xmax, l.position.x());
    ymin = std::min(ymin, l.position.y());
    ymax = std::max(ymax, l.position.y());
  }
  return gridForArea(xmin, xmax, ymin, ymax, gridMm, heightMm,
                     int(std::lround(360.0 / orientStepDeg)));
}

BaseGrid cellsForGrid(const BaseGrid& grid, double cellMm) {
  const double m = kCellMarginMm;
  return gridForArea(grid.x0 - m, grid.x0 + (grid.nx - 1) * grid.step + m, grid.y0 - m,
                     grid.y0 + (grid.ny - 1) * grid.step + m, cellMm, grid.z, 1);
}

SightTest imageSight(const SensorModel<double>& sensor) {
  return [&sensor](const Pose<double>& pose, const Landmark& l, Vec2<double>* px, double* size) {
    // The image scale about the landmark: its square's span seen square-on, roughly, from
    // the focal length over the distance (enough to rank landmarks by).
    *size = 100.0 * sensor.params().au / std::max((l.position - pose.t).norm(), 1.0);
    return projectExact(sensor, PoseTransform<double>(pose), l.position, px) == Visibility::kSeen &&
           px->x() >= 0 && px->y() >= 0 && px->x() <= sensor.params().width - 1 &&
           px->y() <= sensor.params().height - 1;
  };
}

BaseSlots16 visibleFrom(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                        const SightTest& sight, const Pose<double>& pose, double nearMm,
                        BaseEntry16* entry, std::span<const std::uint16_t> candidates,
                        std::vector<std::uint16_t>* seen) {
  // The kEntryPoints largest in the image, those nearer than nearMm after all others, kept
  // sorted in a small array.
  struct Seen {
    double size;
    std::uint16_t index;
    Vec2<double> px;
  };
  std::array<Seen, kEntryPoints> largest{};
  int n = 0;
  const double w = sensor.params().width - 1;
  const double h = sensor.params().height - 1;
  const std::size_t count = candidates.empty() ? landmarks.size() : candidates.size();
  for (std::size_t c = 0; c < count; ++c) {
    const std::size_t l = candidates.empty() ? c : candidates[c];
    if (l >= landmarks.size() || l >= kNoLandmark) continue;
    Vec2<double> px;
    double size = 0;
    if (!sight(pose, landmarks[l], &px, &size) ||
        !(px.x() >= 0 && px.y() >= 0 && px.x() <= w && px.y() <= h))
      continue;
    if (seen != nullptr) seen->push_back(std::uint16_t(l));
    if ((landmarks[l].position - pose.t).head<2>().squaredNorm() < nearMm * nearMm)
      size = -1 / std::max(size, 1e-9);  // below every far one, the larger still first
    if (n == kEntryPoints && size <= largest[n - 1].size) continue;
    int at = std::min(n, kEntryPoints - 1);
    while (at > 0 && largest[at - 1].size < size) {
      largest[at] = largest[at - 1];
      --at;
    }
    largest[at] = {size, std::uint16_t(l), px};
    n = std::min(n + 1, kEntryPoints);
  }
  std::sort(largest.begin(), largest.begin() + n,
            [](const Seen& a, const Seen& b) { return a.index < b.index; });
  BaseSlots16 slots;
  if (entry != nullptr) *entry = BaseEntry16{};
  for (int s = 0; s < n; ++s) {
    slots.id[s] = largest[s].index;
    if (entry != nullptr) quantizePoint(largest[s].px.x(), largest[s].px.y(), &entry->p[s]);
  }
  return slots;
}

ImageBase ImageBase::empty(const BaseGrid& grid, const BaseGrid& cells, int landmarkCount) {
  ImageBase b;
  b.grid = grid;
  b.cells = cells;
  b.landmarkCount = landmarkCount;
  b.entries.resize(grid.positionCount());
  b.slots.resize(grid.positionCount());
  b.cellSlots.resize(cells.positionCount());
  b.seenFrom.resize(grid.positionCount());
  return b;
}

void buildBaseItems(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                    const SightTest& sight, const FloorTest& floor, std::size_t begin,
                    std::size_t end, ImageBase* base) {
  const std::size_t positions = base->entries.size();
  const BaseGrid& g = base->grid;
  std::vector<std::uint16_t> candidates;
  for (std::size_t item = begin; item < end; ++item) {
    const Pose<double> at = item < positions ? g.pose(item) : base->cells.pose(item - positions);
    if (floor && !floor(at.t.head<2>())) continue;  // left empty
    if (item < positions) {
      base->seenFrom[item].clear();
      base->slots[item] = visibleFrom(sensor, landmarks, sight, at, kCoarseNearSteps * g.step,
                                      &base->entries[item], {}, &base->seenFrom[item]);
      continue;
    }
    // What the grid positions about the cell see.
    candidates.clear();
    const std::size_t near = g.nearest(at.t.x(), at.t.y());
    const int ni = int(near / std::size_t(g.ny));
    const int nj = int(near % std::size_t(g.ny));
    for (int i = std::max(ni - 1, 0); i <= std::min(ni + 1, g.nx - 1); ++i)
      for (int j = std::max(nj - 1, 0); j <= std::min(nj + 1, g.ny - 1); ++j) {
        const auto& seen = base->seenFrom[std::size_t(i) * std::size_t(g.ny) + std::size_t(j)];
        candidates.insert(candidates.end(), seen.begin(), seen.end());
      }
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    // An empty list would mean every landmark: nothing seen about the cell, nothing to list.
    if (!candidates.empty())
      base->cellSlots[item - positions] =
          visibleFrom(sensor, landmarks, sight, at, 0, nullptr, candidates);
  }
}

ImageBase buildImageBase(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                         const BaseGrid& grid, const BaseGrid& cells, const SightTest& sight,
                         const FloorTest& floor) {
  ImageBase b = ImageBase::empty(grid, cells, int(landmarks.size()));
  buildBaseItems(sensor, landmarks, sight, floor, 0, b.workCount(), &b);
  return b;
}

double baseBytes(const BaseGrid& grid, const BaseGrid& cells) {
  return double(grid.positionCount()) * double(sizeof(BaseEntry16) + sizeof(BaseSlots16)) +
         double(cells.positionCount()) * double(sizeof(BaseSlots16));
}

namespace {

struct Fnv1a {
  std::uint64_t h = 14695981039346656037ull;
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
  void f64(double v) { bytes(&v, sizeof v); }
  void i64(std::int64_t v) { bytes(&v, sizeof v); }
};

}  // namespace

std::uint64_t sensorDigest(const SensorParams<double>& s) {
  Fnv1a f;
  const auto v = s.calibVector();
  for (int k = 0; k < kSensorParams; ++k) f.f64(v[k]);
  f.f64(s.mirrorRadius), f.f64(s.mirrorHeight), f.i64(s.width), f.i64(s.height);
  return f.h;
}

std::uint64_t landmarkDigest(std::span<const Landmark> landmarks) {
  Fnv1a f;
  f.i64(std::int64_t(landmarks.size()));
  for (const Landmark& l : landmarks)
    f.i64(l.id), f.f64(l.position.x()), f.f64(l.position.y()), f.f64(l.position.z());
  return f.h;
}

}  // namespace syclop
