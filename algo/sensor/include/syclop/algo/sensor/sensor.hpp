// SYCLOP sensor parameters (SPEC §2) and the quantities derived from them once per sensor.
#pragma once

#include <cmath>
#include <optional>

#include "syclop/algo/core/rotation.hpp"

namespace syclop {

// Calibrated parameters, in the order used by calibration Jacobians and covariances.
enum SensorParam : int { kAu, kAv, kU0, kV0, kK1, kCrx, kCry, kCtx, kCty, kCtz, kSensorParams };

template <typename T>
struct SensorParams {
  // focal lengths, pixels
  T au = T(1015.75);
  T av = T(1011.16);
  // principal point, pixels
  T u0 = T(384.06);
  T v0 = T(287.79);
  T k1 = T(-2.292e-7);         // radial distortion, 1/pixel^2
  T crx = degToRad(T(0.200));  // camera-cone rotation, radians (rz fixed to 0)
  T cry = degToRad(T(0.503));
  Vec3<T> ct{T(1.814), T(-0.866), T(210.88)};  // apex in the camera frame, mm
  // mm
  T mirrorRadius = T(72);
  T mirrorHeight = T(60);
  // pixels
  int width = 768;
  int height = 576;

  Mat<T, kSensorParams, 1> calibVector() const {
    Mat<T, kSensorParams, 1> p;
    p << au, av, u0, v0, k1, crx, cry, ct.x(), ct.y(), ct.z();
    return p;
  }
  void setCalibVector(const Mat<T, kSensorParams, 1>& p) {
    au = p[kAu];
    av = p[kAv];
    u0 = p[kU0];
    v0 = p[kV0];
    k1 = p[kK1];
    crx = p[kCrx];
    cry = p[kCry];
    ct = p.template segment<3>(kCtx);
  }
  template <typename U>
  SensorParams<U> cast() const {
    SensorParams<U> o;
    o.au = U(au);
    o.av = U(av);
    o.u0 = U(u0);
    o.v0 = U(v0);
    o.k1 = U(k1);
    o.crx = U(crx);
    o.cry = U(cry);
    o.ct = ct.template cast<U>();
    o.mirrorRadius = U(mirrorRadius);
    o.mirrorHeight = U(mirrorHeight);
    o.width = width;
    o.height = height;
    return o;
  }
};

// What is wrong with a parameter set: the sensor-file key and why. Static strings, no heap.
struct SensorParamError {
  const char* key;
  const char* reason;
};

// Physical sanity of a parameter set; std::nullopt when usable.
std::optional<SensorParamError> validateSensorParams(const SensorParams<double>& p);

// A sensor ready to project: parameters plus the derived geometry used by every projection.
template <typename T>
class SensorModel {
 public:
  explicit SensorModel(const SensorParams<T>& p) : p_(p) {
    alpha_ = std::atan2(p.mirrorRadius, p.mirrorHeight);
    sinA_ = std::sin(alpha_);
    cosA_ = std::cos(alpha_);
    sin2A_ = std::sin(T(2) * alpha_);
    cos2A_ = std::cos(T(2) * alpha_);
    const Mat3<T> rx = rotX(p.crx);
    const Mat3<T> ry = rotY(p.cry);
    camRot_ = ry * rx;  // R(crx, cry, 0)
    dCamRot_[0] = ry * rotXDot(p.crx);
    dCamRot_[1] = rotYDot(p.cry) * rx;
    camCentre_ = -camRot_.transpose() * p.ct;
    camDepth_ = -camCentre_.z();
  }

  const SensorParams<T>& params() const { return p_; }
  T alpha() const { return alpha_; }  // mirror half-angle atan(R/H), radians
  T sinAlpha() const { return sinA_; }
  T cosAlpha() const { return cosA_; }
  T sin2Alpha() const { return sin2A_; }
  T cos2Alpha() const { return cos2A_; }
  const Mat3<T>& camRotation() const { return camRot_; }  // X_K = camRotation * X_C + ct
  const Mat3<T>& camRotationDot(int k) const { return dCamRot_[k]; }  // k: 0 = crx, 1 = cry
  const Vec3<T>& camCentre() const { return camCentre_; }  // optical centre in the cone frame, mm
  T camDepth() const { return camDepth_; }  // D of SPEC §3 step 5: centre's depth below the apex

  Vec3<T> coneToCamera(const Vec3<T>& xc) const { return camRot_ * xc + p_.ct; }

 private:
  SensorParams<T> p_;
  T alpha_, sinA_, cosA_, sin2A_, cos2A_;
  Mat3<T> camRot_;
  Mat3<T> dCamRot_[2];
  Vec3<T> camCentre_;
  T camDepth_;
};

}  // namespace syclop
