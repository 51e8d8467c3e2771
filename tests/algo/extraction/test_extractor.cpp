// X-corner extraction on synthetic frames: sub-pixel accuracy under blur and noise, rejection of
// motifs that are not X-corners, and the search region.
#include <gtest/gtest.h>

#include <random>

#include "syclop/algo/sensor/camera.hpp"
#include "syclop/algo/sensor/exact_model.hpp"
#include "synthetic_frames.hpp"

namespace syclop {
namespace {

using test::errors;
using test::randomCorners;
using test::render;
using test::sensor;
using test::shadeOf;
using test::XCorner;

std::vector<ImagePoint> extractAll(const Image& img) {
  LandmarkExtractor ex(sensor(), ExtractorConfig{});
  return test::extractAll(ex, img);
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
  double sum2 = 0;
  double worst = 0;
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
  const auto pts = extractAll(render(test::otherMotifs, 0.7, 2.0));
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
