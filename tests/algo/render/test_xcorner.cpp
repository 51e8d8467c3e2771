// X-corner refinement on synthetic checker corners: sub-pixel exact on clean corners at any pair
// of edge angles, robust to blur and noise, and refusing what is not an X-corner.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "syclop/algo/extraction/xcorner.hpp"

namespace syclop {
namespace {

// A checker corner at `c` whose two edges run at angles a1 and a2 (radians), rendered with
// 16 x 16 box-filter supersampling: quadrants where both signs agree are dark. With `half` > 0
// the pattern is a 2 x 2 target: outside |along each edge's normal| < half it is light.
struct Corner {
  Vec2<double> c;
  double a1, a2;
  double half = 0;
  double dark = 30;
  double light = 200;
};

Image render(const Corner& k, int size, double blur, double noise, std::mt19937& rng) {
  const Vec2<double> n1(-std::sin(k.a1), std::cos(k.a1)), n2(-std::sin(k.a2), std::cos(k.a2));
  std::vector<double> v(size_t(size * size));
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      double acc = 0;
      for (int b = 0; b < 16; ++b)
        for (int a = 0; a < 16; ++a) {
          const Vec2<double> p(i - 0.5 + (a + 0.5) / 16, j - 0.5 + (b + 0.5) / 16);
          const double s1 = n1.dot(p - k.c);
          const double s2 = n2.dot(p - k.c);
          // Distance along each edge's direction, measured with the other edge's normal.
          const bool inside = k.half <= 0 || (std::abs(s1) < k.half && std::abs(s2) < k.half);
          acc += inside && (s1 > 0) == (s2 > 0) ? k.dark : k.light;
        }
      v[size_t(j * size + i)] = acc / 256;
    }
  if (blur > 0) {
    const int r = int(std::ceil(3 * blur));
    std::vector<double> w(size_t(2 * r + 1)), tmp(v.size());
    double sum = 0;
    for (int t = -r; t <= r; ++t) sum += w[size_t(t + r)] = std::exp(-0.5 * t * t / (blur * blur));
    for (double& x : w) x /= sum;
    for (int pass = 0; pass < 2; ++pass) {
      for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i) {
          double acc = 0;
          for (int t = -r; t <= r; ++t) {
            const int ii = pass == 0 ? std::clamp(i + t, 0, size - 1) : i;
            const int jj = pass == 0 ? j : std::clamp(j + t, 0, size - 1);
            acc += w[size_t(t + r)] * v[size_t(jj * size + ii)];
          }
          tmp[size_t(j * size + i)] = acc;
        }
      v.swap(tmp);
    }
  }
  std::normal_distribution<double> gauss(0, noise > 0 ? noise : 1);
  Image img(size, size);
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const double g = v[size_t(j * size + i)] + (noise > 0 ? gauss(rng) : 0);
      img.at(i, j) = std::uint8_t(std::clamp(std::lround(g), 0l, 255l));
    }
  return img;
}

struct Trial {
  double worst = 0;
  double sumSq = 0;
  int n = 0;
};

// Random corners near the patch centre, edges 25..155 degrees apart (the sensor's anisotropy
// shears targets that much), guesses up to 1.5 px off.
Trial runTrials(int count, double half, double blur, double noise, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> off(-0.5, 0.5), angle(0, kPi<double>),
      between(degToRad(25.0), degToRad(155.0)), guessOff(-1.5, 1.5);
  Trial t;
  for (int k = 0; k < count; ++k) {
    Corner c;
    c.c = Vec2<double>(20 + off(rng), 20 + off(rng));
    c.a1 = angle(rng);
    c.a2 = c.a1 + between(rng);
    c.half = half;
    const Image img = render(c, 40, blur, noise, rng);
    const Vec2<double> guess = c.c + Vec2<double>(guessOff(rng), guessOff(rng));
    const auto r = refineXCorner(img.view(), guess);
    EXPECT_TRUE(r.has_value()) << "trial " << k;
    if (!r) continue;
    EXPECT_TRUE(r->saddle) << "trial " << k;
    const double e = (r->position - c.c).norm();
    t.worst = std::max(t.worst, e);
    t.sumSq += e * e;
    ++t.n;
  }
  return t;
}

// Property: on 200 clean anti-aliased corners of arbitrary edge angles, the refined point is
// within 0.05 px of the true corner, 0.015 px RMS (measured: 0.036 worst, 0.010 RMS, which is
// what sampling sharp edges on pixels leaves: at a corner on the pixel grid's symmetry points,
// x.0 or x.5, the error is below 0.001 px).
TEST(XCorner, CleanCornersAreSubPixelExact) {
  const Trial t = runTrials(200, 0, 0, 0, 1);
  std::printf("clean: worst %.4f px, rms %.4f px over %d\n", t.worst, std::sqrt(t.sumSq / t.n),
              t.n);
  EXPECT_LT(t.worst, 0.05);
  EXPECT_LT(std::sqrt(t.sumSq / t.n), 0.015);
}

// Property: 2 x 2 targets only 7 px across each square (the smallest the landmarks get in the
// tangential direction) refine as well: their outer edges are point-symmetric too.
TEST(XCorner, SmallTargetsAreSubPixelExact) {
  const Trial t = runTrials(200, 7, 0, 0, 2);
  std::printf("7 px targets: worst %.4f px, rms %.4f px\n", t.worst, std::sqrt(t.sumSq / t.n));
  EXPECT_LT(t.worst, 0.05);
  EXPECT_LT(std::sqrt(t.sumSq / t.n), 0.015);
}

// Property: with the recorded frames' optics blur (0.7 px) and noise (2 grey levels), the
// error stays below 0.1 px worst and 0.03 px RMS (measured: 0.032, 0.015).
TEST(XCorner, BlurAndNoiseKeepItWithinATenthOfAPixel) {
  const Trial t = runTrials(200, 0, 0.7, 2, 3);
  std::printf("blur 0.7 noise 2: worst %.4f px, rms %.4f px\n", t.worst, std::sqrt(t.sumSq / t.n));
  EXPECT_LT(t.worst, 0.1);
  EXPECT_LT(std::sqrt(t.sumSq / t.n), 0.03);
}

// Property: a straight edge and a flat patch have no X-corner; a window off the image is
// refused; the lone corner of a square is refused or reported as no saddle.
TEST(XCorner, RefusesWhatIsNotAnXCorner) {
  Image edge(64, 64, 200), flat(64, 64, 120), square(64, 64, 200);
  for (int j = 0; j < 64; ++j)
    for (int i = 0; i < 64; ++i) {
      if (i < 32) edge.at(i, j) = 30;
      if (i >= 32 && j >= 32) square.at(i, j) = 30;
    }
  EXPECT_FALSE(refineXCorner(edge.view(), Vec2<double>(31.5, 30)).has_value());
  EXPECT_FALSE(refineXCorner(flat.view(), Vec2<double>(30, 30)).has_value());
  EXPECT_FALSE(refineXCorner(square.view(), Vec2<double>(3, 30)).has_value());
  // A lone square's corner is not point-symmetric: refused, or at least not a saddle.
  const auto l = refineXCorner(square.view(), Vec2<double>(32, 32));
  EXPECT_TRUE(!l || !l->saddle);
}

}  // namespace
}  // namespace syclop
