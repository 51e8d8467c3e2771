// Calibration points on rendered images of the calibration box: every point identified with its
// own 3-D corner, sub-pixel accuracy, any box yaw, and images without the pattern refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "calib_fixture.hpp"
#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {
namespace {

using test::boxPattern;
using test::nominalSensor;
using test::trueSensor;

struct Accuracy {
  int points = 0;
  int wrong = 0;
  double refinedRms = 0;
  double initialRms = 0;
};

// Compares the detected points with the true projections of their corners.
Accuracy measure(const PatternDetection& d, const SensorParams<double>& sensor,
                 const Pose<double>& pose) {
  const SensorModel<double> m(sensor);
  const PoseTransform<double> tf(pose);
  Accuracy a;
  double s1 = 0;
  double s0 = 0;
  for (const CalibrationPoint& p : d.points) {
    Vec2<double> px;
    const bool seen = projectExactCone(m, tf.toCone(p.box), &px) == Visibility::kSeen;
    if (!seen || (px - p.pixel).norm() > 0.5) {
      ++a.wrong;
      continue;
    }
    ++a.points;
    s1 += (px - p.pixel).squaredNorm();
    s0 += (px - p.initial).squaredNorm();
  }
  a.refinedRms = a.points ? std::sqrt(s1 / a.points) : 0;
  a.initialRms = a.points ? std::sqrt(s0 / a.points) : 0;
  return a;
}

// Property: on each of the five images of the perturbed sensor (whose radial lines do not quite
// meet, its centre being 3.5 mm off the axis), all 92 vertical edges are found and named, at
// least 340 corners are found, every one of them is its own corner (within 0.5 px of that
// corner's true projection), and the refined points are within 0.03 px RMS (the line-conic
// intersections within 0.3 px).
TEST(PatternDetector, IdentifiesEveryPoint) {
  const PatternDetector det(boxPattern(), nominalSensor());
  for (int k = 0; k < test::kCalibImages; ++k) {
    const PatternDetection d = det.detect(test::trueImage(k).view());
    ASSERT_TRUE(d.found) << "image " << k << ": " << d.failure;
    int named = 0;
    for (int g : d.lineEdge) named += g >= 0;
    EXPECT_EQ(named, boxPattern().verticalEdges()) << "image " << k;
    const Accuracy a = measure(d, trueSensor(), test::boxPoses()[size_t(k)]);
    std::printf("image %d: %d points (%d wrong), refined RMS %.4f px, intersections %.3f px\n", k,
                a.points, a.wrong, a.refinedRms, a.initialRms);
    EXPECT_EQ(a.wrong, 0) << "image " << k;
    EXPECT_GE(a.points, 340) << "image " << k;
    EXPECT_LT(a.refinedRms, 0.03) << "image " << k;
    EXPECT_LT(a.initialRms, 0.3) << "image " << k;
    // The mark gives the box yaw to a few degrees (the pose's other parameters shift it).
    EXPECT_LT(std::abs(radToDeg(d.yaw - test::boxPoses()[size_t(k)].r.z())), 4.0);
  }
}

// Property (the measurement behind keeping, per arc, the better of the two conic fits): the
// paper's axis-aligned ellipse, the general conic and the per-arc better fit, each used for the
// intersections and the curves' bend; the better fit is never worse than either by more than
// 5 %.
TEST(PatternDetector, EllipseOrGeneralConic) {
  const Image& img = test::trueImage(0);
  double rms[3];
  const char* names[3] = {"better fit", "axis-aligned ellipse", "general conic"};
  for (int c = 0; c < 3; ++c) {
    PatternDetectorOptions o;
    o.conic = ConicChoice(c);
    const PatternDetection d = PatternDetector(boxPattern(), nominalSensor(), o).detect(img.view());
    ASSERT_TRUE(d.found);
    const Accuracy a = measure(d, trueSensor(), test::boxPoses()[0]);
    double el = 0;
    double ge = 0;
    int general = 0;
    for (const DetectedArc& arc : d.arcs)
      el += arc.ellipseRms * arc.ellipseRms, ge += arc.generalRms * arc.generalRms,
          general += arc.generalKept;
    std::printf(
        "%-21s: arcs %zu (general kept %d), arc RMS ellipse %.3f general %.3f px; "
        "points %d, intersections %.3f px, refined %.4f px\n",
        names[c], d.arcs.size(), general, std::sqrt(el / d.arcs.size()),
        std::sqrt(ge / d.arcs.size()), a.points, a.initialRms, a.refinedRms);
    rms[c] = a.refinedRms;
  }
  EXPECT_LE(rms[0], 1.05 * std::min(rms[1], rms[2]));
}

// Property: the mark names the columns whatever the box's yaw: at 40 and -130 degrees every
// point is still its own corner.
TEST(PatternDetector, AnyBoxYaw) {
  const PatternDetector det(boxPattern(), nominalSensor());
  for (double yaw : {40.0, -130.0}) {
    Pose<double> pose = test::boxPoses()[1];
    pose.r.z() = degToRad(yaw);
    const Image img = test::renderBox(trueSensor(), pose, 7);
    const PatternDetection d = det.detect(img.view());
    ASSERT_TRUE(d.found) << d.failure;
    const Accuracy a = measure(d, trueSensor(), pose);
    EXPECT_EQ(a.wrong, 0) << yaw;
    EXPECT_GE(a.points, 300) << yaw;
    EXPECT_LT(std::abs(std::remainder(radToDeg(d.yaw) - yaw, 360.0)), 4.0);
  }
}

// Property: images without the pattern are refused with a reason: a black frame, noise, and the
// box with the reference mark's disc painted over (columns cannot be named).
TEST(PatternDetector, NoPatternNoPoints) {
  const PatternDetector det(boxPattern(), nominalSensor());
  const Image black(768, 576, 0);
  PatternDetection d = det.detect(black.view());
  EXPECT_FALSE(d.found);
  EXPECT_FALSE(d.failure.empty());
  Image noise(768, 576);
  std::uint32_t s = 12345;
  for (int j = 0; j < 576; ++j)
    for (int i = 0; i < 768; ++i)
      noise.at(i, j) = std::uint8_t((s = s * 1664525u + 1013904223u) >> 24);
  d = det.detect(noise.view());
  EXPECT_FALSE(d.found);
  // Paint the mark's black square over its disc (the disc is long radially, narrow across).
  Image masked = test::trueImage(0);
  const PatternDetection ref = det.detect(masked.view());
  ASSERT_TRUE(ref.found);
  const Vec2<double> er = (ref.markPixel - ref.centre).normalized(), et(-er.y(), er.x());
  for (int j = 0; j < 576; ++j)
    for (int i = 0; i < 768; ++i) {
      const Vec2<double> d = Vec2<double>(i, j) - ref.markPixel;
      if (std::abs(d.dot(er)) < 11 && std::abs(d.dot(et)) < 3.5) masked.at(i, j) = 15;
    }
  d = det.detect(masked.view());
  EXPECT_FALSE(d.found);
  EXPECT_NE(d.failure.find("mark"), std::string::npos) << d.failure;
  const Image small(100, 100, 0);
  EXPECT_FALSE(det.detect(small.view()).found);
}

}  // namespace
}  // namespace syclop
