// Radial lines and the sub-pixel corner of two edges, on synthetic images.
#include <gtest/gtest.h>

#include <cmath>

#include "syclop/algo/calibration/edge_corner.hpp"
#include "syclop/algo/calibration/radial_lines.hpp"
#include "synthetic_image.hpp"

namespace syclop {
namespace {

double wrap(double a) {
  return std::remainder(a, 2 * kPi<double>);
}

// Property: on a star of 72 alternating sectors about (391.3, 283.6), seen from a guess 12 px
// off, the centre is found within 0.05 px and every one of the 72 radial edges is found once,
// its angle within 0.02 degrees, its points within 0.05 px RMS of it, and claimed by it.
TEST(RadialLines, StarPattern) {
  const Vec2<double> c(391.3, 283.6);
  const int sectors = 72;
  const double phase = degToRad(1.3);
  const Image img = test::synthetic(
      768, 576,
      [&](double u, double v) {
        const double r = std::hypot(u - c.x(), v - c.y());
        if (r < 30 || r > 260) return 0.5;
        const double a = std::atan2(v - c.y(), u - c.x()) - phase + 4 * kPi<double>;
        return double(int(std::floor(a / (2 * kPi<double> / sectors))) % 2);
      },
      0.7, 2.0, 3);
  const std::vector<EdgePoint> edges = detectEdges(img.view());
  RadialLineOptions o;
  o.minRadius = 60;
  o.maxRadius = 250;
  const RadialLines rl = findRadialLines(edges, c + Vec2<double>(9, -8), o);
  EXPECT_LT((rl.centre - c).norm(), 0.05);
  ASSERT_EQ(int(rl.lines.size()), sectors);
  for (const RadialLine& l : rl.lines) {
    const double k = std::round(wrap(l.angle - phase) / (2 * kPi<double> / sectors));
    const double expect = phase + k * 2 * kPi<double> / sectors;
    EXPECT_LT(std::abs(radToDeg(wrap(l.angle - expect))), 0.02) << radToDeg(l.angle);
    EXPECT_LT(l.distance(c), 0.1);
    EXPECT_LT(l.rmsPx, 0.05);
    EXPECT_GT(l.rMax - l.rMin, 150);
  }
  // Each line's points were assigned to it.
  std::vector<int> count(rl.lines.size(), 0);
  for (int l : rl.lineOf)
    if (l >= 0) ++count[size_t(l)];
  for (int n : count) EXPECT_GT(n, 120);
}

// A single X-junction at radius R0 about `centre`: quadrants split by the circle r = R0 and the
// ray at angle a0, shaded by their XOR, the image of one pattern corner.
// The image is 120 x 120 px around the corner, (60, 60); the centre may lie outside it.
struct Junction {
  double r0 = 150;
  double a0 = degToRad(30.0);
  Vec2<double> centre = Vec2<double>(60, 60) - r0 * Vec2<double>(std::cos(a0), std::sin(a0));
  explicit Junction(double r = 150) : r0(r) {}
  Vec2<double> corner() const { return centre + r0 * Vec2<double>(std::cos(a0), std::sin(a0)); }
  double shade(double u, double v) const {
    const double r = std::hypot(u - centre.x(), v - centre.y());
    const double a = std::atan2(v - centre.y(), u - centre.x());
    return ((r < r0) != (a < a0)) ? 1.0 : 0.0;
  }
};

// The two edges' points near a junction, split by gradient direction.
void splitEdges(const std::vector<EdgePoint>& e, const Junction& j, double window,
                std::vector<EdgePoint>* radial, std::vector<EdgePoint>* curve) {
  const Vec2<double> q = j.corner();
  for (const EdgePoint& p : e) {
    if ((p.position - q).norm() > window + 2) continue;
    const Vec2<double> er = (p.position - j.centre).normalized();
    (std::abs(p.normal.dot(er)) < 0.4 ? radial : curve)->push_back(p);
  }
}

// Property: the corner of a curved and a straight edge is found within 0.02 px when the
// curve's bend is given, from a guess 0.7 px off; fitting the bent edge with a straight line
// instead leaves it off by about kappa <s^2> / 2 towards the centre of curvature.
TEST(EdgeCorner, CurvedJunction) {
  for (double r0 : {100.0, 150.0, 240.0}) {
    const Junction j(r0);
    const Image img = test::synthetic(
        120, 120, [&](double u, double v) { return j.shade(u, v); }, 0.7, 0, 1);
    const std::vector<EdgePoint> e = detectEdges(img.view());
    std::vector<EdgePoint> radial, curve;
    const double w = 10;
    splitEdges(e, j, w, &radial, &curve);
    const Vec2<double> er(std::cos(j.a0), std::sin(j.a0));
    EdgeNearCorner a, b;
    a.points = radial;
    a.tangent = er;
    a.halfWindow = w;
    b.points = curve;
    b.tangent = Vec2<double>(-er.y(), er.x());
    b.halfWindow = w;
    // The circle bends towards the centre, which is the side of perp(tangent) = -er.
    b.curvature = 1 / r0;
    const Vec2<double> guess = j.corner() + Vec2<double>(0.5, -0.5);
    const auto c = intersectEdges(a, b, guess);
    ASSERT_TRUE(c);
    EXPECT_LT((c->position - j.corner()).norm(), 0.02) << "R " << r0;
    EdgeCornerOptions straight;
    straight.quadratic = false;
    EdgeNearCorner bs = b;
    bs.curvature = 0;
    const auto s = intersectEdges(a, bs, guess, straight);
    ASSERT_TRUE(s);
    const double inward = -(s->position - j.corner()).dot(er);
    EXPECT_GT(inward, 0.5 * (w * w / 3) / (2 * r0)) << "R " << r0;
  }
}

// Property: with fewer than minPointsPerSide points on one side of the corner there is no
// estimate.
TEST(EdgeCorner, OneSidedEdgeRefused) {
  const Junction j;
  const Image img = test::synthetic(
      120, 120, [&](double u, double v) { return j.shade(u, v); }, 0.7);
  std::vector<EdgePoint> radial, curve;
  splitEdges(detectEdges(img.view()), j, 10, &radial, &curve);
  const Vec2<double> er(std::cos(j.a0), std::sin(j.a0));
  std::vector<EdgePoint> outer;
  for (const EdgePoint& p : radial)
    if ((p.position - j.corner()).dot(er) > 0) outer.push_back(p);
  EdgeNearCorner a, b;
  a.points = outer;
  a.tangent = er;
  a.halfWindow = 10;
  b.points = curve;
  b.tangent = Vec2<double>(-er.y(), er.x());
  b.halfWindow = 10;
  EXPECT_FALSE(intersectEdges(a, b, j.corner()));
}

}  // namespace
}  // namespace syclop
