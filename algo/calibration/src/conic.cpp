// Conic fits by (gradient-weighted) linear least squares, and line-conic intersection.
#include "syclop/algo/calibration/conic.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <vector>

namespace syclop {
namespace {

// The row of the design matrix at normalised (x, y): Q = row . coef - 1.
Mat<double, 5, 1> designRow(double x, double y) {
  Mat<double, 5, 1> r;
  r << x * x, x * y, y * y, x, y;
  return r;
}

}  // namespace

double Conic::value(const Vec2<double>& p) const {
  const Vec2<double> q = (p - origin) / scale;
  return designRow(q.x(), q.y()).dot(coef) - 1;
}

Vec2<double> Conic::gradient(const Vec2<double>& p) const {
  const Vec2<double> q = (p - origin) / scale;
  const double a = coef[0];
  const double b = coef[1];
  const double c = coef[2];
  const double d = coef[3];
  const double e = coef[4];
  return Vec2<double>(2 * a * q.x() + b * q.y() + d, b * q.x() + 2 * c * q.y() + e) / scale;
}

Mat<double, 2, 2> Conic::hessian() const {
  Mat<double, 2, 2> h;
  h << 2 * coef[0], coef[1], coef[1], 2 * coef[2];
  return h / (scale * scale);
}

double Conic::distance(const Vec2<double>& p) const {
  const double g = gradient(p).norm();
  return g > 0 ? std::abs(value(p)) / g : 1e300;
}

std::optional<Conic::Ellipse> Conic::ellipse() const {
  const double a = coef[0];
  const double b = coef[1];
  const double c = coef[2];
  const double d = coef[3];
  const double e = coef[4];
  if (b != 0 || !(a > 0 && c > 0)) return std::nullopt;
  // A (x + D/2A)^2 + C (y + E/2C)^2 = 1 + D^2/4A + E^2/4C.
  const double k = 1 + d * d / (4 * a) + e * e / (4 * c);
  if (!(k > 0)) return std::nullopt;
  Ellipse el;
  el.centre = origin + scale * Vec2<double>(-d / (2 * a), -e / (2 * c));
  el.rx = scale * std::sqrt(k / a);
  el.ry = scale * std::sqrt(k / c);
  return el;
}

std::optional<Conic> fitConic(std::span<const Vec2<double>> points, ConicKind kind,
                              const Vec2<double>& origin, double scale) {
  if (points.size() < 6) return std::nullopt;
  Conic c;
  c.kind = kind;
  c.origin = origin;
  c.scale = scale;
  std::vector<double> w(points.size(), 1.0);
  for (int pass = 0; pass < 2; ++pass) {
    Mat<double, 5, 5> n = Mat<double, 5, 5>::Zero();
    Mat<double, 5, 1> rhs = Mat<double, 5, 1>::Zero();
    for (size_t k = 0; k < points.size(); ++k) {
      const Vec2<double> q = (points[k] - origin) / scale;
      Mat<double, 5, 1> r = designRow(q.x(), q.y());
      if (kind == ConicKind::kAxisAlignedEllipse) r[1] = 0;
      n += w[k] * r * r.transpose();
      rhs += w[k] * r;
    }
    if (kind == ConicKind::kAxisAlignedEllipse) n(1, 1) = 1;  // B stays 0
    const Eigen::LDLT<Mat<double, 5, 5>> ldlt(n);
    if (ldlt.info() != Eigen::Success) return std::nullopt;
    c.coef = ldlt.solve(rhs);
    if (!c.coef.allFinite()) return std::nullopt;
    // Sampson weights 1 / |grad Q|^2 (in normalised units) for the next pass.
    for (size_t k = 0; k < points.size(); ++k) {
      const double g = c.gradient(points[k]).squaredNorm() * scale * scale;
      w[k] = g > 1e-12 ? 1 / g : 0;
    }
  }
  return c;
}

double conicRms(const Conic& c, std::span<const Vec2<double>> points) {
  if (points.empty()) return 0;
  double s = 0;
  for (const Vec2<double>& p : points) {
    const double d = c.distance(p);
    s += d * d;
  }
  return std::sqrt(s / double(points.size()));
}

int intersectLine(const Conic& c, const Vec2<double>& p, const Vec2<double>& d, double t[2]) {
  // Q(p + t d) = qa t^2 + qb t + qc in normalised coordinates.
  const Vec2<double> q = (p - c.origin) / c.scale;
  const Vec2<double> e = d / c.scale;
  const double a = c.coef[0];
  const double b = c.coef[1];
  const double cc = c.coef[2];
  const double dd = c.coef[3];
  const double ee = c.coef[4];
  const double qa = a * e.x() * e.x() + b * e.x() * e.y() + cc * e.y() * e.y();
  const double qb = 2 * a * q.x() * e.x() + b * (q.x() * e.y() + q.y() * e.x()) +
                    2 * cc * q.y() * e.y() + dd * e.x() + ee * e.y();
  const double qc =
      a * q.x() * q.x() + b * q.x() * q.y() + cc * q.y() * q.y() + dd * q.x() + ee * q.y() - 1;
  if (std::abs(qa) < 1e-15) {
    if (std::abs(qb) < 1e-15) return 0;
    t[0] = -qc / qb;
    return 1;
  }
  const double disc = qb * qb - 4 * qa * qc;
  if (disc < 0) return 0;
  // The numerically stable pair of roots.
  const double s = -0.5 * (qb + std::copysign(std::sqrt(disc), qb));
  double t0 = s / qa;
  double t1 = s != 0 ? qc / s : t0;
  if (t0 > t1) std::swap(t0, t1);
  t[0] = t0;
  t[1] = t1;
  return 2;
}

}  // namespace syclop
