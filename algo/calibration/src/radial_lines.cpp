// Radial lines: centre by reweighted least squares on the edge tangents, a one-dimensional Hough
// accumulator over the angle about it, then a total-least-squares line per peak.
#include "syclop/algo/calibration/radial_lines.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace syclop {
namespace {

// |cos| of the angle between the gradient and the direction from the centre: 0 on a radial
// edge, whose gradient is perpendicular to the radius; 1 on a curve around the centre.
double radialCosine(const EdgePoint& e, const Vec2<double>& c) {
  const Vec2<double> d = e.position - c;
  const double r = d.norm();
  return r > 0 ? std::abs(e.normal.dot(d)) / r : 1;
}

Vec2<double> estimateCentre(std::span<const EdgePoint> edges, Vec2<double> c,
                            const RadialLineOptions& o) {
  // Wide tolerance first (the guess may be ~20 px off, which tilts the radius by ~10 degrees at
  // the inner radius), narrowing as the centre settles.
  for (int it = 0; it < o.centreIterations; ++it) {
    const double tol = std::sin(degToRad(std::max(o.normalToleranceDeg, 25.0 - 4.0 * it)));
    const double scale = it == 0 ? 1e9 : std::max(0.5, 4.0 - it);  // px, Cauchy weights
    Mat<double, 2, 2> a = Mat<double, 2, 2>::Zero();
    Vec2<double> b = Vec2<double>::Zero();
    for (const EdgePoint& e : edges) {
      const double r = (e.position - c).norm();
      if (r < o.minRadius || r > o.maxRadius || radialCosine(e, c) > tol) continue;
      const double res = e.normal.dot(c - e.position);
      const double w = 1 / (1 + (res / scale) * (res / scale));
      a += w * e.normal * e.normal.transpose();
      b += w * e.normal * e.normal.dot(e.position);
    }
    if (std::abs(a.determinant()) < 1e-9) break;
    c = a.ldlt().solve(b);
  }
  return c;
}

struct Fit {
  RadialLine line;
  std::vector<int> members;
};

// Total least squares through `idx`, magnitude-weighted: the line through the weighted centroid
// along the principal axis of the scatter.
bool fitLine(std::span<const EdgePoint> edges, const std::vector<int>& idx, const Vec2<double>& c,
             RadialLine* out) {
  if (idx.size() < 2) return false;
  double wsum = 0;
  Vec2<double> mean = Vec2<double>::Zero();
  for (int k : idx)
    wsum += edges[size_t(k)].magnitude,
        mean += edges[size_t(k)].magnitude * edges[size_t(k)].position;
  mean /= wsum;
  Mat<double, 2, 2> s = Mat<double, 2, 2>::Zero();
  for (int k : idx) {
    const Vec2<double> d = edges[size_t(k)].position - mean;
    s += edges[size_t(k)].magnitude * d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Mat<double, 2, 2>> eig(s);
  Vec2<double> dir = eig.eigenvectors().col(1);
  if (dir.dot(mean - c) < 0) dir = -dir;
  out->direction = dir;
  out->point = mean + dir * dir.dot(c - mean);
  out->angle = std::atan2(dir.y(), dir.x());
  double rmin = 1e300;
  double rmax = 0;
  double ss = 0;
  for (int k : idx) {
    const double r = (edges[size_t(k)].position - c).norm();
    rmin = std::min(rmin, r);
    rmax = std::max(rmax, r);
    const double d = out->distance(edges[size_t(k)].position);
    ss += d * d;
  }
  out->rMin = rmin;
  out->rMax = rmax;
  out->rmsPx = std::sqrt(ss / double(idx.size()));
  out->points = int(idx.size());
  return true;
}

}  // namespace

RadialLines findRadialLines(std::span<const EdgePoint> edges, const Vec2<double>& centreGuess,
                            const RadialLineOptions& o) {
  RadialLines out;
  out.centre = estimateCentre(edges, centreGuess, o);
  out.lineOf.assign(edges.size(), -1);
  const Vec2<double> c = out.centre;
  const double tol = std::sin(degToRad(o.normalToleranceDeg));

  // Candidates and their angles.
  std::vector<int> cand;
  std::vector<double> angle(edges.size(), 0);
  for (size_t k = 0; k < edges.size(); ++k) {
    const Vec2<double> d = edges[k].position - c;
    const double r = d.norm();
    if (r < o.minRadius || r > o.maxRadius || radialCosine(edges[k], c) > tol) continue;
    cand.push_back(int(k));
    angle[k] = std::atan2(d.y(), d.x());
  }

  // The accumulator: one vote per candidate, smoothed by a 5-bin triangle, then the peaks that
  // dominate their +-minSeparation/2 neighbourhood.
  const int bins = int(std::lround(360.0 / o.binDeg));
  const double binRad = 2 * kPi<double> / bins;
  std::vector<double> acc(size_t(bins), 0), smooth(size_t(bins), 0);
  auto binOf = [&](double a) {
    int b = int(std::floor((a + kPi<double>) / binRad));
    return ((b % bins) + bins) % bins;
  };
  for (int k : cand) acc[size_t(binOf(angle[size_t(k)]))] += 1;
  for (int b = 0; b < bins; ++b)
    for (int t = -2; t <= 2; ++t)
      smooth[size_t(b)] += (3 - std::abs(t)) * acc[size_t((b + t + bins) % bins)];
  const int half = std::max(1, int(std::lround(0.5 * o.minSeparationDeg / o.binDeg)));
  std::vector<double> peaks;
  for (int b = 0; b < bins; ++b) {
    const double v = smooth[size_t(b)];
    if (v < 3.0 * o.minPoints / 2) continue;  // the smoothing sums 9 times the votes, spread
    bool best = true;
    for (int t = -half; t <= half && best; ++t) {
      if (t == 0) continue;
      const double u = smooth[size_t((b + t + bins) % bins)];
      best = t < 0 ? v > u : v >= u;
    }
    if (best) peaks.push_back(-kPi<double> + (b + 0.5) * binRad);
  }

  // Per peak: gather by distance to the ray, fit, regather by distance to the line, refit.
  std::vector<Fit> fits;
  for (double a : peaks) {
    const Vec2<double> dir(std::cos(a), std::sin(a));
    RadialLine ray;
    ray.point = c;
    ray.direction = dir;
    std::vector<int> idx;
    for (int k : cand) {
      const Vec2<double> d = edges[size_t(k)].position - c;
      if (d.dot(dir) > 0 && ray.distance(edges[size_t(k)].position) <= 2 * o.gatePx)
        idx.push_back(k);
    }
    Fit f;
    if (!fitLine(edges, idx, c, &f.line)) continue;
    for (int pass = 0; pass < 2; ++pass) {
      idx.clear();
      for (size_t k = 0; k < edges.size(); ++k) {
        const EdgePoint& e = edges[k];
        const Vec2<double> d = e.position - c;
        const double r = d.norm();
        if (r < o.minRadius || r > o.maxRadius || d.dot(f.line.direction) <= 0) continue;
        if (std::abs(e.normal.dot(f.line.direction)) > tol) continue;
        if (f.line.distance(e.position) <= o.gatePx) idx.push_back(int(k));
      }
      if (!fitLine(edges, idx, c, &f.line)) break;
    }
    if (f.line.points < o.minPoints || f.line.rMax - f.line.rMin < o.minLengthPx) continue;
    f.members = idx;
    fits.push_back(std::move(f));
  }

  // Two peaks may converge on one line: keep the better supported one.
  std::sort(fits.begin(), fits.end(),
            [](const Fit& x, const Fit& y) { return x.line.points > y.line.points; });
  std::vector<Fit> kept;
  for (Fit& f : fits) {
    bool dup = false;
    for (const Fit& g : kept)
      dup = dup ||
            std::abs(wrapAngle(f.line.angle - g.line.angle)) < degToRad(0.5 * o.minSeparationDeg);
    if (!dup) kept.push_back(std::move(f));
  }
  std::sort(kept.begin(), kept.end(),
            [](const Fit& x, const Fit& y) { return x.line.angle < y.line.angle; });

  // Each point goes to the nearest line that claimed it.
  std::vector<double> best(edges.size(), 1e300);
  for (size_t l = 0; l < kept.size(); ++l) {
    out.lines.push_back(kept[l].line);
    for (int k : kept[l].members) {
      const double d = kept[l].line.distance(edges[size_t(k)].position);
      if (d < best[size_t(k)]) best[size_t(k)] = d, out.lineOf[size_t(k)] = int(l);
    }
  }
  return out;
}

}  // namespace syclop
