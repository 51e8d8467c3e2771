// The calibration solve on synthetic calibration points (exact projections of the box corners):
// exact recovery, covariance against the actual errors, outliers, observability, the
// virtual-point model's failure on an off-axis sensor, and the exact projection's sensor
// Jacobian against central differences.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>

#include "calib_fixture.hpp"
#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {
namespace {

using test::boxPattern;
using test::boxPoses;
using test::nominalSensor;
using test::trueSensor;

// Every interior corner of rows 4..10 (what the detector measures) that `sensor` sees from each
// pose, projected exactly, plus Gaussian noise of `noisePx` per coordinate. Start poses: yaw off
// by 2 degrees, the rest zero.
std::vector<CalibrationImage> syntheticImages(const SensorParams<double>& sensor, double noisePx,
                                              unsigned seed, int images = test::kCalibImages) {
  const SensorModel<double> m(sensor);
  const CalibrationPattern& pat = boxPattern();
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::vector<CalibrationImage> out;
  for (int k = 0; k < images; ++k) {
    const PoseTransform<double> tf(boxPoses()[size_t(k)]);
    CalibrationImage ci;
    for (int f = 0; f < int(pat.faces.size()); ++f)
      for (int c = 1; c < pat.columns; ++c)
        for (int r = 4; r <= 10; ++r) {
          CalibrationPoint p;
          p.box = pat.corner(f, c, r);
          p.face = f;
          p.column = c;
          p.row = r;
          Vec2<double> px;
          if (projectExactCone(m, tf.toCone(p.box), &px) != Visibility::kSeen) continue;
          p.pixel = p.initial = px + noisePx * Vec2<double>(g(rng), g(rng));
          ci.points.push_back(p);
        }
    ci.initialPose.r.z() = boxPoses()[size_t(k)].r.z() + degToRad(2.0);
    out.push_back(std::move(ci));
  }
  return out;
}

// Property: from noise-free exact points the joint solve returns the true sensor (1e-6 relative)
// and the true box poses (1e-6 mm, rad), with a residual below 1e-6 px, from the nominal sensor.
TEST(Calibrator, RecoversTheTrueSensorFromExactPoints) {
  const auto images = syntheticImages(trueSensor(), 0, 1);
  const CalibrationResult r = Calibrator(nominalSensor()).solve(images);
  ASSERT_TRUE(r.converged) << terminationName(r.termination);
  EXPECT_LT(r.rmsPx, 1e-6);
  const auto t = trueSensor().calibVector();
  const auto e = r.sensor.calibVector();
  for (int k = 0; k < kSensorParams; ++k)
    EXPECT_NEAR(e[k], t[k], 1e-6 * std::max(1e-3, std::abs(t[k])) + 1e-12) << "parameter " << k;
  for (int i = 0; i < test::kCalibImages; ++i)
    EXPECT_LT((r.images[size_t(i)].pose.toVector() - boxPoses()[size_t(i)].toVector()).norm(),
              1e-6);
  EXPECT_EQ(r.inliers, r.points);
}

// Property: with 0.05 px of noise the errors agree with the reported standard deviations
// (within 4 sigma for each parameter), the residual sigma is 0.05 px, and the joint solve has
// smaller sigmas than a single image.
TEST(Calibrator, CovarianceMatchesTheErrors) {
  const auto images = syntheticImages(trueSensor(), 0.05, 2);
  const Calibrator cal(nominalSensor());
  const CalibrationResult r = cal.solve(images);
  ASSERT_TRUE(r.converged);
  EXPECT_NEAR(r.sigmaPx, 0.05, 0.005);
  const auto t = trueSensor().calibVector();
  const auto e = r.sensor.calibVector();
  for (int k = 0; k < kSensorParams; ++k) {
    EXPECT_GT(r.sigma[k], 0);
    EXPECT_LT(std::abs(e[k] - t[k]), 4 * r.sigma[k]) << "parameter " << k;
  }
  const CalibrationResult one = cal.solve(std::span(images).subspan(0, 1));
  ASSERT_TRUE(one.converged);
  for (int k = 0; k < kSensorParams; ++k) EXPECT_LT(r.sigma[k], one.sigma[k]) << k;
}

// Property: ten points moved by 3 px (a wrong identification, a mark corner) are flagged as
// outliers and do not move the solution beyond 4 sigma.
TEST(Calibrator, RejectsOutliers) {
  auto images = syntheticImages(trueSensor(), 0.03, 3);
  std::mt19937 rng(4);
  for (int n = 0; n < 10; ++n) {
    auto& pts = images[size_t(n % test::kCalibImages)].points;
    pts[rng() % pts.size()].pixel += Vec2<double>(3, -2);
  }
  const CalibrationResult r = Calibrator(nominalSensor()).solve(images);
  ASSERT_TRUE(r.converged);
  EXPECT_EQ(r.points - r.inliers, 10);
  EXPECT_LT(r.rmsPx, 0.05);  // 0.03 px per coordinate: 0.042 px in norm
  const auto t = trueSensor().calibVector();
  const auto e = r.sensor.calibVector();
  for (int k = 0; k < kSensorParams; ++k)
    EXPECT_LT(std::abs(e[k] - t[k]), 4 * r.sigma[k]) << "parameter " << k;
}

// Property (gauge): with the camera's rotation about the cone axis fixed (SPEC §1), the sensor
// and one box pose per image have no null direction: the column-scaled normal matrix's
// reciprocal condition number stays far from round-off, for one image and for five, and its
// weakest direction is the known camera trade-off between the principal point, the tilt and
// the lateral offset (a rotation of the camera about its centre nearly shifts the image).
TEST(Calibrator, NoGaugeFreedomLeft) {
  for (int n : {1, test::kCalibImages}) {
    const auto images = syntheticImages(trueSensor(), 0.02, 5, n);
    const CalibrationResult r = Calibrator(nominalSensor()).solve(images);
    ASSERT_TRUE(r.converged);
    std::printf("%d image(s): reciprocal condition %.3g, weakest direction:", n,
                r.reciprocalCondition);
    const char* names[] = {"au", "av", "u0", "v0", "k1", "crx", "cry", "ctx", "cty", "ctz"};
    double camera = 0;
    for (int k = 0; k < kSensorParams; ++k) {
      std::printf(" %s %.2f", names[k], r.weakestDirection[size_t(k)]);
      if (k == kU0 || k == kV0 || k == kCrx || k == kCry || k == kCtx || k == kCty)
        camera += r.weakestDirection[size_t(k)] * r.weakestDirection[size_t(k)];
    }
    std::printf("\n");
    EXPECT_GT(r.reciprocalCondition, 1e-9);
    EXPECT_GT(camera, 0.8);
  }
}

// Property (why the exact model): the true sensor's centre is 3.5 mm off the cone axis; fitted
// to its exact projections, the virtual-point model of SPEC §3 leaves a residual the noise-free
// data do not have, and absorbs the model error into wrong parameters (u0 off by several px),
// while the exact model recovers the sensor.
TEST(Calibrator, VirtualModelCannotDescribeAnOffAxisSensor) {
  const SensorModel<double> m(trueSensor());
  std::printf("camera centre %.2f mm off the axis\n", m.camCentre().head<2>().norm());
  EXPECT_GT(m.camCentre().head<2>().norm(), 3.0);
  const auto images = syntheticImages(trueSensor(), 0, 6);
  CalibratorOptions vo;
  vo.model = ProjectionModel::kVirtual;
  vo.outlierPx = 1e9;  // keep every point: the model error is not an outlier
  const CalibrationResult v = Calibrator(nominalSensor(), vo).solve(images);
  const CalibrationResult e = Calibrator(nominalSensor()).solve(images);
  std::printf(
      "virtual-point model: RMS %.4f px, u0 error %.2f px, ctx error %.2f mm; exact: %.2g "
      "px\n",
      v.rmsPx, v.sensor.u0 - trueSensor().u0, v.sensor.ct.x() - trueSensor().ct.x(), e.rmsPx);
  EXPECT_GT(v.rmsPx, 0.05);
  EXPECT_GT(std::abs(v.sensor.u0 - trueSensor().u0) + std::abs(v.sensor.v0 - trueSensor().v0), 2);
  EXPECT_LT(e.rmsPx, 1e-6);
}

// Property: ExactCalibrationProjector gives projectExactCone's pixel and d(pixel)/d(P_C), and
// its sensor Jacobian (analytic intrinsic columns, differences for the extrinsic ones) matches
// central differences of projectExactCone with ten times smaller steps, to 1e-6 of each
// column's size (its largest norm), at every box corner the true sensor sees from the first
// pose.
TEST(Calibrator, ExactSensorJacobianMatchesDifferences) {
  const SensorParams<double>& s = trueSensor();
  const ExactCalibrationProjector projector(s);
  const SensorModel<double> m(s);
  const auto images = syntheticImages(s, 0, 8, 1);
  const PoseTransform<double> tf(boxPoses()[0]);
  // au av u0 v0 (px), k1 (1/px^2), crx cry (rad), ctx cty ctz (mm).
  const std::array<double, kSensorParams> step = {5e-3, 5e-3, 5e-3, 5e-3, 1e-11,
                                                  1e-6, 1e-6, 1e-4, 1e-4, 1e-4};
  std::array<double, kSensorParams> worst{}, size{};
  for (const CalibrationPoint& p : images[0].points) {
    const Vec3<double> pc = tf.toCone(p.box);
    Vec2<double> px, ref;
    Mat<double, 2, 3> jCone, jConeRef;
    Mat<double, 2, kSensorParams> jSensor;
    ASSERT_EQ(projector.project(pc, &px, &jCone, &jSensor), Visibility::kSeen);
    ASSERT_EQ(projectExactCone<double>(m, pc, &ref, nullptr, &jConeRef), Visibility::kSeen);
    EXPECT_LT((px - ref).norm(), 1e-9);
    EXPECT_LT((jCone - jConeRef).norm(), 1e-9 * jConeRef.norm());
    for (int k = 0; k < kSensorParams; ++k) {
      Mat<double, kSensorParams, 1> v = s.calibVector();
      SensorParams<double> sp = s;
      SensorParams<double> sm = s;
      v[k] += step[size_t(k)];
      sp.setCalibVector(v);
      v[k] -= 2 * step[size_t(k)];
      sm.setCalibVector(v);
      Vec2<double> pp, pm;
      ASSERT_EQ(projectExactCone(SensorModel<double>(sp), pc, &pp), Visibility::kSeen);
      ASSERT_EQ(projectExactCone(SensorModel<double>(sm), pc, &pm), Visibility::kSeen);
      const Vec2<double> d = (pp - pm) / (2 * step[size_t(k)]);
      worst[size_t(k)] = std::max(worst[size_t(k)], (jSensor.col(k) - d).norm());
      size[size_t(k)] = std::max(size[size_t(k)], d.norm());
    }
  }
  std::printf("worst error over %zu points, relative to the column's size:",
              images[0].points.size());
  for (int k = 0; k < kSensorParams; ++k) {
    std::printf(" %.1e", worst[size_t(k)] / size[size_t(k)]);
    EXPECT_LT(worst[size_t(k)], 1e-6 * size[size_t(k)]) << "parameter " << k;
  }
  std::printf("\n");
}

// Property: parameters marked fixed keep their nominal values.
TEST(Calibrator, FixedParametersStay) {
  const auto images = syntheticImages(trueSensor(), 0.02, 7, 2);
  CalibratorOptions o;
  o.fixed[kK1] = true;
  const CalibrationResult r = Calibrator(nominalSensor(), o).solve(images);
  ASSERT_TRUE(r.converged);
  EXPECT_EQ(r.sensor.k1, nominalSensor().k1);
  EXPECT_EQ(r.sigma[kK1], 0);
}

}  // namespace
}  // namespace syclop
