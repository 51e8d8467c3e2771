// Image base: grid indexing, building entries from the exact model, digests.
#include "syclop/algo/matching/image_base.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {

Pose<double> BaseGrid::pose(std::size_t index) const {
  const std::size_t k = index % orientations;
  const std::size_t ij = index / orientations;
  const std::size_t j = ij % ny;
  const std::size_t i = ij / ny;
  Pose<double> p;
  p.t << x0 + double(i) * step, y0 + double(j) * step, z;
  p.r << 0, 0, double(k) * orientationStep();
  return p;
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

void buildBaseEntries(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                      const BaseGrid& grid, std::size_t begin, std::size_t end, BaseEntry16* out) {
  const std::size_t n = std::min<std::size_t>(landmarks.size(), kEntryPoints);
  for (std::size_t e = begin; e < end; ++e) {
    const PoseTransform<double> pose(grid.pose(e));
    BaseEntry16& entry = out[e - begin];
    entry = BaseEntry16{};
    for (std::size_t l = 0; l < n; ++l) {
      Vec2<double> px;
      if (projectExact(sensor, pose, landmarks[l].position, &px) == Visibility::kSeen &&
          px.x() >= 0 && px.y() >= 0 && px.x() <= sensor.params().width - 1 &&
          px.y() <= sensor.params().height - 1)
        quantizePoint(px.x(), px.y(), &entry.p[l]);
    }
  }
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
