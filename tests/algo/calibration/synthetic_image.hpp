// Synthetic grey images for the edge tests: a shading function sampled densely per pixel, then
// an optional Gaussian blur and noise, quantised to 8 bits.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "syclop/algo/core/image.hpp"

namespace syclop::test {

// shade(u, v) in 0..1 (pixel (i, j) covers [i - 1/2, i + 1/2) x [j - 1/2, j + 1/2), SPEC §2),
// mapped to dark..bright. The 64 samples of a pixel that an edge crosses follow the R2
// low-discrepancy sequence (paired with their mirrors about the centre), which, unlike a regular
// grid, does not snap straight edges to fractions of a pixel.
inline Image synthetic(int w, int h, const std::function<double(double, double)>& shade,
                       double blur = 0, double noise = 0, unsigned seed = 1, double dark = 20,
                       double bright = 220) {
  std::vector<double> img(size_t(w) * h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      // A pixel whose corners and centre agree is taken as uniform (the shapes drawn have no
      // detail finer than a pixel).
      const double c0 = shade(i, j);
      if (c0 == shade(i - 0.5, j - 0.5) && c0 == shade(i + 0.5, j - 0.5) &&
          c0 == shade(i - 0.5, j + 0.5) && c0 == shade(i + 0.5, j + 0.5)) {
        img[size_t(j) * w + i] = dark + (bright - dark) * c0;
        continue;
      }
      double acc = 0;
      for (int n = 0; n < 32; ++n) {
        const double x = std::fmod(0.5 + n * 0.7548776662466927, 1.0) - 0.5;
        const double y = std::fmod(0.5 + n * 0.5698402909980532, 1.0) - 0.5;
        acc += shade(i + x, j + y) + shade(i - x, j - y);
      }
      img[size_t(j) * w + i] = dark + (bright - dark) * acc / 64;
    }
  if (blur > 0) {
    const int r = int(std::ceil(4 * blur));
    std::vector<double> k(size_t(2 * r + 1));
    double sum = 0;
    for (int t = -r; t <= r; ++t) sum += k[size_t(t + r)] = std::exp(-0.5 * t * t / (blur * blur));
    for (double& x : k) x /= sum;
    std::vector<double> tmp(img.size());
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        double a = 0;
        for (int t = -r; t <= r; ++t)
          a += k[size_t(t + r)] * img[size_t(j) * w + std::clamp(i + t, 0, w - 1)];
        tmp[size_t(j) * w + i] = a;
      }
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        double a = 0;
        for (int t = -r; t <= r; ++t)
          a += k[size_t(t + r)] * tmp[size_t(std::clamp(j + t, 0, h - 1)) * w + i];
        img[size_t(j) * w + i] = a;
      }
  }
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0, noise > 0 ? noise : 1);
  Image out(w, h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const double v = img[size_t(j) * w + i] + (noise > 0 ? gauss(rng) : 0);
      out.at(i, j) = std::uint8_t(std::clamp(std::lround(v), 0L, 255L));
    }
  return out;
}

}  // namespace syclop::test
