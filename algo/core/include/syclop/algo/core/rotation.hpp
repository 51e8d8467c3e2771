// Rotations from three angles, R = Rz(rz) * Ry(ry) * Rx(rx) (SPEC §1), and their derivatives.
#pragma once

#include <cmath>

#include "syclop/algo/core/types.hpp"

namespace syclop {

template <typename T>
Mat3<T> rotX(T a) {
  const T c = std::cos(a);
  const T s = std::sin(a);
  Mat3<T> m;
  m << 1, 0, 0, 0, c, -s, 0, s, c;
  return m;
}
template <typename T>
Mat3<T> rotY(T a) {
  const T c = std::cos(a);
  const T s = std::sin(a);
  Mat3<T> m;
  m << c, 0, s, 0, 1, 0, -s, 0, c;
  return m;
}
template <typename T>
Mat3<T> rotZ(T a) {
  const T c = std::cos(a);
  const T s = std::sin(a);
  Mat3<T> m;
  m << c, -s, 0, s, c, 0, 0, 0, 1;
  return m;
}

// d/da of the elementary rotations above.
template <typename T>
Mat3<T> rotXDot(T a) {
  const T c = std::cos(a);
  const T s = std::sin(a);
  Mat3<T> m;
  m << 0, 0, 0, 0, -s, -c, 0, c, -s;
  return m;
}
template <typename T>
Mat3<T> rotYDot(T a) {
  const T c = std::cos(a);
  const T s = std::sin(a);
  Mat3<T> m;
  m << -s, 0, c, 0, 0, 0, -c, 0, -s;
  return m;
}
template <typename T>
Mat3<T> rotZDot(T a) {
  const T c = std::cos(a);
  const T s = std::sin(a);
  Mat3<T> m;
  m << -s, -c, 0, c, -s, 0, 0, 0, 0;
  return m;
}

// Angles in radians; x is applied first.
template <typename T>
Mat3<T> rotationXYZ(T rx, T ry, T rz) {
  return rotZ(rz) * rotY(ry) * rotX(rx);
}

// The angles (rx, ry, rz) of a rotation r = Rz Ry Rx, the inverse of rotationXYZ for
// |ry| < pi/2: r(2,0) = -sin ry, r(2,1) / r(2,2) = tan rx, r(1,0) / r(0,0) = tan rz.
template <typename T>
Vec3<T> anglesXYZ(const Mat3<T>& r) {
  using std::asin, std::atan2;
  return {atan2(r(2, 1), r(2, 2)), asin(-r(2, 0)), atan2(r(1, 0), r(0, 0))};
}

}  // namespace syclop
