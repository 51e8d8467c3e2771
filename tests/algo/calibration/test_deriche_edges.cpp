// Canny-Deriche edges: the filters' normalisation, sub-pixel accuracy on straight edges at any
// angle and offset, and hysteresis.
#include <gtest/gtest.h>

#include <cmath>

#include "syclop/algo/calibration/deriche_edges.hpp"
#include "synthetic_image.hpp"

namespace syclop {
namespace {

// Property: the smoothing filter keeps a constant image constant and the derivative filter
// returns the slope of a ramp (grey levels per pixel), in both directions, 12 px from the borders.
TEST(DericheEdges, FiltersAreNormalised) {
  Image ramp(64, 48);
  for (int j = 0; j < 48; ++j)
    for (int i = 0; i < 64; ++i) ramp.at(i, j) = std::uint8_t(20 + i + 2 * j);
  for (double alpha : {1.0, 2.5}) {
    const GradientImage g = dericheGradient(ramp.view(), alpha);
    for (int j = 12; j < 36; ++j)
      for (int i = 12; i < 52; ++i) {
        EXPECT_NEAR(g.gx[size_t(j) * 64 + i], 1.0, 1e-3) << "alpha " << alpha;
        EXPECT_NEAR(g.gy[size_t(j) * 64 + i], 2.0, 1e-3) << "alpha " << alpha;
      }
  }
  Image flat(32, 32, 90);
  const GradientImage g = dericheGradient(flat.view(), 2.5);
  for (size_t k = 0; k < g.gx.size(); ++k) {
    EXPECT_NEAR(g.gx[k], 0.0, 1e-3);
    EXPECT_NEAR(g.gy[k], 0.0, 1e-3);
  }
}

// Property: on a blurred straight step edge (blur 0.7 px, as the simulator's optics), the edge
// points lie on the true edge line within 0.07 px (RMS 0.03 px), whatever its angle and
// sub-pixel offset, and their normals point across it from dark to light. (What is left is the
// parabolic interpolation's dependence on the sub-pixel phase, up to ~0.06 px for edges near
// 22 degrees, averaging out along an edge.)
TEST(DericheEdges, SubPixelOnStraightEdges) {
  for (double deg : {0.0, 7.0, 22.5, 45.0, 63.0, 90.0, 131.0}) {
    for (double offset : {0.0, 0.27, 0.5}) {
      const double a = degToRad(deg);
      const Vec2<double> n(std::cos(a), std::sin(a));
      const Vec2<double> c(40.3 + offset, 30.1);
      const Image img = test::synthetic(
          80, 60, [&](double u, double v) { return n.dot(Vec2<double>(u, v) - c) > 0 ? 1.0 : 0.0; },
          0.7);
      const std::vector<EdgePoint> e = detectEdges(img.view());
      double s2 = 0;
      double worst = 0;
      int count = 0;
      for (const EdgePoint& p : e) {
        if ((p.position - c).norm() > 20) continue;  // clear of the image borders
        const double d = n.dot(p.position - c);
        s2 += d * d;
        worst = std::max(worst, std::abs(d));
        ++count;
        EXPECT_GT(p.normal.dot(n), 0.99);
      }
      ASSERT_GT(count, 25) << deg << " deg";
      EXPECT_LT(worst, 0.07) << deg << " deg, offset " << offset;
      EXPECT_LT(std::sqrt(s2 / count), 0.03) << deg << " deg, offset " << offset;
    }
  }
}

// Property: an edge whose gradient stays below the high threshold is dropped, and the same
// faint edge is kept where it continues into a strong one (hysteresis along 8-connected maxima).
TEST(DericheEdges, Hysteresis) {
  // A step along v = 20 whose contrast grows from 15 (u < 40) to 200 grey levels (u > 70).
  const Image img = test::synthetic(
      100, 40,
      [](double u, double v) {
        if (v < 20) return 0.0;
        return 0.075 + 0.925 * std::clamp((u - 40) / 30, 0.0, 1.0);
      },
      0.7, 0, 1, 20, 220);
  EdgeOptions o;
  o.lowThreshold = 2;
  o.highThreshold = 20;
  int faintKept = 0;
  for (const EdgePoint& p : detectEdges(img.view(), o))
    if (p.position.x() > 3 && p.position.x() < 38 && std::abs(p.position.y() - 20) < 1) ++faintKept;
  EXPECT_GE(faintKept, 34);  // every column of the faint part
  // The faint step alone.
  const Image faint = test::synthetic(
      100, 40, [](double, double v) { return v < 20 ? 0.0 : 0.075; }, 0.7, 0, 1, 20, 220);
  EXPECT_TRUE(detectEdges(faint.view(), o).empty());
}

}  // namespace
}  // namespace syclop
