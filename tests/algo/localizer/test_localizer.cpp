// Localization end to end on the recorded frames: the accuracy targets of the localization
// issue (paper: 17 mm and 0.3 degrees at worst), global and tracking. The properties over
// hundreds of poses (hidden landmarks and clutter, tilted and raised sensors) are in
// test_localizer_properties.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "localizer_fixture.hpp"
#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {
namespace {

using test::expectWithin;
using test::Limits;
using test::paperLab;
using test::Stats;

// Every frame of a recorded set located with no prior (each expected valid), and their errors.
Stats locateEachWithoutPrior(const char* set, std::size_t expectedFrames) {
  const auto frames = test::recordedFrames(set);
  EXPECT_EQ(frames.size(), expectedFrames) << set;
  Localizer loc(SensorModel<double>(paperLab().sensor), paperLab().landmarks, paperLab().base(),
                LocalizerConfig{});
  Stats s;
  for (const auto& f : frames) {
    const LocalizeResult r = loc.locate(f.image.view());
    EXPECT_TRUE(r.valid) << set << " frame " << f.truth.frame << ": "
                         << localizeStatusName(r.status);
    s.add(r, f.truth.pose);
  }
  s.print(set);
  return s;
}

// Table 4 measured: 0.183 mm worst, 0.080 mm RMS, rz 0.0031, z 0.061 mm, rx/ry 0.0015 degree.
constexpr Limits kTable4Limits{0.37, 0.16, 0.0065, 0.12, 0.003};

// Property: on every recorded frame, each landmark the mirror shows is extracted, within 0.15 px
// of its exact projection (the frames carry optics blur and noise; the search starts on a half-
// resolution image, so this also guards what that coarser search might miss).
TEST(Localizer, ExtractionFindsEveryLandmarkOfTheRecordedFrames) {
  const SensorModel<double> m(paperLab().sensor);
  LandmarkExtractor ex(m, ExtractorConfig{});
  std::vector<ImagePoint> pts(kMaxSetPoints);
  double worst = 0;
  int seen = 0;
  int others = 0;
  for (const char* set : {"table4", "random"})
    for (const auto& f : test::recordedFrames(set)) {
      const int n = ex.extract(f.image.view(), pts);
      ASSERT_GE(n, 0);
      const PoseTransform<double> tf(f.truth.pose);
      int matched = 0;
      for (const Landmark& l : paperLab().landmarks) {
        Vec2<double> px;
        if (projectExact(m, tf, l.position, &px) != Visibility::kSeen) continue;
        ++seen;
        double best = 1e9;
        for (int k = 0; k < n; ++k)
          best = std::min(best, std::hypot(pts[k].u - px.x(), pts[k].v - px.y()));
        EXPECT_LT(best, 0.15) << set << " frame " << f.truth.frame << ": landmark " << l.id
                              << " at " << px.x() << ", " << px.y();
        worst = std::max(worst, best);
        matched += best < 0.15;
      }
      others += n - matched;
    }
  std::printf("%d landmarks seen, worst extraction error %.3f px; %d other points\n", seen, worst,
              others);
  EXPECT_GE(seen, 41 * 12);
}

// Property: every Table 4 frame is localized without a prior, within the localization issue's
// targets (5 mm max, 2 mm RMS, 0.1 degree in rz) and within the regression limits in all six
// coordinates (the README states 0.18 mm).
TEST(Localizer, Table4FramesMeetTheTargets) {
  const Stats s = locateEachWithoutPrior("table4", 21);
  EXPECT_EQ(s.valid, 21);
  EXPECT_LE(s.maxPlanar, 5.0);  // the targets
  EXPECT_LE(s.rms(), 2.0);
  EXPECT_LE(s.maxRz, 0.1);
  expectWithin(s, kTable4Limits, "table4");
}

// Property: global localization with no prior of the recorded random frames (any rz, tilts up
// to 1 degree; chosen by regenerate.sh where all twelve landmarks are well placed in the image,
// so the easy part of the floor; RandomFloorPosesAreRightOrRefused covers the rest): all valid,
// within the 10 mm, and within the regression limits (measured 0.111 mm worst, 0.055 mm
// RMS, rz 0.0020, z 0.068 mm, rx/ry 0.0016 degree).
TEST(Localizer, RandomFramesGlobal) {
  const Stats s = locateEachWithoutPrior("random", 20);
  EXPECT_EQ(s.valid, 20);
  EXPECT_LE(s.maxPlanar, 10.0);  // the target
  expectWithin(s, {0.22, 0.11, 0.004, 0.14, 0.0035}, "random");
}

// Property: as a sequence, every frame after the first is solved from the previous pose
// (tracking), with the same accuracy as the global search (the same limits, RMS included).
TEST(Localizer, TrackingTheTable4Sequence) {
  const auto frames = test::recordedFrames("table4");
  Localizer loc(SensorModel<double>(paperLab().sensor), paperLab().landmarks, paperLab().base(),
                LocalizerConfig{});
  Stats s;
  Pose<double> prior;
  bool have = false;
  int tracked = 0;
  for (const auto& f : frames) {
    const LocalizeResult r = loc.locate(f.image.view(), have ? &prior : nullptr);
    s.add(r, f.truth.pose);
    tracked += r.tracked;
    have = r.valid;
    prior = r.pose;
  }
  s.print("table4 tracked");
  EXPECT_EQ(s.valid, 21);
  EXPECT_EQ(tracked, 20);
  EXPECT_LE(s.maxPlanar, 5.0);  // the targets
  EXPECT_LE(s.rms(), 2.0);
  EXPECT_LE(s.maxRz, 0.1);
  expectWithin(s, kTable4Limits, "table4 tracked");
}

// Property: frames that cannot be localized say why: a frame of the wrong size, a black frame.
TEST(Localizer, UnusableFramesAreReported) {
  Localizer loc(SensorModel<double>(paperLab().sensor), paperLab().landmarks, paperLab().base(),
                LocalizerConfig{});
  const Image small(320, 240), black(768, 576);
  LocalizeResult r = loc.locate(small.view());
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.status, LocalizeStatus::kBadFrame);
  r = loc.locate(black.view());
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.status, LocalizeStatus::kTooFewPoints);
}

}  // namespace
}  // namespace syclop
