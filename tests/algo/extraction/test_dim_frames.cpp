// The extraction and the localizer on the recorded Table 4 frames degraded as a dim camera would
// take them (issue 12, item 1): every landmark found within 0.15 px of its exact projection and
// every frame localized, whatever the gain, black level, vignetting, gamma and noise.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "../localizer/localizer_fixture.hpp"
#include "syclop/algo/sensor/camera.hpp"
#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {
namespace {

// A camera's photometry applied to a recorded frame (whose grey levels stand for the light):
// exposure = black + gain * vignette(r) * 255 (in / 255)^inGamma, then the gamma curve
// out = 255 (exposure / 255)^gamma, plus Gaussian noise of `noise` grey levels, rounded and
// clipped to 0 .. 255. vignette(r) falls quadratically from 1 at the apex image to `rim` at
// 265 px (the mirror's rim).
struct Camera {
  double gain = 1;
  double black = 0;
  double rim = 1;
  double gamma = 1;
  double noise = 0;
  double inGamma = 1;
};

Image degrade(const Image& in, const Camera& cam, double apexU, double apexV, unsigned seed) {
  Image out(in.width(), in.height());
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 1);
  for (int j = 0; j < in.height(); ++j)
    for (int i = 0; i < in.width(); ++i) {
      const double r2 = (std::pow(i - apexU, 2) + std::pow(j - apexV, 2)) / (265.0 * 265.0);
      const double vignette = 1 - (1 - cam.rim) * std::min(r2, 1.0);
      const double light = 255 * std::pow(in.at(i, j) / 255.0, cam.inGamma);
      const double exposure = std::max(cam.black + cam.gain * vignette * light, 0.0);
      const double g = 255 * std::pow(exposure / 255, cam.gamma) + cam.noise * noise(rng);
      out.at(i, j) = std::uint8_t(std::clamp(std::lround(g), 0L, 255L));
    }
  return out;
}

struct Outcome {
  double worstPx = 0;
  double worstPlanarMm = 0;
  double leastContrast = 1e9;  // of the landmarks' rings, grey levels
  int seen = 0;
  int found = 0;
  int valid = 0;
  int frames = 0;
};

// Every Table 4 frame degraded by cam: the landmarks the extractor finds within 0.15 px of their
// exact projections, and the frame localized without a prior.
Outcome run(const Camera& cam) {
  const test::PaperLab& lab = test::paperLab();
  const SensorModel<double> m(lab.sensor);
  Vec2<double> apex;
  EXPECT_TRUE(projectPinhole(m.params(), m.params().ct, &apex));
  LandmarkExtractor ex(m, ExtractorConfig{});
  Localizer loc(m, lab.landmarks, lab.base(), LocalizerConfig{});
  std::vector<ImagePoint> pts(kMaxSetPoints);
  Outcome o;
  for (const auto& f : test::recordedFrames("table4")) {
    const Image img = degrade(f.image, cam, apex.x(), apex.y(), 1000 + unsigned(f.truth.frame));
    const int n = ex.extract(img.view(), pts);
    EXPECT_GE(n, 0);
    const PoseTransform<double> tf(f.truth.pose);
    for (const Landmark& l : lab.landmarks) {
      Vec2<double> px;
      if (projectExact(m, tf, l.position, &px) != Visibility::kSeen) continue;
      ++o.seen;
      double best = 1e9;
      for (int k = 0; k < n; ++k)
        best = std::min(best, std::hypot(pts[k].u - px.x(), pts[k].v - px.y()));
      EXPECT_LT(best, 0.15) << "frame " << f.truth.frame << ": landmark " << l.id << " at "
                            << px.x() << ", " << px.y();
      if (best < 0.15) ++o.found, o.worstPx = std::max(o.worstPx, best);
    }
    const LocalizeResult r = loc.locate(img.view());
    EXPECT_TRUE(r.valid) << "frame " << f.truth.frame << ": " << localizeStatusName(r.status);
    ++o.frames;
    if (r.valid) {
      ++o.valid;
      o.worstPlanarMm = std::max(o.worstPlanarMm, test::planarErrorMm(r.pose, f.truth.pose));
    }
  }
  std::printf(
      "gain %.3g black %.0f rim %.0f %% gamma %.3g (input %.3g) noise %.1f: %d/%d landmarks "
      "within 0.15 px (worst %.3f px), %d/%d frames valid, worst planar %.3f mm\n",
      cam.gain, cam.black, 100 * cam.rim, cam.gamma, cam.inGamma, cam.noise, o.found, o.seen,
      o.worstPx, o.valid, o.frames, o.worstPlanarMm);
  return o;
}

// Property: the under-exposed camera (gain 0.45, black level 12, vignetting to 45 % at
// the rim, gamma 1/2.2, noise 2.5 grey levels: 55 to 95 grey levels between the targets' squares)
// loses no landmark and no frame, within 0.15 px and 5 mm.
TEST(ExtractionDimFrames, UnderExposedCameraLosesNothing) {
  const Outcome o = run({.gain = 0.45, .black = 12, .rim = 0.45, .gamma = 1 / 2.2, .noise = 2.5});
  EXPECT_EQ(o.found, o.seen);
  EXPECT_GE(o.seen, 21 * 12);
  EXPECT_EQ(o.valid, o.frames);
  EXPECT_LE(o.worstPlanarMm, 5.0);
}

// Property: the same with the gamma on the frame before the gain and the black level, the
// darker reading of the issue (30 to 70 grey levels between the squares).
TEST(ExtractionDimFrames, GammaBeforeGainLosesNothing) {
  const Outcome o =
      run({.gain = 0.45, .black = 12, .rim = 0.45, .gamma = 1, .noise = 2.5, .inGamma = 1 / 2.2});
  EXPECT_EQ(o.found, o.seen);
  EXPECT_EQ(o.valid, o.frames);
  EXPECT_LE(o.worstPlanarMm, 5.0);
}

// Property: at 25 grey levels between the targets' squares (gain 0.122 of the recorded frames'
// 205, black level 20, noise 1 grey level) every landmark is still found within 0.15 px and every
// frame localized within 5 mm.
TEST(ExtractionDimFrames, TwentyFiveGreyLevelTargets) {
  const Outcome o = run({.gain = 25.0 / 205, .black = 20, .rim = 1, .gamma = 1, .noise = 1});
  EXPECT_EQ(o.found, o.seen);
  EXPECT_GE(o.seen, 21 * 12);
  EXPECT_EQ(o.valid, o.frames);
  EXPECT_LE(o.worstPlanarMm, 5.0);
}

}  // namespace
}  // namespace syclop
