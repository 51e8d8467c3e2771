#include "syclop/algo/simulator/landmark_sight.hpp"

#include <cmath>

#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {

namespace {
// How far behind a target the sight line looks for its wall (mm).
constexpr double kWallDepthMm = 20;
}  // namespace

const char* sightName(Sight s) {
  switch (s) {
    case Sight::kVisible:
      return "visible";
    case Sight::kOffMirror:
      return "not on the mirror";
    case Sight::kTooSmall:
      return "too small";
    case Sight::kHidden:
      return "hidden";
  }
  return "?";
}

Sight landmarkSight(const SensorModel<double>& sensor, const Bvh& bvh, const Pose<double>& pose,
                    const Landmark& landmark, const SightOptions& o, Vec2<double>* pixel,
                    double* squarePx) {
  const PoseTransform<double> transform(pose);
  const Vec3<double> pc = transform.toCone(landmark.position);
  Vec2<double> px;
  Vec3<double> mirror;
  if (projectExactCone(sensor, pc, &px, &mirror) != Visibility::kSeen) return Sight::kOffMirror;

  const Vec3<double> mirrorWorld = transform.pointToWorld(mirror);
  const Vec3<double> d = landmark.position - mirrorWorld;
  const double length = d.norm();
  // The target's plane: what the sight line meets just beyond the landmark (the target on its
  // wall); without a scene, or missing it, a target facing the sensor.
  Vec3<double> normal(-d.x(), -d.y(), 0);
  if (!bvh.empty() && length > o.standoffMm) {
    RayHit hit;
    const float tMax = float((length - o.standoffMm) / length);
    if (bvh.intersect(mirrorWorld.cast<float>(), d.cast<float>(), 0.0f, tMax, &hit))
      return Sight::kHidden;
    const float tWall = float((length + o.standoffMm + kWallDepthMm) / length);
    if (bvh.intersect(mirrorWorld.cast<float>(), d.cast<float>(), tMax, tWall, &hit) &&
        hit.normal.squaredNorm() > 0)
      normal = hit.normal.cast<double>();
  }
  // One square beside the centre, along the wall: the image of its far edge must lie at least
  // minSquarePx from the centre's (a target seen obliquely shrinks along the wall). Up the wall
  // too for the size reported (the cone's image compresses elevation: a short square is still
  // found, but a smaller one less surely).
  const double width = landmark.squareWidthMm > 0 ? landmark.squareWidthMm : o.defaultSquareWidthMm;
  const double height =
      landmark.squareHeightMm > 0 ? landmark.squareHeightMm : o.defaultSquareHeightMm;
  Vec3<double> along(-normal.y(), normal.x(), 0);
  double smallest = INFINITY;
  if (along.norm() > 0) {
    const Vec3<double> edges[2] = {along * (width / along.norm()), Vec3<double>(0, 0, height)};
    for (int k = 0; k < 2; ++k) {
      Vec2<double> edge;
      const bool seen = projectExactCone(sensor, transform.toCone(landmark.position + edges[k]),
                                         &edge) == Visibility::kSeen;
      const double span = seen ? (edge - px).norm() : 0;
      if (k == 0 && span < o.minSquarePx) return Sight::kTooSmall;
      smallest = std::min(smallest, span);
    }
  }
  if (squarePx != nullptr) *squarePx = smallest;
  if (pixel != nullptr) *pixel = px;
  return Sight::kVisible;
}

std::function<bool(const Pose<double>&, const Landmark&, Vec2<double>*, double*)> sceneSight(
    const SensorModel<double>& sensor, const Bvh& bvh, const SightOptions& options) {
  return [&sensor, &bvh, options](const Pose<double>& pose, const Landmark& l, Vec2<double>* px,
                                  double* size) {
    return landmarkSight(sensor, bvh, pose, l, options, px, size) == Sight::kVisible;
  };
}

bool isFreeFloor(const Bvh& bvh, const Vec2<double>& at, double heightMm, double clearanceMm) {
  RayHit hit;
  const Vec3<float> base(float(at.x()), float(at.y()), 10.0f);
  if (bvh.intersect(base, Vec3<float>(0, 0, float(heightMm + 100)), 0.0f, 1.0f, &hit)) return false;
  for (const double z : {50.0, heightMm / 2, heightMm}) {
    const Vec3<float> o(float(at.x()), float(at.y()), float(z));
    for (int k = 0; k < 8; ++k) {
      const double a = k * kPi<double> / 4;
      const Vec3<float> d(float(clearanceMm * std::cos(a)), float(clearanceMm * std::sin(a)), 0);
      if (bvh.intersect(o, d, 0.0f, 1.0f, &hit)) return false;
    }
  }
  return true;
}

std::function<bool(const Vec2<double>&)> floorTest(const Bvh& bvh, double heightMm,
                                                   double clearanceMm) {
  return [&bvh, heightMm, clearanceMm](const Vec2<double>& at) {
    return bvh.empty() || isFreeFloor(bvh, at, heightMm, clearanceMm);
  };
}

}  // namespace syclop
