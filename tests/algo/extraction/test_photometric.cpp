// Photometric invariance of the X-corner extraction on synthetic frames: targets of 25 to 200
// grey levels under offsets, gamma, vignetting and clipped whites, with noise, are found to a
// fraction of a pixel, and motifs that are not X-corners stay rejected under the same conditions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "synthetic_frames.hpp"

namespace syclop {
namespace {

using test::Photometry;

// Vignetting to 45 % at the rim of the mirror disc (265 px from the centre), quadratic in r.
double vignette(int i, int j) {
  const double r2 = (std::pow(i - 384.0, 2) + std::pow(j - 288.0, 2)) / (265.0 * 265.0);
  return 1 - 0.55 * std::min(r2, 1.0);
}
// The least vignetting factor over the corners of randomCorners() (radius 230 at most).
const double kLeastVignette = 1 - 0.55 * std::pow(230.0 / 265.0, 2);

// A mapping from the scene's shade (0 dark .. 1 bright, blurred by the optics) to grey levels,
// built so that every target's dark and bright squares are `contrast` grey levels apart or more.
struct Condition {
  std::string name;
  std::function<Photometry(double contrast)> make;
};

std::vector<Condition> conditions() {
  // A gamma curve on an exposure that is linear in the shade, with the final dark and bright
  // levels dark, dark + contrast.
  const auto gammaCurve = [](double gamma) {
    return [gamma](double c) -> Photometry {
      const double dark = 30;
      const double lo = 255 * std::pow(dark / 255, 1 / gamma);
      const double hi = 255 * std::pow((dark + c) / 255, 1 / gamma);
      return [=](double s, int, int) { return 255 * std::pow((lo + (hi - lo) * s) / 255, gamma); };
    };
  };
  return {
      {"black 0", [](double c) -> Photometry { return [c](double s, int, int) { return c * s; }; }},
      {"black 30",
       [](double c) -> Photometry { return [c](double s, int, int) { return 30 + c * s; }; }},
      {"black 55",
       [](double c) -> Photometry { return [c](double s, int, int) { return 55 + c * s; }; }},
      {"gamma 1/2.2", gammaCurve(1 / 2.2)},
      {"gamma 2.2", gammaCurve(2.2)},
      // Gain raised so that the most vignetted corner keeps the contrast (whites may clip).
      {"vignetting 45 %",
       [](double c) -> Photometry {
         return
             [c](double s, int i, int j) { return 10 + vignette(i, j) * (c / kLeastVignette) * s; };
       }},
      // The bright squares exposed at twice the contrast, clipped at 255.
      {"clipped whites",
       [](double c) -> Photometry {
         return [c](double s, int, int) { return std::min(255.0, 255 - c + 2 * c * s); };
       }},
  };
}

// 16 random corners and their shade with the recorded frames' optics blur (0.7 px), rendered once.
struct Corners {
  std::vector<test::XCorner> cs;
  std::vector<float> shade;
};
const Corners& corners() {
  static const Corners c = [] {
    std::mt19937 rng(21);
    Corners k;
    k.cs = test::randomCorners(rng, 16);
    k.shade = test::renderShade([&](double u, double v) { return test::shadeOf(k.cs, u, v); }, 0.7);
    return k;
  }();
  return c;
}

constexpr double kContrasts[] = {25, 40, 80, 200};
constexpr double kNoises[] = {0, 1.5, 3};

// Property: under every condition, contrast (25 .. 200 grey levels) and noise (0 .. 3 grey
// levels), every corner is found and nothing else, within 0.15 px while the noise is at most
// 7.5 % of the contrast (3 grey levels at 40) and within 0.35 px at 25 grey levels and noise 3,
// where the noise's own share is most of the error; the worst error per condition is printed.
TEST(ExtractionPhotometry, CornersAreFoundUnderEveryCondition) {
  const auto& [cs, shade] = corners();
  LandmarkExtractor ex(test::sensor(), ExtractorConfig{});
  unsigned seed = 1;
  for (const Condition& cond : conditions())
    for (const double contrast : kContrasts) {
      double worst = 0;
      for (const double noise : kNoises) {
        const auto pts =
            test::extractAll(ex, test::toFrame(shade, cond.make(contrast), noise, ++seed));
        const double tolerance = noise <= 0.075 * contrast ? 0.15 : 0.35;
        for (const double e : test::errors(cs, pts)) {
          EXPECT_GE(e, 0) << cond.name << ", contrast " << contrast << ", noise " << noise
                          << ": a corner was missed";
          EXPECT_LE(e, tolerance) << cond.name << ", contrast " << contrast << ", noise " << noise;
          worst = std::max(worst, e);
        }
        EXPECT_EQ(pts.size(), cs.size())
            << cond.name << ", contrast " << contrast << ", noise " << noise;
      }
      std::printf("%-16s contrast %3.0f: worst %.3f px over noise 0, 1.5, 3 (sigma read %.2f)\n",
                  cond.name.c_str(), contrast, worst, ex.lastNoiseSigma());
    }
}

// Property: discs, squares (L-corners), triangles, bars, T-junctions and rings give no point
// under any condition, contrast or noise.
TEST(ExtractionPhotometry, OtherMotifsAreRejectedUnderEveryCondition) {
  const auto shade = test::renderShade(test::otherMotifs, 0.7);
  LandmarkExtractor ex(test::sensor(), ExtractorConfig{});
  unsigned seed = 100;
  for (const Condition& cond : conditions())
    for (const double contrast : kContrasts)
      for (const double noise : kNoises) {
        const auto pts =
            test::extractAll(ex, test::toFrame(shade, cond.make(contrast), noise, ++seed));
        for (const ImagePoint& p : pts)
          ADD_FAILURE() << cond.name << ", contrast " << contrast << ", noise " << noise
                        << ": spurious point at " << p.u << ", " << p.v;
      }
}

// Property: the noise read from a frame is the noise put in (within 15 % and 0.2, with the
// rounding's 0.29 grey level when there is noise), whatever the contrast, offset or gamma; with the
// whites clipped (most of the disc) the noise cannot be told from the motifs and is read as 0,
// which leaves the absolute floors.
TEST(ExtractionPhotometry, NoiseEstimate) {
  const std::vector<float>& shade = corners().shade;
  LandmarkExtractor ex(test::sensor(), ExtractorConfig{});
  for (const Condition& cond : conditions())
    for (const double noise : {0.0, 1.0, 2.5, 5.0}) {
      test::extractAll(ex, test::toFrame(shade, cond.make(80), noise, 7));
      const bool clipped = cond.name == "clipped whites";
      const double expected = clipped || noise == 0 ? 0 : std::hypot(noise, 0.29);
      EXPECT_NEAR(ex.lastNoiseSigma(), expected, 0.15 * expected + 0.2)
          << cond.name << ", noise " << noise;
    }
}

}  // namespace
}  // namespace syclop
