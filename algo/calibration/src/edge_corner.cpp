// Local polynomial fits of two edges around a corner and their intersection.
#include "syclop/algo/calibration/edge_corner.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <vector>

namespace syclop {
namespace {

// h(s) = c0 + c1 s + c2 s^2 in the frame (origin, tangent t, normal n = perp(t)).
struct LocalFit {
  Vec2<double> origin, t, n;
  double c[3] = {0, 0, 0};
  int count = 0;
  double rms = 0;

  double h(double s) const { return c[0] + s * (c[1] + s * c[2]); }
  Vec2<double> point(double s) const { return origin + s * t + h(s) * n; }
  // Signed distance-like residual of a point: its normal coordinate minus the fit's.
  double residual(const Vec2<double>& p) const {
    const Vec2<double> d = p - origin;
    return d.dot(n) - h(d.dot(t));
  }
};

// Fits the points of `e` inside the symmetric window about `centre`; `prev` (if any) drops the
// points farther than `gate` from it. False with too few points on a side.
bool fitEdge(const EdgeNearCorner& e, const Vec2<double>& centre, const EdgeCornerOptions& o,
             const LocalFit* prev, LocalFit* out) {
  out->origin = centre;
  out->t = e.tangent;
  out->n = Vec2<double>(-e.tangent.y(), e.tangent.x());
  const bool known = std::isfinite(e.curvature);
  const int terms = o.quadratic && !known ? 3 : 2;
  const double c2 = known ? 0.5 * e.curvature : 0;
  Mat<double, 3, 3> a = Mat<double, 3, 3>::Zero();
  Mat<double, 3, 1> b = Mat<double, 3, 1>::Zero();
  int neg = 0;
  int pos = 0;
  std::vector<Vec2<double>> used;
  for (const EdgePoint& p : e.points) {
    const Vec2<double> d = p.position - centre;
    const double s = d.dot(out->t);
    const double h = d.dot(out->n) - c2 * s * s;
    if (std::abs(s) < o.exclusionPx || std::abs(s) > e.halfWindow) continue;
    if (prev && std::abs(prev->residual(p.position)) > o.gatePx) continue;
    const Mat<double, 3, 1> row(1, s, terms == 3 ? s * s : 0);
    a += row * row.transpose();
    b += row * h;
    (s < 0 ? neg : pos)++;
    used.push_back(p.position);
  }
  if (neg < o.minPointsPerSide || pos < o.minPointsPerSide) return false;
  if (terms == 2) a(2, 2) = 1;
  Mat<double, 3, 1> c = a.ldlt().solve(b);
  if (terms == 2) c[2] = c2;
  if (!c.allFinite()) return false;
  for (int k = 0; k < 3; ++k) out->c[k] = c[k];
  out->count = neg + pos;
  double ss = 0;
  for (const Vec2<double>& p : used) ss += out->residual(p) * out->residual(p);
  out->rms = std::sqrt(ss / double(used.size()));
  return true;
}

// The point of fit `a` where fit `b` passes: Newton on g(s) = b.residual(a.point(s)).
bool crossFits(const LocalFit& a, const LocalFit& b, Vec2<double>* out) {
  double s = 0;
  for (int it = 0; it < 20; ++it) {
    const double g = b.residual(a.point(s));
    const double eps = 1e-4;
    const double dg = (b.residual(a.point(s + eps)) - b.residual(a.point(s - eps))) / (2 * eps);
    if (!(std::abs(dg) > 1e-9)) return false;
    const double step = g / dg;
    s -= step;
    if (std::abs(step) < 1e-9) break;
  }
  *out = a.point(s);
  return out->allFinite();
}

}  // namespace

std::optional<EdgeCorner> intersectEdges(const EdgeNearCorner& a, const EdgeNearCorner& b,
                                         const Vec2<double>& guess, const EdgeCornerOptions& o) {
  Vec2<double> q = guess;
  LocalFit fa, fb;
  for (int it = 0; it < std::max(1, o.iterations); ++it) {
    LocalFit ga, gb;
    // A first fit, then a refit without the points it shows to be off the edge.
    if (!fitEdge(a, q, o, nullptr, &ga) || !fitEdge(b, q, o, nullptr, &gb)) return std::nullopt;
    if (!fitEdge(a, q, o, &ga, &fa) || !fitEdge(b, q, o, &gb, &fb)) return std::nullopt;
    Vec2<double> next;
    if (!crossFits(fa, fb, &next)) return std::nullopt;
    const double moved = (next - q).norm();
    q = next;
    if ((q - guess).norm() > std::min(a.halfWindow, b.halfWindow)) return std::nullopt;
    if (moved < 1e-3) break;
  }
  EdgeCorner c;
  c.position = q;
  c.pointsA = fa.count;
  c.pointsB = fb.count;
  c.rmsA = fa.rms;
  c.rmsB = fb.rms;
  return c;
}

}  // namespace syclop
