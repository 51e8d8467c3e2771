// Canny-Deriche edges. Filters (Deriche 1987), with q = exp(-alpha):
//   smoothing  s(n) = k (1 + alpha |n|) q^|n|,  k = (1 - q)^2 / (1 + 2 alpha q - q^2)  (sum 1)
//   derivative d(n) = -c n q^|n|,               c = (1 - q)^3 / (2 q (1 + q))  (ramp slope 1)
// Each is y = y+ + y- with the recursions
//   y+(n) = a0 x(n) + a1 x(n-1) + b1 y+(n-1) + b2 y+(n-2)
//   y-(n) = a2 x(n+1) + a3 x(n+2) + b1 y-(n+1) + b2 y-(n+2),   b1 = 2 q, b2 = -q^2,
// whose coefficients follow from the z-transforms of the causal and anticausal halves:
//   sum_{n>=0} (1 + alpha n) q^n z^-n = (1 + (alpha - 1) q z^-1) / (1 - q z^-1)^2,
//   sum_{n>=1} n q^n z^-n = q z^-1 / (1 - q z^-1)^2.
#include "syclop/algo/calibration/deriche_edges.hpp"

#include <cmath>

namespace syclop {
namespace {

struct Recursion {
  float a0, a1, a2, a3, b1, b2;
};

Recursion smoothing(double alpha) {
  const double q = std::exp(-alpha);
  const double k = (1 - q) * (1 - q) / (1 + 2 * alpha * q - q * q);
  return {float(k),
          float(k * (alpha - 1) * q),
          float(k * (alpha + 1) * q),
          float(-k * q * q),
          float(2 * q),
          float(-q * q)};
}

// Positive for intensity growing with n: c (sum_k k q^k x(n+k) - sum_k k q^k x(n-k)).
Recursion derivative(double alpha) {
  const double q = std::exp(-alpha);
  const double c = (1 - q) * (1 - q) * (1 - q) / (2 * q * (1 + q));
  return {0, float(-c * q), float(c * q), 0, float(2 * q), float(-q * q)};
}

// One line of n samples (stride between them) through the filter; the signal is taken as
// constant beyond its ends, so each recursion starts in its steady state for that constant.
void filterLine(const Recursion& f, const float* x, int stride, int n, float* y, float* tmp) {
  const float gain = 1 / (1 - f.b1 - f.b2);
  float xm1 = x[0];
  float ym1 = (f.a0 + f.a1) * x[0] * gain;
  float ym2 = ym1;
  for (int k = 0; k < n; ++k) {
    const float xk = x[k * stride];
    const float v = f.a0 * xk + f.a1 * xm1 + f.b1 * ym1 + f.b2 * ym2;
    tmp[k] = v;
    xm1 = xk;
    ym2 = ym1;
    ym1 = v;
  }
  const float xl = x[(n - 1) * stride];
  float xp1 = xl;
  float xp2 = xl;
  float yp1 = (f.a2 + f.a3) * xl * gain;
  float yp2 = yp1;
  for (int k = n - 1; k >= 0; --k) {
    const float v = f.a2 * xp1 + f.a3 * xp2 + f.b1 * yp1 + f.b2 * yp2;
    y[k * stride] = tmp[k] + v;
    xp2 = xp1;
    xp1 = x[k * stride];
    yp2 = yp1;
    yp1 = v;
  }
}

// The same recursion down the columns of a row-major image, all columns at once (rows are
// contiguous, so the inner loops run over a row and vectorise).
void filterColumns(const Recursion& f, const std::vector<float>& in, int w, int h,
                   std::vector<float>* out) {
  out->assign(in.size(), 0);
  const float gain = 1 / (1 - f.b1 - f.b2);
  std::vector<float> ym1(w), ym2(w), xm1(w);
  for (int i = 0; i < w; ++i) xm1[i] = in[i], ym1[i] = ym2[i] = (f.a0 + f.a1) * in[i] * gain;
  for (int j = 0; j < h; ++j) {
    const float* x = &in[size_t(j) * w];
    float* y = &(*out)[size_t(j) * w];
    for (int i = 0; i < w; ++i) {
      const float v = f.a0 * x[i] + f.a1 * xm1[i] + f.b1 * ym1[i] + f.b2 * ym2[i];
      y[i] = v;
      xm1[i] = x[i];
      ym2[i] = ym1[i];
      ym1[i] = v;
    }
  }
  std::vector<float> xp1(w), xp2(w), yp1(w), yp2(w);
  const float* last = &in[size_t(h - 1) * w];
  for (int i = 0; i < w; ++i)
    xp1[i] = xp2[i] = last[i], yp1[i] = yp2[i] = (f.a2 + f.a3) * last[i] * gain;
  for (int j = h - 1; j >= 0; --j) {
    const float* x = &in[size_t(j) * w];
    float* y = &(*out)[size_t(j) * w];
    for (int i = 0; i < w; ++i) {
      const float v = f.a2 * xp1[i] + f.a3 * xp2[i] + f.b1 * yp1[i] + f.b2 * yp2[i];
      y[i] += v;
      xp2[i] = xp1[i];
      xp1[i] = x[i];
      yp2[i] = yp1[i];
      yp1[i] = v;
    }
  }
}

void filterRows(const Recursion& f, const std::vector<float>& in, int w, int h,
                std::vector<float>* out) {
  out->assign(in.size(), 0);
  std::vector<float> tmp(w);
  for (int j = 0; j < h; ++j)
    filterLine(f, &in[size_t(j) * w], 1, w, &(*out)[size_t(j) * w], tmp.data());
}

}  // namespace

GradientImage dericheGradient(const ImageView& image, double alpha) {
  const int w = image.width;
  const int h = image.height;
  GradientImage g;
  g.width = w;
  g.height = h;
  if (w <= 0 || h <= 0) return g;
  std::vector<float> src(size_t(w) * h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) src[size_t(j) * w + i] = image.at(i, j);
  const Recursion s = smoothing(alpha);
  const Recursion d = derivative(alpha);
  std::vector<float> tmp;
  filterColumns(s, src, w, h, &tmp);
  filterRows(d, tmp, w, h, &g.gx);
  filterColumns(d, src, w, h, &tmp);
  filterRows(s, tmp, w, h, &g.gy);
  return g;
}

std::vector<EdgePoint> detectEdges(const ImageView& image, const EdgeOptions& o) {
  const GradientImage g = dericheGradient(image, o.alpha);
  const int w = g.width;
  const int h = g.height;
  std::vector<EdgePoint> out;
  if (w < 5 || h < 5) return out;
  std::vector<float> mag(size_t(w) * h);
  for (size_t k = 0; k < mag.size(); ++k) mag[k] = std::hypot(g.gx[k], g.gy[k]);
  auto m = [&](int i, int j) { return mag[size_t(j) * w + i]; };

  // Non-maximum suppression along the dominant axis of the gradient. The strict/non-strict
  // pair of comparisons keeps exactly one of two equal neighbours on a plateau.
  enum : std::uint8_t { kNone, kWeak, kStrong, kKept };
  std::vector<std::uint8_t> state(mag.size(), kNone);
  std::vector<float> offset(mag.size(), 0);
  for (int j = 2; j < h - 2; ++j)
    for (int i = 2; i < w - 2; ++i) {
      const size_t k = size_t(j) * w + i;
      const float m0 = mag[k];
      if (m0 < o.lowThreshold) continue;
      const bool horizontal = std::abs(g.gx[k]) >= std::abs(g.gy[k]);
      const float mL = horizontal ? m(i - 1, j) : m(i, j - 1);
      const float mR = horizontal ? m(i + 1, j) : m(i, j + 1);
      if (!(m0 > mL && m0 >= mR)) continue;
      const float den = mL - 2 * m0 + mR;
      offset[k] = den < 0 ? 0.5f * (mL - mR) / den : 0.f;
      state[k] = m0 >= o.highThreshold ? kStrong : kWeak;
    }

  // Hysteresis: flood from the strong maxima through 8-connected weak ones.
  std::vector<size_t> stack;
  for (size_t k = 0; k < state.size(); ++k) {
    if (state[k] != kStrong) continue;
    state[k] = kKept;
    stack.push_back(k);
    while (!stack.empty()) {
      const size_t c = stack.back();
      stack.pop_back();
      const int ci = int(c % size_t(w));
      const int cj = int(c / size_t(w));
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const size_t n = size_t(cj + dj) * w + (ci + di);
          if (state[n] == kWeak || state[n] == kStrong) {
            state[n] = kKept;
            stack.push_back(n);
          }
        }
    }
  }

  for (int j = 2; j < h - 2; ++j)
    for (int i = 2; i < w - 2; ++i) {
      const size_t k = size_t(j) * w + i;
      if (state[k] != kKept) continue;
      EdgePoint e;
      const bool horizontal = std::abs(g.gx[k]) >= std::abs(g.gy[k]);
      e.position = horizontal ? Vec2<double>(i + offset[k], j) : Vec2<double>(i, j + offset[k]);
      e.magnitude = mag[k];
      e.normal = Vec2<double>(g.gx[k], g.gy[k]) / mag[k];
      e.i = i;
      e.j = j;
      out.push_back(e);
    }
  return out;
}

}  // namespace syclop
