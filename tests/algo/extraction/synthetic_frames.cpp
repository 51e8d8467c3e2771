// Synthetic frames for the extraction tests.
#include "synthetic_frames.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "syclop/algo/sensor/camera.hpp"

namespace syclop::test {

std::vector<float> renderShade(const std::function<float(double, double)>& shade, double blur) {
  const int w = kFrameWidth;
  const int h = kFrameHeight;
  const int ss = 64;
  // A regular sample grid would snap axis-aligned edges to 1/4 px; the R2 low-discrepancy
  // sequence (each sample paired with its mirror about the pixel centre) does not. Pixels whose
  // corners agree are taken as uniform.
  std::vector<float> img(size_t(w) * h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const float c = shade(i - 0.5, j - 0.5);
      if (c == shade(i + 0.5, j - 0.5) && c == shade(i - 0.5, j + 0.5) &&
          c == shade(i + 0.5, j + 0.5) && c == shade(i, j)) {
        img[size_t(j) * w + i] = c;
        continue;
      }
      float acc = 0;
      for (int n = 0; n < ss / 2; ++n) {  // each sample with its mirror: centred on the pixel
        const double x = std::fmod(0.5 + n * 0.7548776662466927, 1.0) - 0.5;
        const double y = std::fmod(0.5 + n * 0.5698402909980532, 1.0) - 0.5;
        acc += shade(i + x, j + y) + shade(i - x, j - y);
      }
      img[size_t(j) * w + i] = acc / ss;
    }
  if (blur > 0) {
    const int r = int(std::ceil(3 * blur));
    std::vector<float> k(2 * r + 1);
    float sum = 0;
    for (int t = -r; t <= r; ++t) sum += k[t + r] = std::exp(-0.5f * t * t / float(blur * blur));
    for (float& x : k) x /= sum;
    std::vector<float> tmp(img.size());
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        float acc = 0;
        for (int t = -r; t <= r; ++t)
          acc += k[t + r] * img[size_t(j) * w + std::clamp(i + t, 0, w - 1)];
        tmp[size_t(j) * w + i] = acc;
      }
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        float acc = 0;
        for (int t = -r; t <= r; ++t)
          acc += k[t + r] * tmp[size_t(std::clamp(j + t, 0, h - 1)) * w + i];
        img[size_t(j) * w + i] = acc;
      }
  }
  return img;
}

Image toFrame(const std::vector<float>& shade, const Photometry& grey, double noise,
              unsigned seed) {
  const int w = kFrameWidth;
  const int h = kFrameHeight;
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0, float(noise));
  Image out(w, h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const double g = grey(shade[size_t(j) * w + i], i, j) + (noise > 0 ? n(rng) : 0);
      out.at(i, j) = std::uint8_t(std::clamp(std::lround(g), 0L, 255L));
    }
  return out;
}

Image render(const std::function<float(double, double)>& shade, double blur, double noise,
             unsigned seed) {
  constexpr double kBright = 230;
  constexpr double kDark = 25;
  return toFrame(
      renderShade(shade, blur), [](double s, int, int) { return kDark + (kBright - kDark) * s; },
      noise, seed);
}

float XCorner::shade(double u, double v) const {
  const double x = u - cu;
  const double y = v - cv;
  if (std::abs(x) > 2 * (size + size2) || std::abs(y) > 2 * (size + size2)) return -1;
  const double s1 = -std::sin(a1) * x + std::cos(a1) * y;  // side of line 1
  const double s2 = -std::sin(a2) * x + std::cos(a2) * y;  // side of line 2
  // Inside the parallelogram spanned by the two lines.
  const double det = std::sin(a2 - a1);
  // coordinates along the line directions
  const double t1 = s2 / -det;
  const double t2 = s1 / det;
  if (std::abs(t1) > size || std::abs(t2) > size2) return -1;
  return (s1 > 0) == (s2 > 0) ? 0.0f : 1.0f;
}

std::vector<XCorner> randomCorners(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<XCorner> cs;
  for (int k = 0; k < n; ++k) {
    const double az = 2 * kPi<double> * (k + 0.3 * unit(rng)) / n;
    const double r = 90 + 140 * unit(rng);
    const double a1 = az + 0.3 * (unit(rng) - 0.5);
    const double a2 = a1 + degToRad(40 + 50 * unit(rng));
    cs.push_back({384 + r * std::cos(az), 288 + r * std::sin(az), a1, a2, 20 + 30 * unit(rng),
                  7 + 5 * unit(rng)});
  }
  return cs;
}

float shadeOf(const std::vector<XCorner>& cs, double u, double v) {
  for (const XCorner& c : cs)
    if (const float s = c.shade(u, v); s >= 0) return s;
  return 1.0f;
}

std::vector<double> errors(const std::vector<XCorner>& cs, const std::vector<ImagePoint>& pts) {
  std::vector<double> e;
  for (const XCorner& c : cs) {
    double best = 1e9;
    for (const ImagePoint& p : pts) best = std::min(best, std::hypot(p.u - c.cu, p.v - c.cv));
    e.push_back(best < 2 ? best : -1);
  }
  return e;
}

float otherMotifs(double u, double v) {
  const double x = u - 384;
  const double y = v - 288;
  const double r = std::hypot(x, y);
  const double az = std::atan2(y, x);
  if (r < 80 || r > 240) return 1;
  const int sector = int(std::floor((az + kPi<double>) / (2 * kPi<double>)*12));
  const double lr = std::fmod(r - 80, 55);
  const double la = std::fmod(az + 4 * kPi<double>, kPi<double> / 6);
  // local, px: tangential and radial
  const double tx = la * r;
  const double ty = lr;
  switch (sector % 6) {
    case 0:
      return std::hypot(tx - 20, ty - 25) < 9 ? 0 : 1;  // disc
    case 1:
      return (std::abs(tx - 20) < 8 && std::abs(ty - 25) < 12) ? 0 : 1;  // square
    case 2:
      return (ty > 12 && ty < 40 && std::abs(tx - 20) < (ty - 12) * 0.5) ? 0 : 1;  // triangle
    case 3:
      return (std::abs(ty - 25) < 4 && tx > 5 && tx < 40) ? 0 : 1;  // bar
    case 4:
      return ((std::abs(ty - 25) < 3 && tx > 5 && tx < 40) ||
              (std::abs(tx - 22) < 3 && ty > 25 && ty < 45))
                 ? 0
                 : 1;  // T
    default:
      return std::abs(std::hypot(tx - 20, ty - 25) - 9) < 3 ? 0 : 1;  // ring
  }
}

const SensorModel<double>& sensor() {
  static const SensorModel<double> m{SensorParams<double>{}};
  return m;
}

std::vector<ImagePoint> extractAll(LandmarkExtractor& ex, const Image& img) {
  std::vector<ImagePoint> pts(64);
  const int n = ex.extract(img.view(), pts);
  EXPECT_GE(n, 0);
  pts.resize(std::max(n, 0));
  return pts;
}

}  // namespace syclop::test
