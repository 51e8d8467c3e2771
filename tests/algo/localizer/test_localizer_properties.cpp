// Properties of the localizer over hundreds of poses or draws, on paper-lab: hidden landmarks
// and clutter on the recorded frames, sensors tilted and off the base's height, and the search
// budget. Seconds here, minutes under qemu-user or a sanitizer, so label "frames" (host only),
// like the random-floor and office-floor tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "localizer_fixture.hpp"
#include "syclop/algo/sensor/exact_model.hpp"

namespace syclop {
namespace {

using test::addSpurious;
using test::angleErrorDeg;
using test::paperLab;
using test::planarErrorMm;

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

}  // namespace
}  // namespace syclop
