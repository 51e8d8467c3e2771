#include "syclop/algo/simulator/landmark_sight.hpp"

#include <cmath>

#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {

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
                    const Landmark& landmark, const SightOptions& o, Vec2<double>* pixel) {
  const PoseTransform<double> transform(pose);
  const Vec3<double> pc = transform.toCone(landmark.position);
  Vec2<double> px;
  Vec3<double> mirror;
  if (projectExactCone(sensor, pc, &px, &mirror) != Visibility::kSeen) return Sight::kOffMirror;

  // One square beside the centre, across the line of sight: its far edge's image must lie at
  // least minSquarePx from the centre's.
  const double square =
      landmark.squareWidthMm > 0 ? landmark.squareWidthMm : o.defaultSquareWidthMm;
  const Vec3<double> mirrorWorld = transform.pointToWorld(mirror);
  Vec3<double> across(-(landmark.position - mirrorWorld).y(), (landmark.position - mirrorWorld).x(),
                      0);
  if (across.norm() > 0) {
    across *= square / across.norm();
    Vec2<double> edge;
    if (projectExactCone(sensor, transform.toCone(landmark.position + across), &edge) !=
            Visibility::kSeen ||
        (edge - px).norm() < o.minSquarePx)
      return Sight::kTooSmall;
  }

  if (!bvh.empty()) {
    const Vec3<double> d = landmark.position - mirrorWorld;
    const double length = d.norm();
    if (length > o.standoffMm) {
      RayHit hit;
      const float tMax = float((length - o.standoffMm) / length);
      if (bvh.intersect(mirrorWorld.cast<float>(), d.cast<float>(), 0.0f, tMax, &hit))
        return Sight::kHidden;
    }
  }
  if (pixel != nullptr) *pixel = px;
  return Sight::kVisible;
}

std::function<bool(const Pose<double>&, const Landmark&, Vec2<double>*)> sceneSight(
    const SensorModel<double>& sensor, const Bvh& bvh, const SightOptions& options) {
  return [&sensor, &bvh, options](const Pose<double>& pose, const Landmark& l, Vec2<double>* px) {
    return landmarkSight(sensor, bvh, pose, l, options, px) == Sight::kVisible;
  };
}

}  // namespace syclop
