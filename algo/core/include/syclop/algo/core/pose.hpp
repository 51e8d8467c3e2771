// Pose of the cone (sensor) frame in the world, X_W = R * X_C + t (SPEC §1).
#pragma once

#include <array>

#include "syclop/algo/core/rotation.hpp"

namespace syclop {

// Parameter order everywhere (Jacobians, solvers, files): x y z (mm) rx ry rz (radians in code).
inline constexpr int kPoseParams = 6;

template <typename T>
struct Pose {
  Vec3<T> t = Vec3<T>::Zero();  // mm, world frame
  Vec3<T> r = Vec3<T>::Zero();  // rx, ry, rz, radians

  static Pose fromVector(const Mat<T, 6, 1>& p) {
    return {p.template head<3>(), p.template tail<3>()};
  }
  Mat<T, 6, 1> toVector() const {
    Mat<T, 6, 1> p;
    p << t, r;
    return p;
  }
  template <typename U>
  Pose<U> cast() const {
    return {t.template cast<U>(), r.template cast<U>()};
  }
};

// A pose with its rotation and the rotation's angle derivatives evaluated once, for projecting
// many points: toCone(P_W) = R^T (P_W - t).
template <typename T>
class PoseTransform {
 public:
  explicit PoseTransform(const Pose<T>& pose) : t_(pose.t) {
    const Mat3<T> rx = rotX(pose.r.x());
    const Mat3<T> ry = rotY(pose.r.y());
    const Mat3<T> rz = rotZ(pose.r.z());
    rot_ = rz * ry * rx;
    rotT_ = rot_.transpose();
    // R^T = Rx^T Ry^T Rz^T; differentiate one factor at a time.
    dRotT_[0] = rotXDot(pose.r.x()).transpose() * ry.transpose() * rz.transpose();
    dRotT_[1] = rx.transpose() * rotYDot(pose.r.y()).transpose() * rz.transpose();
    dRotT_[2] = rx.transpose() * ry.transpose() * rotZDot(pose.r.z()).transpose();
  }

  Vec3<T> toCone(const Vec3<T>& pw) const { return rotT_ * (pw - t_); }
  Vec3<T> pointToWorld(const Vec3<T>& pc) const { return rot_ * pc + t_; }
  Vec3<T> directionToWorld(const Vec3<T>& dc) const { return rot_ * dc; }

  // d(P_C)/d(pose), 3 x 6, pose order x y z rx ry rz.
  Mat<T, 3, 6> coneJacobianPose(const Vec3<T>& pw) const {
    Mat<T, 3, 6> j;
    const Vec3<T> d = pw - t_;
    j.template leftCols<3>() = -rotT_;
    for (int k = 0; k < 3; ++k) j.col(3 + k) = dRotT_[k] * d;
    return j;
  }
  const Mat3<T>& rotation() const { return rot_; }
  const Mat3<T>& rotationT() const { return rotT_; }  // d(P_C)/d(P_W)

 private:
  Vec3<T> t_;
  Mat3<T> rot_, rotT_;
  std::array<Mat3<T>, 3> dRotT_;
};

}  // namespace syclop
