// Pinhole camera with one radial distortion coefficient (SPEC §3 steps 7-8), both directions.
#pragma once

#include "syclop/algo/sensor/sensor.hpp"

namespace syclop {

// Camera-frame point X_K (mm) to an observed pixel. Returns false when X_K.z <= 0.
// Optional Jacobians: d(pixel)/d(X_K) (2x3) and d(pixel)/d(au av u0 v0 k1) (2x5).
template <typename T>
bool projectPinhole(const SensorParams<T>& p, const Vec3<T>& xk, Vec2<T>* px,
                    Mat<T, 2, 3>* jPoint = nullptr, Mat<T, 2, 5>* jIntrinsics = nullptr);

// Observed pixel to the undistorted camera ray (x/z, y/z, 1). Returns false where the
// distortion cannot be inverted (beyond the turning point of r(1 + k1 r^2)).
template <typename T>
bool unprojectPinhole(const SensorParams<T>& p, const Vec2<T>& px, Vec3<T>* ray);

}  // namespace syclop
