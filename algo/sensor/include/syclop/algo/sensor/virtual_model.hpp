// The paper's virtual-point model (SPEC §3): forward projection with analytic Jacobians.
#pragma once

#include "syclop/algo/core/pose.hpp"
#include "syclop/algo/sensor/sensor.hpp"
#include "syclop/algo/sensor/visibility.hpp"

namespace syclop {

// Virtual point V_C of a cone-frame point P_C (SPEC §3 step 4), and optionally dV_C/dP_C.
// Requires rho = |P_C.xy| > 0.
template <typename T>
Vec3<T> virtualPoint(const SensorModel<T>& m, const Vec3<T>& pc, Mat3<T>* jac = nullptr);

// Cone-frame point (mm) to observed pixel. px and the Jacobians are written only when the
// result is Visibility::kSeen. jCone: d(pixel)/d(P_C); jSensor: d(pixel)/d(calibration
// parameters, order of SensorParam, angles in radians).
template <typename T>
Visibility projectVirtualCone(const SensorModel<T>& m, const Vec3<T>& pc, Vec2<T>* px,
                              Mat<T, 2, 3>* jCone = nullptr,
                              Mat<T, 2, kSensorParams>* jSensor = nullptr);

// World point (mm) seen from a pose to observed pixel, with optional Jacobians with respect to
// the world point (2x3), the pose (2x6, x y z rx ry rz, radians) and the sensor (2x10).
template <typename T>
Visibility projectVirtual(const SensorModel<T>& m, const PoseTransform<T>& pose, const Vec3<T>& pw,
                          Vec2<T>* px, Mat<T, 2, 3>* jPoint = nullptr,
                          Mat<T, 2, kPoseParams>* jPose = nullptr,
                          Mat<T, 2, kSensorParams>* jSensor = nullptr);

}  // namespace syclop
