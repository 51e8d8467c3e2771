// The range rule for a target's square size: the exact model's pixel span of a square edge.
#include "target_size.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop::cli {

namespace {

constexpr int kAzimuths = 36;

// The pixel distance between the images of two world points; 0 when either is not seen, so an
// unseen square never passes the rule.
double pixelSpan(const SensorModel<double>& sensor, const PoseTransform<double>& pose,
                 const Vec3<double>& a, const Vec3<double>& b) {
  Vec2<double> pa;
  Vec2<double> pb;
  if (projectExact(sensor, pose, a, &pa) != Visibility::kSeen) return 0;
  if (projectExact(sensor, pose, b, &pb) != Visibility::kSeen) return 0;
  return (pa - pb).norm();
}

// The smallest whole-mm size s in 1..limit with span(s) >= kMinSquarePx: doubling to bracket
// it, then bisection (the span grows with the size while the square stays in view). 0 if none.
double smallestSize(const std::function<double(double)>& span, double limit) {
  double hi = 1;
  while (span(hi) < kMinSquarePx) {
    if (hi >= limit) return 0;
    hi = std::min(2 * hi, limit);
  }
  double lo = 0;
  while (hi - lo > 1) {
    const double mid = std::floor((lo + hi) / 2);
    if (span(mid) >= kMinSquarePx)
      hi = mid;
    else
      lo = mid;
  }
  return hi;
}

}  // namespace

Result<SquareSize> squareSizeForRange(const SensorModel<double>& sensor, const RangeRule& rule,
                                      const Landmark& landmark) {
  Pose<double> upright;
  upright.t = Vec3<double>(0, 0, rule.sensorHeightMm);
  const PoseTransform<double> pose(upright);
  const double z = landmark.position.z();
  const std::string where = "landmark " + std::to_string(landmark.id) + " (height " +
                            std::to_string(int(std::lround(z))) + " mm) at " +
                            std::to_string(int(std::lround(rule.maxRangeMm))) + " mm";
  // The worst span over the azimuths of a square edge of `size` from the landmark point at the
  // range, both ways along the wall (horizontal) or both ways up and down (vertical).
  const auto worstSpan = [&](double size, bool vertical) {
    double worst = INFINITY;
    for (int k = 0; k < kAzimuths; ++k) {
      const double phi = 2 * M_PI * k / kAzimuths;
      const Vec3<double> radial(std::cos(phi), std::sin(phi), 0);
      const Vec3<double> along =
          vertical ? Vec3<double>(0, 0, 1) : Vec3<double>(-radial.y(), radial.x(), 0);
      const Vec3<double> corner = rule.maxRangeMm * radial + Vec3<double>(0, 0, z);
      worst = std::min(worst, pixelSpan(sensor, pose, corner, corner + size * along));
      worst = std::min(worst, pixelSpan(sensor, pose, corner, corner - size * along));
    }
    return worst;
  };
  Vec2<double> px;
  if (projectExact(sensor, pose, Vec3<double>(rule.maxRangeMm, 0, z), &px) != Visibility::kSeen)
    return Error{where + ": the mirror does not show it, no square size helps"};
  SquareSize size;
  size.widthMm = smallestSize([&](double w) { return worstSpan(w, false); }, rule.maxRangeMm);
  size.heightMm = smallestSize([&](double h) { return worstSpan(h, true); }, rule.maxRangeMm);
  if (size.widthMm == 0 || size.heightMm == 0)
    return Error{where + ": no square up to the range itself spans " +
                 std::to_string(int(kMinSquarePx)) + " px"};
  return size;
}

}  // namespace syclop::cli
