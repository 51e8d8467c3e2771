// Conic fits of the curves: the paper's axis-aligned ellipse and the general conic, and their
// intersection with a line.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "syclop/algo/calibration/conic.hpp"

namespace syclop {
namespace {

std::vector<Vec2<double>> ellipseArc(const Vec2<double>& c, double rx, double ry, double rot,
                                     double from, double to, int n, double noise = 0,
                                     unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, noise > 0 ? noise : 1);
  std::vector<Vec2<double>> p;
  for (int k = 0; k < n; ++k) {
    const double t = from + (to - from) * k / (n - 1);
    const Vec2<double> e(rx * std::cos(t), ry * std::sin(t));
    const Vec2<double> q(std::cos(rot) * e.x() - std::sin(rot) * e.y(),
                         std::sin(rot) * e.x() + std::cos(rot) * e.y());
    p.push_back(c + q + (noise > 0 ? Vec2<double>(g(rng), g(rng)) : Vec2<double>::Zero()));
  }
  return p;
}

// Property: points of an axis-aligned ellipse arc (80 degrees of it) give back the paper's
// parameters cx, cy, Rx, Ry to 1e-6 px, with either fit.
TEST(Conic, AxisAlignedEllipseRecovered) {
  const Vec2<double> c(390, 285);
  const auto pts = ellipseArc(c, 180, 150, 0, 0.3, 0.3 + degToRad(80.0), 60);
  for (ConicKind kind : {ConicKind::kAxisAlignedEllipse, ConicKind::kGeneral}) {
    const auto fit = fitConic(pts, kind, Vec2<double>(384, 288));
    ASSERT_TRUE(fit);
    const auto e = fit->ellipse();
    if (kind == ConicKind::kAxisAlignedEllipse) {
      ASSERT_TRUE(e);
      EXPECT_NEAR(e->centre.x(), c.x(), 1e-6);
      EXPECT_NEAR(e->centre.y(), c.y(), 1e-6);
      EXPECT_NEAR(e->rx, 180, 1e-6);
      EXPECT_NEAR(e->ry, 150, 1e-6);
    }
    EXPECT_LT(conicRms(*fit, pts), 1e-8);
  }
}

// Property: for a rotated ellipse the general conic is exact while the axis-aligned ellipse is
// not (which is why the detector keeps whichever fits an arc better).
TEST(Conic, GeneralConicFitsRotatedEllipse) {
  const auto pts = ellipseArc({400, 280}, 200, 160, degToRad(25.0), -0.5, 0.9, 80);
  const auto el = fitConic(pts, ConicKind::kAxisAlignedEllipse, {384, 288});
  const auto ge = fitConic(pts, ConicKind::kGeneral, {384, 288});
  ASSERT_TRUE(el && ge);
  EXPECT_LT(conicRms(*ge, pts), 1e-8);
  EXPECT_GT(conicRms(*el, pts), 0.05);
  EXPECT_FALSE(ge->ellipse());  // B != 0: not the paper's form
}

// Property: with 0.05 px noise on 100 points the Sampson RMS of the fit is about the noise.
TEST(Conic, NoisyFitResidualIsTheNoise) {
  const auto pts = ellipseArc({384, 288}, 220, 215, 0.1, 1.0, 2.4, 100, 0.05, 7);
  const auto ge = fitConic(pts, ConicKind::kGeneral, {384, 288});
  ASSERT_TRUE(ge);
  const double rms = conicRms(*ge, pts);
  EXPECT_GT(rms, 0.03);
  EXPECT_LT(rms, 0.07);
}

// Property: a line through the inside meets the conic twice, at points on it; a line outside
// does not meet it.
TEST(Conic, LineIntersection) {
  const auto pts = ellipseArc({384, 288}, 200, 150, 0.3, 0, 6.2, 50);
  const auto ge = fitConic(pts, ConicKind::kGeneral, {380, 290});
  ASSERT_TRUE(ge);
  double t[2];
  const Vec2<double> p(384, 288), d = Vec2<double>(1, 0.4).normalized();
  ASSERT_EQ(intersectLine(*ge, p, d, t), 2);
  EXPECT_LT(t[0], 0);
  EXPECT_GT(t[1], 0);
  for (double s : t) EXPECT_NEAR(ge->value(p + s * d), 0, 1e-9);
  EXPECT_EQ(intersectLine(*ge, Vec2<double>(384, 0), Vec2<double>(1, 0), t), 0);
}

// Property: fewer than six points give no fit.
TEST(Conic, TooFewPointsRefused) {
  std::vector<Vec2<double>> few = {{1, 2}, {3, 4}, {5, 7}, {8, 2}, {9, 9}};
  EXPECT_FALSE(fitConic(few, ConicKind::kGeneral, {0, 0}));
  EXPECT_FALSE(fitConic(few, ConicKind::kAxisAlignedEllipse, {0, 0}));
}

}  // namespace
}  // namespace syclop
