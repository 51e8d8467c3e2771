// Exact reflection on the cone (SPEC §4): back-projection of a pixel and true forward projection.
#pragma once

#include "syclop/algo/core/pose.hpp"
#include "syclop/algo/sensor/sensor.hpp"
#include "syclop/algo/sensor/visibility.hpp"

namespace syclop {

// A reflected ray: where it leaves the mirror and its unit direction.
template <typename T>
struct Ray {
  Vec3<T> origin;
  Vec3<T> dir;
};

// Pixel to the ray reflected by the mirror, in the cone frame. Returns false when the camera
// ray misses the mirror (the image of the housing) or the distortion cannot be inverted.
template <typename T>
bool backProjectCone(const SensorModel<T>& m, const Vec2<T>& px, Ray<T>* ray);

// The same in the world frame.
template <typename T>
bool backProject(const SensorModel<T>& m, const PoseTransform<T>& pose, const Vec2<T>& px,
                 Ray<T>* ray);

// True forward projection of a cone-frame point: the mirror point obeying the reflection law,
// found by a one-dimensional solve over its azimuth (the tangent plane at azimuth phi always
// contains the apex, so mirroring the point in it and joining to the camera centre leaves one
// unknown), in a division-free form without trigonometric calls. mirrorPoint, if given,
// receives that point (cone frame, mm).
template <typename T>
Visibility projectExactCone(const SensorModel<T>& m, const Vec3<T>& pc, Vec2<T>* px,
                            Vec3<T>* mirrorPoint = nullptr);

// The same projection, optionally with d(pixel)/d(P_C) (2x3, written only when the result is
// Visibility::kSeen), for solvers: the Jacobian comes from implicit differentiation of the
// azimuth equation, dphi/dP = -(dg/dP) / (dg/dphi), chained through the mirror point X(phi, P)
// and the pinhole.
template <typename T>
Visibility projectExactCone(const SensorModel<T>& m, const Vec3<T>& pc, Vec2<T>* px,
                            Vec3<T>* mirrorPoint, Mat<T, 2, 3>* jCone);

template <typename T>
Visibility projectExact(const SensorModel<T>& m, const PoseTransform<T>& pose, const Vec3<T>& pw,
                        Vec2<T>* px);

// World point (mm) to observed pixel by true reflection, with optional Jacobians with respect to
// the world point (2x3) and the pose (2x6, x y z rx ry rz, radians), written only when the result
// is Visibility::kSeen. With both null it is the overload above.
template <typename T>
Visibility projectExact(const SensorModel<T>& m, const PoseTransform<T>& pose, const Vec3<T>& pw,
                        Vec2<T>* px, Mat<T, 2, 3>* jPoint, Mat<T, 2, kPoseParams>* jPose = nullptr);

}  // namespace syclop
