// Pinhole + one-coefficient radial distortion (SPEC §3 steps 7-8) and its inverse (SPEC §4).
#include "syclop/algo/sensor/camera.hpp"

#include <limits>

namespace syclop {

template <typename T>
bool projectPinhole(const SensorParams<T>& p, const Vec3<T>& xk, Vec2<T>* px, Mat<T, 2, 3>* jPoint,
                    Mat<T, 2, 5>* jIntrinsics) {
  if (!(xk.z() > T(0))) return false;
  const T iz = T(1) / xk.z();
  const T xn = xk.x() * iz;
  const T yn = xk.y() * iz;
  // undistorted offsets from the principal point
  const T du = p.au * xn;
  const T dv = p.av * yn;
  const T r2 = du * du + dv * dv;
  const T f = T(1) + p.k1 * r2;
  *px << p.u0 + du * f, p.v0 + dv * f;
  if (jPoint == nullptr && jIntrinsics == nullptr) return true;

  // d(u, v)/d(du, dv) of u = u0 + du (1 + k1 r^2).
  Mat<T, 2, 2> jd;
  const T c = T(2) * p.k1 * du * dv;
  jd << f + T(2) * p.k1 * du * du, c, c, f + T(2) * p.k1 * dv * dv;
  if (jPoint != nullptr) {
    Mat<T, 2, 3> jn;
    jn << p.au * iz, T(0), -p.au * xn * iz, T(0), p.av * iz, -p.av * yn * iz;
    *jPoint = jd * jn;
  }
  if (jIntrinsics != nullptr) {
    jIntrinsics->col(0) = jd.col(0) * xn;
    jIntrinsics->col(1) = jd.col(1) * yn;
    jIntrinsics->col(2) << T(1), T(0);
    jIntrinsics->col(3) << T(0), T(1);
    jIntrinsics->col(4) << du * r2, dv * r2;
  }
  return true;
}

template <typename T>
bool unprojectPinhole(const SensorParams<T>& p, const Vec2<T>& px, Vec3<T>* ray) {
  const T du = px.x() - p.u0;
  const T dv = px.y() - p.v0;
  const T rd = std::sqrt(du * du + dv * dv);
  T scale = T(1);  // r_u / r_d
  if (rd > T(0) && p.k1 != T(0)) {
    // Newton on g(r) = r (1 + k1 r^2) - r_d from r = r_d; g is monotonic while 1 + 3 k1 r^2 > 0.
    T ru = rd;
    const T tol = T(16) * std::numeric_limits<T>::epsilon() * rd;
    bool converged = false;
    for (int it = 0; it < 50 && !converged; ++it) {
      const T slope = T(1) + T(3) * p.k1 * ru * ru;
      if (!(slope > T(0))) return false;
      const T step = (ru * (T(1) + p.k1 * ru * ru) - rd) / slope;
      ru -= step;
      converged = std::abs(step) <= tol;
    }
    if (!converged || !(ru > T(0)) || !(T(1) + T(3) * p.k1 * ru * ru > T(0))) return false;
    scale = ru / rd;
  }
  *ray << du * scale / p.au, dv * scale / p.av, T(1);
  return true;
}

template bool projectPinhole<double>(const SensorParams<double>&, const Vec3<double>&,
                                     Vec2<double>*, Mat<double, 2, 3>*, Mat<double, 2, 5>*);
template bool projectPinhole<float>(const SensorParams<float>&, const Vec3<float>&, Vec2<float>*,
                                    Mat<float, 2, 3>*, Mat<float, 2, 5>*);
template bool unprojectPinhole<double>(const SensorParams<double>&, const Vec2<double>&,
                                       Vec3<double>*);
template bool unprojectPinhole<float>(const SensorParams<float>&, const Vec2<float>&, Vec3<float>*);

}  // namespace syclop
