// X-corner refinement by point symmetry: Gauss-Newton on J(c + x) - J(c - x) over a window, J
// the image convolved with a Gaussian and evaluated at the continuous points c + x directly.
#include "syclop/algo/extraction/xcorner.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace syclop {

namespace {

constexpr int kMaxRadius = 10;
constexpr int kMaxKernel = 9;                 // ceil(3 * max smoothing)
constexpr int kMaxGrid = 2 * kMaxRadius + 1;  // window points per side
constexpr int kMaxTaps = 2 * kMaxKernel + 2;  // pixels under the kernel at a fractional point
constexpr int kMaxRows = kMaxGrid + kMaxTaps - 1;

// Why evaluate the Gaussian at the continuous points q + x rather than interpolate a smoothed
// grid: the pairs q + x and q - x sit at opposite sub-pixel phases, and an interpolator's error
// depends on the phase, so it need not cancel between them. Sampling G(p - k) I_k directly has
// no interpolation step; what remains is the aliasing already in the pixels of a sharp edge
// (about 0.01 px RMS, a few hundredths worst, on clean synthetic corners), which no estimator of
// this kind undoes.
struct Taps {
  int first;  // first pixel under the kernel for grid point 0
  int n;
  double w[kMaxTaps], dw[kMaxTaps], d2w[kMaxTaps];
};

// 1-D taps for points x0 + i (i integer): the same weights for all of them.
Taps taps(double x0, double sigma, int kr) {
  Taps t;
  const int ix = int(std::floor(x0));
  t.first = ix - kr;
  t.n = 2 * kr + 2;
  const double norm = 1.0 / (std::sqrt(2 * kPi<double>) * sigma);
  const double is2 = 1.0 / (sigma * sigma);
  for (int k = 0; k < t.n; ++k) {
    const double d = x0 - (t.first + k);  // point minus pixel centre
    const double g = norm * std::exp(-0.5 * d * d * is2);
    t.w[k] = g;
    t.dw[k] = -d * is2 * g;
    t.d2w[k] = (d * d * is2 - 1) * is2 * g;
  }
  return t;
}

// J, dJ/dx, dJ/dy at the points base + (i, j), 0 <= i, j < n.
struct Grid {
  double v[kMaxGrid][kMaxGrid], gx[kMaxGrid][kMaxGrid], gy[kMaxGrid][kMaxGrid];
};

void smoothGrid(const ImageView& img, const Vec2<double>& base, int n, double sigma, int kr,
                Grid* g) {
  const Taps tx = taps(base.x(), sigma, kr);
  const Taps ty = taps(base.y(), sigma, kr);
  double h[kMaxRows][kMaxGrid], hd[kMaxRows][kMaxGrid];  // filtered along x: value, d/dx
  const int rows = n + ty.n - 1;
  for (int r = 0; r < rows; ++r) {
    const std::uint8_t* src = img.row(ty.first + r) + tx.first;
    for (int i = 0; i < n; ++i) {
      double a = 0;
      double d = 0;
      for (int k = 0; k < tx.n; ++k) a += tx.w[k] * src[i + k], d += tx.dw[k] * src[i + k];
      h[r][i] = a;
      hd[r][i] = d;
    }
  }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      double v = 0;
      double gx = 0;
      double gy = 0;
      for (int k = 0; k < ty.n; ++k) {
        v += ty.w[k] * h[j + k][i];
        gx += ty.w[k] * hd[j + k][i];
        gy += ty.dw[k] * h[j + k][i];
      }
      g->v[j][i] = v;
      g->gx[j][i] = gx;
      g->gy[j][i] = gy;
    }
}

// det of the Hessian of J at p (one point).
double hessianDet(const ImageView& img, const Vec2<double>& p, double sigma, int kr) {
  const Taps tx = taps(p.x(), sigma, kr);
  const Taps ty = taps(p.y(), sigma, kr);
  double xx = 0;
  double yy = 0;
  double xy = 0;
  for (int r = 0; r < ty.n; ++r) {
    const std::uint8_t* src = img.row(ty.first + r) + tx.first;
    double a = 0;
    double d = 0;
    double d2 = 0;
    for (int k = 0; k < tx.n; ++k) {
      a += tx.w[k] * src[k];
      d += tx.dw[k] * src[k];
      d2 += tx.d2w[k] * src[k];
    }
    xx += ty.w[r] * d2;
    yy += ty.d2w[r] * a;
    xy += ty.dw[r] * d;
  }
  return xx * yy - xy * xy;
}

}  // namespace

std::optional<XCorner> refineXCorner(const ImageView& image, const Vec2<double>& guess,
                                     const XCornerOptions& o) {
  if (o.radius < 2 || o.radius > kMaxRadius || !(o.smoothing >= 0.5 && o.smoothing <= 3))
    return std::nullopt;
  const int kr = int(std::ceil(3 * o.smoothing));
  const int rad = o.radius;
  const int n = 2 * rad + 1;
  const double iw = 1.0 / (2 * 0.25 * rad * rad);  // window sigma rad / 2
  // Pixels the window and its kernel reach around q, with one more for floor().
  const auto inside = [&](const Vec2<double>& q) {
    return q.x() - rad - kr - 1 >= 0 && q.y() - rad - kr - 1 >= 0 &&
           q.x() + rad + kr + 2 < image.width && q.y() + rad + kr + 2 < image.height;
  };

  Grid grid;
  XCorner out;
  Vec2<double> q = guess;
  for (int it = 0; it < o.maxIterations; ++it) {
    if (!q.allFinite() || !inside(q)) return std::nullopt;
    smoothGrid(image, q - Vec2<double>(rad, rad), n, o.smoothing, kr, &grid);

    // Pairs (q + x, q - x) over half the window: r = J(q + x) - J(q - x) vanishes at the
    // centre of a point-symmetric pattern, and dr/dq = grad J(q + x) - grad J(q - x).
    Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
    Eigen::Matrix2d structure = Eigen::Matrix2d::Zero();
    Eigen::Vector2d b = Eigen::Vector2d::Zero();
    double wsum = 0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int dx = i - rad;
        const int dy = j - rad;
        if (dy < 0 || (dy == 0 && dx <= 0)) continue;
        const int mi = n - 1 - i;
        const int mj = n - 1 - j;
        const double w = std::exp(-(dx * dx + dy * dy) * iw);
        const Eigen::Vector2d gp(grid.gx[j][i], grid.gy[j][i]),
            gm(grid.gx[mj][mi], grid.gy[mj][mi]);
        const Eigen::Vector2d g = gp - gm;
        a += w * g * g.transpose();
        b += w * g * (grid.v[j][i] - grid.v[mj][mi]);
        structure += w * (gp * gp.transpose() + gm * gm.transpose());
        wsum += 2 * w;
      }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(structure);
    out.contrast = std::sqrt(std::max(eig.eigenvalues()[0], 0.0) / wsum);
    if (!(out.contrast >= 1.0)) return std::nullopt;
    Eigen::Vector2d step = -a.ldlt().solve(b);
    if (!step.allFinite()) return std::nullopt;
    if (step.norm() > 1.0) step /= step.norm();  // Gauss-Newton far from the basin: go slowly
    q += step;
    out.iterations = it + 1;
    if ((q - guess).norm() > rad) return std::nullopt;
    if (step.norm() < o.tolerance) break;
  }
  if (!inside(q)) return std::nullopt;
  out.saddle = hessianDet(image, q, o.smoothing, kr) < 0;
  out.position = q;
  return out;
}

}  // namespace syclop
