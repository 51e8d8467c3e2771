// Analytic Jacobians of the virtual-point model against central differences.
#include <gtest/gtest.h>

#include "model_fixtures.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"

namespace syclop {
namespace {

constexpr int kSamples = 1000;
constexpr double kMaxRelError = 1e-6;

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
  double worstPoint = 0;
  double worstPose = 0;
  double worstSensor = 0;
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

    const auto pixelAt = [&](const Pose<double>& p, const Vec3<double>& w) {
      return pixelOf(model, p, w);
    };
    const Mat<double, 2, 3> nPoint = test::pointDifferences(pixelAt, pose, pw, 1e-3);
    const Mat<double, 2, 6> nPose = test::poseDifferences(pixelAt, pose, pw, 1e-3, 1e-6);
    // The pixel is linear in k1, so its step can be large enough to stay clear of round-off.
    Mat<double, 2, kSensorParams> nSensor;
    const double steps[kSensorParams] = {1e-3, 1e-3, 1e-3, 1e-3, 1e-9,
                                         1e-6, 1e-6, 1e-4, 1e-4, 1e-4};
    for (int k = 0; k < kSensorParams; ++k) {
      SensorParams<double> a = sp;
      SensorParams<double> b = sp;
      Mat<double, kSensorParams, 1> va = sp.calibVector(), vb = va;
      va[k] += steps[k];
      vb[k] -= steps[k];
      a.setCalibVector(va), b.setCalibVector(vb);
      nSensor.col(k) =
          (pixelOf(SensorModel<double>(a), pose, pw) - pixelOf(SensorModel<double>(b), pose, pw)) /
          (2 * steps[k]);
    }
    worstPoint = std::max(worstPoint, test::relError(jPoint, nPoint));
    worstPose = std::max(worstPose, test::relError(jPose, nPose));
    worstSensor = std::max(worstSensor, test::relError(jSensor, nSensor));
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
