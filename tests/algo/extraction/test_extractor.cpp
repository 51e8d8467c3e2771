// X-corner extraction on synthetic frames: sub-pixel accuracy under blur and noise, rejection of
// motifs that are not X-corners, and the search region.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "syclop/algo/camera.hpp"
#include "syclop/algo/exact_model.hpp"
#include "syclop/algo/landmark_extractor.hpp"

namespace syclop {
namespace {

constexpr float kBright = 230, kDark = 25;

// Renders `shade` (0 = dark .. 1 = bright, as a function of the pixel position) with 64 samples
// per pixel, then a Gaussian blur and additive noise, into an 8-bit frame of the sensor size.
Image render(const std::function<float(double, double)>& shade, double blur, double noise,
             unsigned seed = 1) {
  const int w = 768, h = 576, ss = 64;
  // A regular sample grid would snap axis-aligned edges to 1/4 px; the R2 low-discrepancy
  // sequence (each sample paired with its mirror about the pixel centre) does not. Pixels whose
  // corners agree are taken as uniform.
  std::vector<float> img(size_t(w) * h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const float c = shade(i - 0.5, j - 0.5);
      if (c == shade(i + 0.5, j - 0.5) && c == shade(i - 0.5, j + 0.5) &&
          c == shade(i + 0.5, j + 0.5) && c == shade(i, j)) {
        img[size_t(j) * w + i] = kDark + (kBright - kDark) * c;
        continue;
      }
      float acc = 0;
      for (int n = 0; n < ss / 2; ++n) {  // each sample with its mirror: centred on the pixel
        const double x = std::fmod(0.5 + n * 0.7548776662466927, 1.0) - 0.5;
        const double y = std::fmod(0.5 + n * 0.5698402909980532, 1.0) - 0.5;
        acc += shade(i + x, j + y) + shade(i - x, j - y);
      }
      img[size_t(j) * w + i] = kDark + (kBright - kDark) * acc / ss;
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
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0, float(noise));
  Image out(w, h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i)
      out.at(i, j) = std::uint8_t(
          std::clamp(std::lround(img[size_t(j) * w + i] + (noise > 0 ? n(rng) : 0)), 0L, 255L));
  return out;
}

// A 2 x 2 checker target centred at c whose two edge lines have directions a1, a2 (radians),
// extending `size` and `size2` px along them from the centre, on a bright background.
struct XCorner {
  double cu, cv, a1, a2, size, size2;  // size2: extent along the second line, px
  // 1 bright, 0 dark, -1 outside the target.
  float shade(double u, double v) const {
    const double x = u - cu, y = v - cv;
    if (std::abs(x) > 2 * (size + size2) || std::abs(y) > 2 * (size + size2)) return -1;
    const double s1 = -std::sin(a1) * x + std::cos(a1) * y;  // side of line 1
    const double s2 = -std::sin(a2) * x + std::cos(a2) * y;  // side of line 2
    // Inside the parallelogram spanned by the two lines.
    const double det = std::sin(a2 - a1);
    const double t1 = s2 / -det, t2 = s1 / det;  // coordinates along the line directions
    if (std::abs(t1) > size || std::abs(t2) > size2) return -1;
    return (s1 > 0) == (s2 > 0) ? 0.0f : 1.0f;
  }
};

const SensorModel<double>& sensor() {
  static const SensorModel<double> m{SensorParams<double>{}};
  return m;
}

// Random X-corners on a ring about the image centre, at sub-pixel positions, shaped as the
// mirror images a checker target: one edge nearly radial and long (20..50 px), the other 40..90
// degrees off it and short (7..12 px along it), since azimuth gets far fewer pixels than
// elevation.
std::vector<XCorner> randomCorners(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<XCorner> cs;
  for (int k = 0; k < n; ++k) {
    const double az = 2 * kPi<double> * (k + 0.3 * unit(rng)) / n, r = 90 + 140 * unit(rng);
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

// Matches each true corner to the nearest extracted point; returns the errors (px), -1 if none
// within 2 px.
std::vector<double> errors(const std::vector<XCorner>& cs, const std::vector<ImagePoint>& pts) {
  std::vector<double> e;
  for (const XCorner& c : cs) {
    double best = 1e9;
    for (const ImagePoint& p : pts) best = std::min(best, std::hypot(p.u - c.cu, p.v - c.cv));
    e.push_back(best < 2 ? best : -1);
  }
  return e;
}

std::vector<ImagePoint> extractAll(const Image& img) {
  LandmarkExtractor ex(sensor(), ExtractorConfig{});
  std::vector<ImagePoint> pts(64);
  const int n = ex.extract(img.view(), pts);
  EXPECT_GE(n, 0);
  pts.resize(std::max(n, 0));
  return pts;
}

// Property: on clean anti-aliased X-corners every corner is found, within 0.05 px, and nothing
// else is reported.
TEST(Extraction, CleanCornersAreFoundToFiveHundredthsOfAPixel) {
  std::mt19937 rng(5);
  const auto cs = randomCorners(rng, 16);
  const auto pts = extractAll(render([&](double u, double v) { return shadeOf(cs, u, v); }, 0, 0));
  double worst = 0;
  for (double e : errors(cs, pts)) {
    ASSERT_GE(e, 0) << "a corner was missed";
    worst = std::max(worst, e);
  }
  std::printf("clean: worst error %.4f px over %zu corners\n", worst, cs.size());
  EXPECT_LT(worst, 0.05);
  EXPECT_EQ(pts.size(), cs.size());
}

// Property: with the recorded frames' optics blur (0.7 px) and noise (2 grey levels) all corners
// are still found, with an RMS error below 0.05 px and none off by 0.1 px.
TEST(Extraction, BlurredNoisyCornersStaySubPixel) {
  std::mt19937 rng(8);
  double sum2 = 0, worst = 0;
  int n = 0;
  for (int trial = 0; trial < 3; ++trial) {
    const auto cs = randomCorners(rng, 16);
    const auto pts = extractAll(
        render([&](double u, double v) { return shadeOf(cs, u, v); }, 0.7, 2.0, 100 + trial));
    for (double e : errors(cs, pts)) {
      ASSERT_GE(e, 0) << "a corner was missed";
      sum2 += e * e, worst = std::max(worst, e), ++n;
    }
    EXPECT_EQ(pts.size(), cs.size());
  }
  std::printf("blur 0.7 + noise 2: RMS %.4f px, worst %.4f px over %d corners\n",
              std::sqrt(sum2 / n), worst, n);
  EXPECT_LT(std::sqrt(sum2 / n), 0.05);
  EXPECT_LT(worst, 0.1);
}

// Property: with fewer output slots than corners, the points returned are the strongest ones,
// strongest first: the same as the head of the full list.
TEST(Extraction, FewerSlotsKeepTheStrongest) {
  std::mt19937 rng(11);
  const auto cs = randomCorners(rng, 16);
  const Image img = render([&](double u, double v) { return shadeOf(cs, u, v); }, 0.7, 2.0, 7);
  const auto all = extractAll(img);
  ASSERT_EQ(all.size(), cs.size());
  for (size_t k = 1; k < all.size(); ++k) EXPECT_GE(all[k - 1].strength, all[k].strength);
  LandmarkExtractor ex(sensor(), ExtractorConfig{});
  for (int slots : {1, 5, 15}) {
    std::vector<ImagePoint> few(slots);
    ASSERT_EQ(ex.extract(img.view(), few), slots);
    for (int k = 0; k < slots; ++k) {
      EXPECT_EQ(few[k].u, all[k].u) << slots << " slots, point " << k;
      EXPECT_EQ(few[k].v, all[k].v) << slots << " slots, point " << k;
    }
  }
}

// Property: motifs that are not X-corners — discs, squares (L-corners), triangles, bars,
// T-junctions, rings — give no point.
TEST(Extraction, OtherMotifsAreRejected) {
  const auto shade = [](double u, double v) -> float {
    const double x = u - 384, y = v - 288, r = std::hypot(x, y), az = std::atan2(y, x);
    if (r < 80 || r > 240) return 1;
    const int sector = int(std::floor((az + kPi<double>) / (2 * kPi<double>)*12));
    const double lr = std::fmod(r - 80, 55), la = std::fmod(az + 4 * kPi<double>, kPi<double> / 6);
    const double tx = la * r, ty = lr;  // local, px: tangential and radial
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
  };
  const auto pts = extractAll(render(shade, 0.7, 2.0));
  for (const ImagePoint& p : pts) ADD_FAILURE() << "spurious point at " << p.u << ", " << p.v;
}

// Property: with the housing black around the mirror disc, an X-corner straddling the rim (3 px
// inside it) and one on the housing give no point, while one well inside is found; a frame of
// the wrong size is refused.
TEST(Extraction, SearchRegionAndFrameSize) {
  const SensorModel<double>& m = sensor();
  Vec2<double> apex;
  ASSERT_TRUE(projectPinhole(m.params(), m.params().ct, &apex));
  const std::vector<XCorner> cs = {{60, 60, 0.2, 1.5, 10, 10},
                                   {apex.x() + 262, apex.y(), 0.1, 1.6, 10, 10},
                                   {apex.x() - 150, apex.y(), 0.1, 1.6, 10, 10}};
  const auto pts = extractAll(render(
      [&](double u, double v) {
        Ray<double> ray;
        return backProjectCone(m, Vec2<double>(u, v), &ray) ? shadeOf(cs, u, v) : 0.0f;
      },
      0.7, 0));
  ASSERT_EQ(pts.size(), 1u);
  EXPECT_NEAR(pts[0].u, cs[2].cu, 0.05);
  EXPECT_NEAR(pts[0].v, cs[2].cv, 0.05);
  LandmarkExtractor ex(m, ExtractorConfig{});
  Image small(320, 240);
  std::vector<ImagePoint> out(8);
  EXPECT_EQ(ex.extract(small.view(), out), -1);
}

}  // namespace
}  // namespace syclop
