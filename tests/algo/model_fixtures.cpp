// Shared test inputs for the model tests.
#include "model_fixtures.hpp"

namespace syclop::test {

SensorParams<double> paperSensor() {
  return SensorParams<double>{};
}

SensorParams<double> alignedSensor() {
  SensorParams<double> p;
  p.crx = p.cry = 0;
  p.ct = Vec3<double>(0, 0, 210.88);
  return p;
}

Pose<double> randomPose(std::mt19937& rng) {
  std::uniform_real_distribution<double> x(500, 3000), y(300, 1700), z(400, 600),
      tilt(-degToRad(3.0), degToRad(3.0)), yaw(0, 2 * kPi<double>);
  Pose<double> p;
  p.t << x(rng), y(rng), z(rng);
  p.r << tilt(rng), tilt(rng), yaw(rng);
  return p;
}

Vec3<double> randomSeenPoint(const SensorModel<double>& m, const PoseTransform<double>& pose,
                             std::mt19937& rng, double minDist, double maxDist) {
  const SensorParams<double>& p = m.params();
  std::uniform_real_distribution<double> u(0, p.width - 1), v(0, p.height - 1),
      dist(minDist, maxDist);
  for (;;) {
    Ray<double> ray;
    if (!backProject(m, pose, Vec2<double>(u(rng), v(rng)), &ray)) continue;
    return ray.origin + dist(rng) * ray.dir;
  }
}

}  // namespace syclop::test
