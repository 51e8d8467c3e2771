// The calibration issue's accuracy targets, end to end on rendered images: five images of the
// box (exact physics, 4 x 4 supersampling, blur 0.7 px, noise 2 grey levels, fixed seeds) taken
// by a sensor perturbed from the nominal one by realistic amounts, calibrated from the nominal.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "calib_fixture.hpp"

namespace syclop {
namespace {

using test::nominalSensor;
using test::trueSensor;

const char* const kNames[kSensorParams] = {"au",  "av",  "u0",  "v0",  "k1",
                                           "crx", "cry", "ctx", "cty", "ctz"};

// Error of each parameter in the units of the targets: au, av, k1 in % of the truth; angles in
// degrees; the rest in px or mm.
Mat<double, kSensorParams, 1> errors(const Mat<double, kSensorParams, 1>& v) {
  const auto t = trueSensor().calibVector();
  Mat<double, kSensorParams, 1> e = v - t;
  for (int k : {int(kAu), int(kAv), int(kK1)}) e[k] *= 100 / t[k];
  for (int k : {int(kCrx), int(kCry)}) e[k] = radToDeg(e[k]);
  return e;
}

// The calibration issue's targets.
void expectTargets(const Mat<double, kSensorParams, 1>& e, const char* what) {
  EXPECT_LT(std::abs(e[kAu]), 0.2) << what;    // %
  EXPECT_LT(std::abs(e[kAv]), 0.2) << what;    // %
  EXPECT_LT(std::abs(e[kU0]), 0.5) << what;    // px
  EXPECT_LT(std::abs(e[kV0]), 0.5) << what;    // px
  EXPECT_LT(std::abs(e[kCtz]), 1.0) << what;   // mm
  EXPECT_LT(std::abs(e[kCrx]), 0.05) << what;  // degrees
  EXPECT_LT(std::abs(e[kCry]), 0.05) << what;  // degrees
}

// Regression limits of the joint solution on these images, about twice the errors measured
// (docs/calibration.md's table: au -0.017 %, av -0.017 %, u0 +0.29 px, v0 -0.17 px, k1 +0.19 %,
// crx -0.009 deg, cry -0.017 deg, ctx -0.061 mm, cty +0.039 mm, ctz -0.074 mm), every parameter
// included: a change that costs accuracy fails here long before the targets. u0 stays at its
// target (0.5 px is below twice 0.29 px).
void expectMeasured(const Mat<double, kSensorParams, 1>& e) {
  constexpr double kLimit[kSensorParams] = {0.035, 0.035, 0.5,   0.35, 0.4,
                                            0.02,  0.035, 0.125, 0.08, 0.15};
  for (int k = 0; k < kSensorParams; ++k)
    EXPECT_LT(std::abs(e[k]), kLimit[k]) << kNames[k] << " (joint, against the true sensor)";
}

// The reprojection RMS (px) of the points with `sensor` held fixed and only the box poses solved.
double rmsWithSensorFixed(const SensorParams<double>& sensor,
                          const std::vector<CalibrationImage>& images) {
  CalibratorOptions o;
  o.fixed.fill(true);
  const CalibrationResult r = Calibrator(sensor, o).solve(images);
  EXPECT_TRUE(r.converged) << terminationName(r.termination);
  return r.rmsPx;
}

// Property: the joint solution (the one `syclop calibrate` writes) recovers au, av within
// 0.2 %, u0, v0 within 0.5 px, ctz within 1 mm, crx, cry within 0.05 degree, with a
// reprojection RMS of at most 0.15 px (the targets), and every parameter and the RMS
// within about twice what it measures today; every image converges alone too, and the table
// of per-image mean and spread (the paper's Table 2) is printed beside it. The calibrated
// sensor reprojects the points better than the nominal one, and as well as the true one.
TEST(CalibrationAccuracy, FiveRenderedImages) {
  const PatternDetector det(test::boxPattern(), nominalSensor());
  const auto images = test::detectAll(det, test::trueImages());
  ASSERT_EQ(int(images.size()), test::kCalibImages);
  const CalibrationStudy st = calibrateStudy(Calibrator(nominalSensor()), images);
  const CalibrationResult& j = st.joint;
  ASSERT_TRUE(j.converged) << terminationName(j.termination);
  EXPECT_EQ(st.averaged, test::kCalibImages);

  const auto ej = errors(j.sensor.calibVector());
  const auto em = errors(st.mean);
  const auto en = errors(nominalSensor().calibVector());
  std::printf("%-4s %12s %10s %10s %12s %10s %10s\n", "", "joint", "error", "sigma", "image mean",
              "error", "nominal");
  for (int k = 0; k < kSensorParams; ++k) {
    const double scale = (k == kCrx || k == kCry) ? radToDeg(1.0) : 1;
    std::printf("%-4s %12.6g %10.4g %10.4g %12.6g %10.4g %10.4g\n", kNames[k],
                j.sensor.calibVector()[k] * scale, ej[k], j.sigma[k] * scale, st.mean[k] * scale,
                em[k], en[k]);
  }
  std::printf("(errors: au, av, k1 in %%; crx, cry in degrees; others px or mm)\n");
  std::printf("joint: RMS %.4f px over %d points, %d iterations\n", j.rmsPx, j.inliers,
              j.iterations);
  for (const CalibrationResult& r : st.perImage)
    std::printf("  alone: RMS %.4f px, au %.3f %%, u0 %.3f px, v0 %.3f px, ctz %.3f mm\n", r.rmsPx,
                errors(r.sensor.calibVector())[kAu], errors(r.sensor.calibVector())[kU0],
                errors(r.sensor.calibVector())[kV0], errors(r.sensor.calibVector())[kCtz]);
  expectTargets(ej, "joint");
  expectMeasured(ej);
  // sigma(v0), which decides the advice to grab more images (> 0.17 px): within 2x of the
  // measured 0.275 px (docs/calibration.md: 0.28 px) both ways.
  EXPECT_GT(j.sigma[kV0], 0.14);
  EXPECT_LT(j.sigma[kV0], 0.55);
  EXPECT_LE(j.rmsPx, 0.15);   // the target
  EXPECT_LE(j.rmsPx, 0.032);  // 2x the measured 0.0157 px (the README's 0.016)
  EXPECT_GE(j.inliers, 1700);
  for (const CalibrationResult& r : st.perImage) {
    EXPECT_TRUE(r.converged);
    EXPECT_LE(r.rmsPx, 0.15);
    EXPECT_LE(r.rmsPx, 0.034);  // 2x the worst measured, 0.0167 px
  }

  // Calibrating is worth it: the same points reproject far worse with the nominal sensor (its
  // box poses solved for), and no better with the true one than with the calibrated one.
  const double nominalRms = rmsWithSensorFixed(nominalSensor(), images);
  const double trueRms = rmsWithSensorFixed(trueSensor(), images);
  std::printf("reprojection RMS: nominal sensor %.4f px, true %.4f px, calibrated %.4f px\n",
              nominalRms, trueRms, j.rmsPx);
  EXPECT_GT(nominalRms, 2.0);  // half the measured 4.18 px
  EXPECT_LE(j.rmsPx, trueRms * 1.001);
}

}  // namespace
}  // namespace syclop
