// Conics fitted to the projected horizontal edges of the calibration box (paper §3.2, eq. 2):
// the paper's axis-aligned ellipse (x-cx)^2/Rx^2 + (y-cy)^2/Ry^2 = 1 and the general conic.
#pragma once

#include <optional>
#include <span>

#include "syclop/algo/core/types.hpp"

namespace syclop {

enum class ConicKind { kAxisAlignedEllipse, kGeneral };

// Q(x, y) = A x^2 + B x y + C y^2 + D x + E y - 1 = 0 in the normalised coordinates
// (x, y) = (p - origin) / scale (pixels). The form fixes F = -1, which is possible because the
// fits place the origin inside every curve (the image centre), where Q < 0, far from the curve.
struct Conic {
  ConicKind kind = ConicKind::kGeneral;
  Mat<double, 5, 1> coef = Mat<double, 5, 1>::Zero();  // A B C D E (B = 0 for the ellipse)
  Vec2<double> origin = Vec2<double>::Zero();
  double scale = 100;

  double value(const Vec2<double>& p) const;
  Vec2<double> gradient(const Vec2<double>& p) const;  // dQ/dp, per pixel
  Mat<double, 2, 2> hessian() const;                   // d2Q/dp2, per pixel^2
  // First-order (Sampson) distance |Q| / |grad Q|, pixels.
  double distance(const Vec2<double>& p) const;
  // The paper's parameters (pixels) when the conic is an axis-aligned ellipse (B = 0): centre
  // and radii. std::nullopt for other conics.
  struct Ellipse {
    Vec2<double> centre;
    double rx, ry;
  };
  std::optional<Ellipse> ellipse() const;
};

// Linear least squares of Q over the points (minimising the algebraic residuals, each divided
// by the point's gradient norm at the previous pass, so that the fit approaches the geometric
// one: two passes). std::nullopt with fewer than 6 points or a degenerate system.
std::optional<Conic> fitConic(std::span<const Vec2<double>> points, ConicKind kind,
                              const Vec2<double>& origin, double scale = 100);

// Root-mean-square Sampson distance of the points, pixels.
double conicRms(const Conic& c, std::span<const Vec2<double>> points);

// Intersections of the line p + t d (pixels) with the conic: the number of real roots (0..2),
// t sorted ascending.
int intersectLine(const Conic& c, const Vec2<double>& p, const Vec2<double>& d, double t[2]);

}  // namespace syclop
