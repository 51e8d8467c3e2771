// Shared test inputs for the model tests: sensors, random poses and points the sensor sees, and
// the central differences that analytic Jacobians are checked against.
#pragma once

#include <algorithm>
#include <random>

#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop::test {

// The paper's sensor (SPEC §2).
SensorParams<double> paperSensor();

// The same sensor with the camera centre on the cone axis and untilted.
SensorParams<double> alignedSensor();

// A pose over the paper's floor: x 500..3000, y 300..1700, z 400..600 mm, |rx|, |ry| <= 3 deg.
Pose<double> randomPose(std::mt19937& rng);

// A world point that the mirror shows from `pose`: a random pixel of the mirror disc, ray-traced
// exactly and carried `minDist`..`maxDist` mm along the reflected ray.
Vec3<double> randomSeenPoint(const SensorModel<double>& m, const PoseTransform<double>& pose,
                             std::mt19937& rng, double minDist = 300, double maxDist = 3000);

// Relative error of an analytic Jacobian block against its numerical twin, column by column,
// each column measured against the block's scale so that a column near zero is not amplified.
template <int C>
double relError(const Mat<double, 2, C>& analytic, const Mat<double, 2, C>& numeric) {
  double worst = 0;
  for (int c = 0; c < C; ++c) {
    const double scale = std::max(numeric.col(c).norm(), 1e-9 * numeric.norm());
    worst = std::max(worst, (analytic.col(c) - numeric.col(c)).norm() / scale);
  }
  return worst;
}

// Central differences of pixelOf(pose, world point) with respect to the world point (steps of
// h mm) and to the pose (x y z in steps of hMm, rx ry rz in steps of hRad).
template <class PixelOf>
Mat<double, 2, 3> pointDifferences(PixelOf&& pixelOf, const Pose<double>& pose,
                                   const Vec3<double>& pw, double h) {
  Mat<double, 2, 3> n;
  for (int k = 0; k < 3; ++k) {
    Vec3<double> a = pw;
    Vec3<double> b = pw;
    a[k] += h;
    b[k] -= h;
    n.col(k) = (pixelOf(pose, a) - pixelOf(pose, b)) / (2 * h);
  }
  return n;
}

template <class PixelOf>
Mat<double, 2, 6> poseDifferences(PixelOf&& pixelOf, const Pose<double>& pose,
                                  const Vec3<double>& pw, double hMm, double hRad) {
  Mat<double, 2, 6> n;
  for (int k = 0; k < 6; ++k) {
    const double h = k < 3 ? hMm : hRad;
    Mat<double, 6, 1> a = pose.toVector(), b = a;
    a[k] += h;
    b[k] -= h;
    n.col(k) =
        (pixelOf(Pose<double>::fromVector(a), pw) - pixelOf(Pose<double>::fromVector(b), pw)) /
        (2 * h);
  }
  return n;
}

}  // namespace syclop::test
