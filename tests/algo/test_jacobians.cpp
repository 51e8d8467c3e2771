// Analytic Jacobians of the virtual-point model against central differences.
#include <gtest/gtest.h>

#include "model_fixtures.hpp"
#include "syclop/algo/virtual_model.hpp"

namespace syclop {
namespace {

constexpr int kSamples = 1000;
constexpr double kMaxRelError = 1e-6;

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

Vec2<double> pixelOf(const SensorModel<double>& m, const Pose<double>& pose,
                     const Vec3<double>& pw) {
  Vec2<double> px;
  EXPECT_EQ(projectVirtual(m, PoseTransform<double>(pose), pw, &px), Visibility::kSeen);
  return px;
}

// Property: over 1,000 random poses and seen points (fixed seed), the analytic Jacobians with
// respect to the world point, the 6 pose parameters and the 10 sensor parameters match central
// differences to a relative error below 1e-6.
TEST(Jacobians, MatchCentralDifferences) {
  std::mt19937 rng(20261212);
  const SensorParams<double> sp = test::paperSensor();
  const SensorModel<double> model(sp);
  double worstPoint = 0, worstPose = 0, worstSensor = 0;
  int done = 0;
  while (done < kSamples) {
    const Pose<double> pose = test::randomPose(rng);
    const PoseTransform<double> tf(pose);
    const Vec3<double> pw = test::randomSeenPoint(model, tf, rng);
    Vec2<double> px;
    Mat<double, 2, 3> jPoint;
    Mat<double, 2, 6> jPose;
    Mat<double, 2, kSensorParams> jSensor;
    if (projectVirtual(model, tf, pw, &px, &jPoint, &jPose, &jSensor) != Visibility::kSeen)
      continue;  // seen by the exact model only, at the very edge of the mirror
    ++done;

    Mat<double, 2, 3> nPoint;
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-3;  // mm
      Vec3<double> a = pw, b = pw;
      a[k] += h, b[k] -= h;
      nPoint.col(k) = (pixelOf(model, pose, a) - pixelOf(model, pose, b)) / (2 * h);
    }
    Mat<double, 2, 6> nPose;
    for (int k = 0; k < 6; ++k) {
      const double h = k < 3 ? 1e-3 : 1e-6;  // mm, rad
      Mat<double, 6, 1> a = pose.toVector(), b = a;
      a[k] += h, b[k] -= h;
      nPose.col(k) = (pixelOf(model, Pose<double>::fromVector(a), pw) -
                      pixelOf(model, Pose<double>::fromVector(b), pw)) /
                     (2 * h);
    }
    // The pixel is linear in k1, so its step can be large enough to stay clear of round-off.
    Mat<double, 2, kSensorParams> nSensor;
    const double steps[kSensorParams] = {1e-3, 1e-3, 1e-3, 1e-3, 1e-9,
                                         1e-6, 1e-6, 1e-4, 1e-4, 1e-4};
    for (int k = 0; k < kSensorParams; ++k) {
      SensorParams<double> a = sp, b = sp;
      Mat<double, kSensorParams, 1> va = sp.calibVector(), vb = va;
      va[k] += steps[k], vb[k] -= steps[k];
      a.setCalibVector(va), b.setCalibVector(vb);
      nSensor.col(k) =
          (pixelOf(SensorModel<double>(a), pose, pw) - pixelOf(SensorModel<double>(b), pose, pw)) /
          (2 * steps[k]);
    }
    worstPoint = std::max(worstPoint, relError(jPoint, nPoint));
    worstPose = std::max(worstPose, relError(jPose, nPose));
    worstSensor = std::max(worstSensor, relError(jSensor, nSensor));
  }
  std::printf("worst relative Jacobian error: point %.2e, pose %.2e, sensor %.2e\n", worstPoint,
              worstPose, worstSensor);
  EXPECT_LT(worstPoint, kMaxRelError);
  EXPECT_LT(worstPose, kMaxRelError);
  EXPECT_LT(worstSensor, kMaxRelError);
}

// Property: asking for Jacobians does not change the projected pixel.
TEST(Jacobians, DoNotChangeThePixel) {
  std::mt19937 rng(7);
  const SensorModel<double> model(test::paperSensor());
  for (int i = 0; i < 100; ++i) {
    const PoseTransform<double> tf(test::randomPose(rng));
    const Vec3<double> pw = test::randomSeenPoint(model, tf, rng);
    Vec2<double> a, b;
    Mat<double, 2, 6> j;
    const Visibility va = projectVirtual(model, tf, pw, &a);
    const Visibility vb = projectVirtual<double>(model, tf, pw, &b, nullptr, &j);
    ASSERT_EQ(va, vb);
    if (va == Visibility::kSeen) {
      EXPECT_EQ(a, b);
    }
  }
}

}  // namespace
}  // namespace syclop
