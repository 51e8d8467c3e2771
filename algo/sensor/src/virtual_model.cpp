// Virtual-point model (SPEC §3) with analytic Jacobians; the chain is
// P_W -(pose)-> P_C -(reflection in the radial half-plane)-> V_C -(extrinsics)-> V_K -> pixel.
#include "syclop/algo/sensor/virtual_model.hpp"

#include "syclop/algo/sensor/camera.hpp"

namespace syclop {

// With e = (x, y, 0) / rho the radial unit vector, step 4 of SPEC §3 reads in 3-D
//   V = -cos2a (x, y, 0) + sin2a z e + (sin2a rho + cos2a z) z_hat.
template <typename T>
Vec3<T> virtualPoint(const SensorModel<T>& m, const Vec3<T>& pc, Mat3<T>* jac) {
  const T x = pc.x();
  const T y = pc.y();
  const T z = pc.z();
  const T rho = std::sqrt(x * x + y * y);
  const T ir = T(1) / rho;
  const T ex = x * ir;
  const T ey = y * ir;
  const T s2 = m.sin2Alpha();
  const T c2 = m.cos2Alpha();
  if (jac != nullptr) {
    const T ir3 = ir * ir * ir;
    const T sz = s2 * z * ir3;
    *jac << -c2 + sz * y * y, -sz * x * y, s2 * ex,  //
        -sz * x * y, -c2 + sz * x * x, s2 * ey,      //
        s2 * ex, s2 * ey, c2;
  }
  return {-c2 * x + s2 * z * ex, -c2 * y + s2 * z * ey, s2 * rho + c2 * z};
}

template <typename T>
Visibility projectVirtualCone(const SensorModel<T>& m, const Vec3<T>& pc, Vec2<T>* px,
                              Mat<T, 2, 3>* jCone, Mat<T, 2, kSensorParams>* jSensor) {
  const T sa = m.sinAlpha();
  const T ca = m.cosAlpha();
  const T rho = std::sqrt(pc.x() * pc.x() + pc.y() * pc.y());
  const T z = pc.z();
  // Step 3: in front of the generatrix, p . n > 0 with n = (cos a, -sin a).
  if (!(rho * ca - z * sa > T(0))) return Visibility::kBehindMirror;
  if (!(rho > T(0))) return Visibility::kOnAxis;

  // Step 5: the segment from the camera centre (0, -D) to the virtual point v meets the
  // generatrix s d at q = (0, -D) + lambda (v + (0, D)); q . n = 0 gives lambda, q_z the height.
  const T a = rho * sa + z * ca;
  const T vr = T(2) * a * sa - rho;
  const T vz = T(2) * a * ca - z;
  const T depth = m.camDepth();
  const T den = (vz + depth) * sa - vr * ca;
  if (den == T(0)) return Visibility::kOffMirror;
  const T lambda = depth * sa / den;
  const T height = -depth + lambda * (vz + depth);
  if (!(lambda > T(0) && lambda < T(1) && height > T(0) && height <= m.params().mirrorHeight))
    return Visibility::kOffMirror;

  Mat3<T> jV;
  const bool wantJac = jCone != nullptr || jSensor != nullptr;
  const Vec3<T> vc = virtualPoint(m, pc, wantJac ? &jV : nullptr);
  const Vec3<T> vk = m.coneToCamera(vc);
  Mat<T, 2, 3> jK;
  Mat<T, 2, 5> jIntr;
  if (!projectPinhole(m.params(), vk, px, wantJac ? &jK : nullptr,
                      jSensor != nullptr ? &jIntr : nullptr))
    return Visibility::kBehindCamera;

  if (jCone != nullptr) *jCone = jK * m.camRotation() * jV;
  if (jSensor != nullptr) {
    jSensor->template leftCols<5>() = jIntr;
    jSensor->col(kCrx) = jK * (m.camRotationDot(0) * vc);
    jSensor->col(kCry) = jK * (m.camRotationDot(1) * vc);
    jSensor->template rightCols<3>() = jK;  // d(V_K)/d(ct) = I
  }
  return Visibility::kSeen;
}

template <typename T>
Visibility projectVirtual(const SensorModel<T>& m, const PoseTransform<T>& pose, const Vec3<T>& pw,
                          Vec2<T>* px, Mat<T, 2, 3>* jPoint, Mat<T, 2, kPoseParams>* jPose,
                          Mat<T, 2, kSensorParams>* jSensor) {
  const Vec3<T> pc = pose.toCone(pw);
  Mat<T, 2, 3> jc;
  const bool wantCone = jPoint != nullptr || jPose != nullptr;
  const Visibility vis = projectVirtualCone(m, pc, px, wantCone ? &jc : nullptr, jSensor);
  if (vis != Visibility::kSeen) return vis;
  if (jPoint != nullptr) *jPoint = jc * pose.rotationT();
  if (jPose != nullptr) *jPose = jc * pose.coneJacobianPose(pw);
  return vis;
}

#define SYCLOP_INSTANTIATE(T)                                                                \
  template Vec3<T> virtualPoint<T>(const SensorModel<T>&, const Vec3<T>&, Mat3<T>*);         \
  template Visibility projectVirtualCone<T>(const SensorModel<T>&, const Vec3<T>&, Vec2<T>*, \
                                            Mat<T, 2, 3>*, Mat<T, 2, kSensorParams>*);       \
  template Visibility projectVirtual<T>(const SensorModel<T>&, const PoseTransform<T>&,      \
                                        const Vec3<T>&, Vec2<T>*, Mat<T, 2, 3>*,             \
                                        Mat<T, 2, kPoseParams>*, Mat<T, 2, kSensorParams>*);
SYCLOP_INSTANTIATE(double)
SYCLOP_INSTANTIATE(float)
#undef SYCLOP_INSTANTIATE

}  // namespace syclop
