// Fixed-size Eigen aliases shared by the whole method.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace syclop {

template <typename T>
using Vec2 = Eigen::Matrix<T, 2, 1>;
template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;
template <typename T, int R, int C>
using Mat = Eigen::Matrix<T, R, C>;

template <typename T>
constexpr T kPi = T(3.14159265358979323846);

template <typename T>
constexpr T degToRad(T deg) {
  return deg * (kPi<T> / T(180));
}
template <typename T>
constexpr T radToDeg(T rad) {
  return rad * (T(180) / kPi<T>);
}

// An angle brought into [-pi, pi] radians, or [-180, 180] degrees: the difference of two headings.
// The IEEE remainder, exact for any finite input.
template <typename T>
T wrapAngle(T rad) {
  return std::remainder(rad, T(2) * kPi<T>);
}
template <typename T>
T wrapDegrees(T deg) {
  return std::remainder(deg, T(360));
}

}  // namespace syclop
