// Localization end to end on the recorded frames: the accuracy targets of the localization
// issue (paper: 17 mm and 0.3 degrees at worst), global and tracking, and robustness to hidden
// landmarks and clutter.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "localizer_fixture.hpp"
#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {
namespace {

using test::addSpurious;
using test::angleErrorDeg;
using test::expectWithin;
using test::Limits;
using test::paperLab;
using test::planarErrorMm;
using test::rzErrorDeg;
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

// The extracted points of a frame, split into those at a landmark (index = landmark) and the
// rest.
struct Split {
  std::vector<int> landmarkOf;  // per point: landmark index or -1
};
Split splitPoints(const std::vector<ImagePoint>& pts, const Pose<double>& truth) {
  const SensorModel<double> m(paperLab().sensor);
  const PoseTransform<double> tf(truth);
  Split s;
  for (const ImagePoint& p : pts) {
    int which = -1;
    for (size_t l = 0; l < paperLab().landmarks.size(); ++l) {
      Vec2<double> px;
      if (projectExact(m, tf, paperLab().landmarks[l].position, &px) == Visibility::kSeen &&
          std::hypot(px.x() - p.u, px.y() - p.v) < 1.5)
        which = int(l);
    }
    s.landmarkOf.push_back(which);
  }
  return s;
}

// Robustness (point level, on every Table 4 frame, 5 random draws each): with 2 of the 12
// landmarks hidden and 10 spurious points every pose is valid and within 15 mm (and within 5 mm,
// twice the measured worst); with 6 hidden the pose is either not valid or within 15 mm - never
// a confident wrong pose.
TEST(Localizer, HiddenLandmarksAndClutter) {
  const auto frames = test::recordedFrames("table4");
  Localizer loc(SensorModel<double>(paperLab().sensor), paperLab().landmarks, paperLab().base(),
                LocalizerConfig{});
  std::mt19937 rng(42);
  constexpr int kDraws = 5;
  int validWith2 = 0;
  int trials2 = 0;
  int confidentWrong6 = 0;
  int valid6 = 0;
  int trials6 = 0;
  double worst2 = 0;
  for (const auto& f : frames) {
    loc.locate(f.image.view());
    const std::vector<ImagePoint> all(loc.lastPoints().begin(), loc.lastPoints().end());
    const Split split = splitPoints(all, f.truth.pose);
    for (int hidden : {2, 6})
      for (int draw = 0; draw < kDraws; ++draw) {
        std::vector<int> order(paperLab().landmarks.size());
        std::iota(order.begin(), order.end(), 0);
        std::shuffle(order.begin(), order.end(), rng);
        std::vector<ImagePoint> pts;
        for (size_t i = 0; i < all.size(); ++i) {
          const int l = split.landmarkOf[i];
          if (l >= 0 &&
              std::find(order.begin(), order.begin() + hidden, l) != order.begin() + hidden)
            continue;
          pts.push_back(all[i]);
        }
        addSpurious(&pts, 10, rng);
        std::shuffle(pts.begin(), pts.end(), rng);
        const LocalizeResult r = loc.locatePoints(pts);
        const double e = planarErrorMm(r.pose, f.truth.pose);
        if (hidden == 2) {
          ++trials2;
          validWith2 += r.valid;
          EXPECT_TRUE(r.valid) << "frame " << f.truth.frame
                               << ", 2 hidden: " << localizeStatusName(r.status);
          if (r.valid) {
            worst2 = std::max(worst2, e);
            EXPECT_LE(e, 15.0) << "frame " << f.truth.frame;
          }
        } else {
          ++trials6;
          valid6 += r.valid;
          if (r.valid && e > 15.0) {
            ++confidentWrong6;
            ADD_FAILURE() << "frame " << f.truth.frame << ": valid but " << e << " mm off";
          }
        }
      }
  }
  std::printf(
      "2 hidden + 10 spurious: %d/%d valid, worst %.3f mm; 6 hidden + 10 spurious: "
      "%d/%d valid, %d confidently wrong\n",
      validWith2, trials2, worst2, valid6, trials6, confidentWrong6);
  EXPECT_EQ(validWith2, trials2);
  EXPECT_LE(worst2, 5.0);  // 2x the measured 2.39 mm
  EXPECT_EQ(confidentWrong6, 0);
}

// Property (point level): global localization with no prior for a sensor tilted up to 5 degrees
// in any direction and up to 30 mm off the base's height, from the exact projections of the
// landmarks it sees (noise 0.02 px) plus 5 spurious points: over 300 random poses of the central
// floor, at least 99 % valid and right (planar <= 5 mm, every angle <= 0.1 degree; the right
// ones within twice the measured worst planar error), and never a valid pose more than 50 mm or
// 1 degree off. The base is built level at 511.5 mm: the base
// search alone loses such frames (2 degrees: 2 of 8), the bearing search brings them back.
TEST(Localizer, TiltedAndRaisedSensorsAreLocalizedGlobally) {
  const SensorModel<double> model(paperLab().sensor);
  Localizer loc(model, paperLab().landmarks, paperLab().base(), LocalizerConfig{});
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> x(600, 2000), y(500, 1500), turn(0, 2 * kPi<double>),
      tilt(0, degToRad(5.0)), dz(-30, 30);
  std::normal_distribution<double> noise(0, 0.02);
  constexpr int kPoses = 300;
  int right = 0;
  int confidentWrong = 0;
  int tried = 0;
  double worst = 0;
  for (int k = 0; k < kPoses; ++k) {
    Pose<double> truth;
    const double t = tilt(rng);
    const double dir = turn(rng);
    truth.t << x(rng), y(rng), 511.5 + dz(rng);
    truth.r << t * std::cos(dir), t * std::sin(dir), turn(rng);
    const PoseTransform<double> tf(truth);
    std::vector<ImagePoint> pts;
    for (const Landmark& l : paperLab().landmarks) {
      Vec2<double> px;
      if (projectExact(model, tf, l.position, &px) != Visibility::kSeen) continue;
      pts.push_back({float(px.x() + noise(rng)), float(px.y() + noise(rng)), 1000});
    }
    if (pts.size() < 9) continue;  // the solver needs 8 inliers; keep one to spare
    ++tried;
    addSpurious(&pts, 5, rng);
    std::shuffle(pts.begin(), pts.end(), rng);
    const LocalizeResult r = loc.locatePoints(pts);
    const double planar = planarErrorMm(r.pose, truth);
    const double angle = angleErrorDeg(r.pose, truth);
    if (r.valid && (planar > 50 || angle > 1)) {
      ++confidentWrong;
      ADD_FAILURE() << "pose " << k << ": valid but " << planar << " mm, " << angle << " deg off";
    }
    if (r.valid && planar <= 5 && angle <= 0.1) {
      ++right;
      worst = std::max(worst, planar);
    }
  }
  std::printf("tilt <= 5 deg, height +-30 mm: %d/%d right (worst %.3f mm), %d confidently wrong\n",
              right, tried, worst, confidentWrong);
  EXPECT_GE(tried, 250);
  EXPECT_GE(right, int(std::ceil(0.99 * tried)));  // measured 300 of 300
  EXPECT_LE(worst, 0.65);                          // 2x the measured 0.31 mm (the README's)
  EXPECT_EQ(confidentWrong, 0);
}

// The search budget (LocalizerConfig::searchBudgetMs, what syclopd's loop sets): once spent,
// no fallback search starts, and a frame only they could solve is refused with its reason.
// Paper-lab poses tilted 3 to 5 degrees, which the level search alone mostly loses: with an
// exhausted budget (1 ns) fewer are valid than without one, and none wrong either way.
TEST(Localizer, SearchBudgetStopsTheFallbackSearches) {
  const SensorModel<double> model(paperLab().sensor);
  LocalizerConfig bounded;
  bounded.searchBudgetMs = 1e-6;
  Localizer unbounded(model, paperLab().landmarks, paperLab().base(), LocalizerConfig{});
  Localizer spent(model, paperLab().landmarks, paperLab().base(), bounded);
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> x(600, 2000), y(500, 1500), turn(0, 2 * kPi<double>),
      tilt(degToRad(3.0), degToRad(5.0));
  int validUnbounded = 0;
  int validSpent = 0;
  for (int k = 0; k < 20; ++k) {
    Pose<double> truth;
    const double t = tilt(rng);
    const double dir = turn(rng);
    truth.t << x(rng), y(rng), 511.5;
    truth.r << t * std::cos(dir), t * std::sin(dir), turn(rng);
    std::vector<ImagePoint> pts;
    for (const Landmark& l : paperLab().landmarks) {
      Vec2<double> px;
      if (projectExact(model, PoseTransform<double>(truth), l.position, &px) == Visibility::kSeen)
        pts.push_back({float(px.x()), float(px.y()), 1000});
    }
    for (Localizer* loc : {&unbounded, &spent}) {
      const LocalizeResult r = loc->locatePoints(pts);
      if (!r.valid) continue;
      (loc == &unbounded ? validUnbounded : validSpent) += 1;
      EXPECT_LE(planarErrorMm(r.pose, truth), 5.0) << "pose " << k;
    }
  }
  std::printf("tilted 3..5 deg: %d/20 valid without a budget, %d/20 with it spent\n",
              validUnbounded, validSpent);
  EXPECT_GE(validUnbounded, 19);
  EXPECT_LT(validSpent, validUnbounded);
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
