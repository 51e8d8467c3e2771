// The exact reflection model: back-projection, true forward projection, and the gap between the
// exact and the virtual-point models.
#include <gtest/gtest.h>

#include "model_fixtures.hpp"
#include "syclop/algo/sensor/camera.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"

namespace syclop {
namespace {

// Visits the pixels of a regular grid (step in px) whose rays meet the mirror.
template <typename F>
void forEachMirrorPixel(const SensorModel<double>& m, const PoseTransform<double>& pose,
                        double step, F&& f) {
  for (double v = 0; v < m.params().height; v += step)
    for (double u = 0; u < m.params().width; u += step) {
      Ray<double> ray;
      if (backProject(m, pose, Vec2<double>(u, v), &ray)) f(Vec2<double>(u, v), ray);
    }
}

// Property: back-projecting a pixel, walking 1.5 m along the reflected ray and projecting that
// point exactly returns to the pixel within 1e-6 px, everywhere on the mirror, for the paper's
// sensor and for one whose camera centre is 3.5 mm off the axis.
TEST(ExactModel, BackProjectThenProjectIsIdentity) {
  SensorParams<double> offAxis = test::paperSensor();
  offAxis.ct.x() += 3.0;
  offAxis.ct.y() -= 1.8;
  std::mt19937 rng(3);
  for (const SensorParams<double>& sp : {test::paperSensor(), offAxis}) {
    const SensorModel<double> m(sp);
    const PoseTransform<double> pose(test::randomPose(rng));
    double worst = 0;
    int n = 0;
    forEachMirrorPixel(m, pose, 3.0, [&](const Vec2<double>& px, const Ray<double>& ray) {
      Vec2<double> back;
      ASSERT_EQ(projectExact(m, pose, Vec3<double>(ray.origin + 1500 * ray.dir), &back),
                Visibility::kSeen)
          << "pixel " << px.transpose();
      worst = std::max(worst, (back - px).norm());
      ++n;
    });
    EXPECT_GT(n, 15000);
    EXPECT_LT(worst, 1e-6);
  }
}

// Property: with the camera centre on the cone axis the virtual-point model is exact: both
// models agree within 1e-9 px (the README's figure; measured 7e-13 px, round-off, which a
// tighter limit would hold to one compiler's rounding) on 1,000 random seen points.
TEST(ExactModel, AgreesWithVirtualModelWhenCameraOnAxis) {
  const SensorModel<double> m(test::alignedSensor());
  std::mt19937 rng(11);
  double worst = 0;
  for (int done = 0; done < 1000;) {
    const PoseTransform<double> pose(test::randomPose(rng));
    const Vec3<double> pw = test::randomSeenPoint(m, pose, rng);
    Vec2<double> a, b;
    if (projectVirtual(m, pose, pw, &a) != Visibility::kSeen) continue;
    ASSERT_EQ(projectExact(m, pose, pw, &b), Visibility::kSeen);
    worst = std::max(worst, (a - b).norm());
    ++done;
  }
  std::printf("camera on the axis: models agree within %.2e px\n", worst);
  EXPECT_LT(worst, 1e-9);
}

// Measures the virtual-point model's error for the paper's (misaligned) sensor over the whole
// mirror at 0.3 to 3 m. SPEC §3 expects about 0.5 px at worst, largest near the image centre.
TEST(ExactModel, VirtualPointGapOfPaperSensor) {
  const SensorModel<double> m(test::paperSensor());
  const PoseTransform<double> pose(Pose<double>{});
  double worst = 0;
  double sum2 = 0;
  int n = 0;
  Vec2<double> worstPx;
  forEachMirrorPixel(m, pose, 2.0, [&](const Vec2<double>& px, const Ray<double>& ray) {
    for (double dist : {300.0, 1000.0, 3000.0}) {
      Vec2<double> v;
      if (projectVirtual(m, pose, Vec3<double>(ray.origin + dist * ray.dir), &v) !=
          Visibility::kSeen)
        continue;
      const double gap = (v - px).norm();
      sum2 += gap * gap, ++n;
      if (gap > worst) worst = gap, worstPx = px;
    }
  });
  std::printf(
      "virtual-point gap, paper sensor: max %.3f px at (%.0f, %.0f), RMS %.3f px, %d samples\n",
      worst, worstPx.x(), worstPx.y(), std::sqrt(sum2 / n), n);
  EXPECT_GT(worst, 0.3);  // within 2x of the measured 0.599 px (the README's 0.6) both ways
  EXPECT_LT(worst, 1.0);
}

// Property: the edge of the mirror disc found by back-projection is the image of the rim circle
// (R, H) through the camera, to 0.01 px in 72 directions, and its radius is about 265-270 px
// (SPEC §2 quotes ~269 px; the barrel distortion k1 takes a few pixels off the 270 px of the
// pinhole alone).
TEST(ExactModel, RimIsTheImageOfTheRimCircle) {
  const SensorModel<double> m(test::paperSensor());
  const SensorParams<double>& p = m.params();
  Vec2<double> centre;
  ASSERT_TRUE(projectPinhole(p, p.ct, &centre));  // the apex
  double minR = 1e9;
  double maxR = 0;
  for (int k = 0; k < 72; ++k) {
    const double a = k * 2 * kPi<double> / 72;
    Vec2<double> rim;
    ASSERT_TRUE(
        projectPinhole(p,
                       m.coneToCamera(Vec3<double>(p.mirrorRadius * std::cos(a),
                                                   p.mirrorRadius * std::sin(a), p.mirrorHeight)),
                       &rim));
    const Vec2<double> dir = (rim - centre).normalized();
    // the ray hits the mirror at lo and misses at hi
    double lo = 20;
    double hi = 400;
    Ray<double> ray;
    ASSERT_TRUE(backProjectCone(m, Vec2<double>(centre + lo * dir), &ray));
    for (int it = 0; it < 50; ++it) {
      const double mid = 0.5 * (lo + hi);
      (backProjectCone(m, Vec2<double>(centre + mid * dir), &ray) ? lo : hi) = mid;
    }
    EXPECT_NEAR(lo, (rim - centre).norm(), 0.01);
    minR = std::min(minR, lo);
    maxR = std::max(maxR, lo);
  }
  std::printf("rim radius %.2f..%.2f px\n", minR, maxR);
  EXPECT_GT(minR, 262);
  EXPECT_LT(maxR, 272);
}

// Property: undistortion inverts distortion to 1e-9 px across the frame.
TEST(Camera, UnprojectInvertsProject) {
  const SensorParams<double> p = test::paperSensor();
  for (double v = 0; v < p.height; v += 16)
    for (double u = 0; u < p.width; u += 16) {
      Vec3<double> ray;
      ASSERT_TRUE(unprojectPinhole(p, Vec2<double>(u, v), &ray));
      Vec2<double> px;
      ASSERT_TRUE(projectPinhole(p, Vec3<double>(ray * 250.0), &px));
      EXPECT_NEAR(px.x(), u, 1e-9);
      EXPECT_NEAR(px.y(), v, 1e-9);
    }
}

}  // namespace
}  // namespace syclop
