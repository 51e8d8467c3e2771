// Global localization on the office floor (issue 13) at poses drawn at random over its whole
// free floor, tilted, from the points a sensor there would see: the exact projections of the
// landmarks the scene does not hide and whose squares are large enough to be found, plus
// clutter. Point level, so hundreds of poses take seconds; the recorded frames are
// `experiment office`'s.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "localizer_fixture.hpp"
#include "syclop/algo/simulator/bvh.hpp"
#include "syclop/algo/simulator/landmark_sight.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/hal/localizer_loader.hpp"

namespace syclop {
namespace {

using test::addSpurious;
using test::angleErrorDeg;
using test::planarErrorMm;

// Property: a sensor anywhere on the free floor (300 mm clear of the walls), turned at random,
// tilted by up to `maxTiltDeg` in any direction and 505..518 mm high, sees the landmarks it
// sees (noise 0.05 px) and 5 clutter points. Returns the counts of poses tried, right (planar
// <= 5 mm, every angle <= 0.1 degree) and confidently wrong (valid, > 50 mm or > 1 degree off),
// and the worst planar error of the right ones.
struct Tally {
  int tried = 0, right = 0, wrong = 0;
  double worst = 0, worstMs = 0;
};

Tally runPoses(double maxTiltDeg, int poses, std::uint32_t seed) {
  Tally t;
  auto engine =
      loadLocalizer(SYCLOP_SOURCE_DIR "/board/sensors/syclop-paper.toml", SYCLOP_OFFICE_MAP, "");
  auto map = loadMap(SYCLOP_OFFICE_MAP);
  if (!engine || !map) {
    ADD_FAILURE() << "office floor missing (made by the tests/app build): "
                  << (engine ? map.error().message : engine.error().message);
    return t;
  }
  const SensorModel<double> model((*engine)->sensor);
  const Bvh bvh(map->scene);
  Localizer& loc = *(*engine)->localizer;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(100, 11900), y(100, 7900), z(505, 518),
      turn(0, 2 * kPi<double>), tilt(0, degToRad(maxTiltDeg));
  std::normal_distribution<double> noise(0, 0.05);
  while (t.tried < poses) {
    Pose<double> truth;
    truth.t << x(rng), y(rng), z(rng);
    if (!isFreeFloor(bvh, truth.t.head<2>(), truth.t.z(), 300)) continue;
    const double tau = tilt(rng);
    const double dir = turn(rng);
    truth.r << tau * std::cos(dir), tau * std::sin(dir), turn(rng);
    std::vector<ImagePoint> pts;
    for (const Landmark& l : (*engine)->landmarks) {
      Vec2<double> px;
      if (landmarkSight(model, bvh, truth, l, SightOptions{}, &px) == Sight::kVisible)
        pts.push_back({float(px.x() + noise(rng)), float(px.y() + noise(rng)), 1000});
    }
    ++t.tried;
    addSpurious(&pts, 5, rng);
    std::shuffle(pts.begin(), pts.end(), rng);
    const LocalizeResult r = loc.locatePoints(pts);
    const double planar = planarErrorMm(r.pose, truth);
    const double angle = angleErrorDeg(r.pose, truth);
    t.worstMs = std::max(t.worstMs, (r.searchUs + r.refineUs + r.solveUs) / 1000);
    if (r.valid && (planar > 50 || angle > 1)) {
      ++t.wrong;
      ADD_FAILURE() << "pose (" << truth.t.x() << ", " << truth.t.y() << ", tilt " << radToDeg(tau)
                    << " deg): valid but " << planar << " mm, " << angle << " deg off; pose "
                    << r.pose.t.transpose() << " r " << r.pose.r.transpose() * 57.3 << " truth r "
                    << truth.r.transpose() * 57.3 << " inliers " << r.inliers << " rms " << r.rmsPx
                    << " points " << pts.size();
    } else if (r.valid && planar <= 5 && angle <= 0.1) {
      ++t.right;
      t.worst = std::max(t.worst, planar);
    } else {
      std::printf("pose (%.0f, %.0f mm, tilt %.2f deg, %zu points): %s\n", truth.t.x(), truth.t.y(),
                  radToDeg(tau), pts.size(), localizeStatusName(r.status));
    }
  }
  return t;
}

// Within the tilt sweep's reach (LocalizerConfig::maxTiltDeg, 2.4 degrees): every pose but a
// few right, none wrong. Measured on this seed: 199 of 200 right (the other in the corridor,
// 13 landmarks in sight: too few matched), worst 2.40 mm, 0 wrong; within 1.2 degrees, 1095 of
// 1100 right on other seeds and none wrong.
TEST(OfficeFloor, TiltedPosesAreLocalizedGlobally) {
  const Tally t = runPoses(2.4, 200, 1313);
  std::printf(
      "office, tilt <= 2.4 deg: %d/%d right (worst %.3f mm), %d confidently wrong, "
      "slowest %.1f ms\n",
      t.right, t.tried, t.worst, t.wrong, t.worstMs);
  EXPECT_EQ(t.wrong, 0);
  EXPECT_GE(t.right, t.tried - 2);
  EXPECT_LE(t.worst, 5.0);  // 2x the measured 2.40 mm
}

// Beyond the sweep (up to 4 degrees): poses refused with their reason, never wrong. Measured:
// 52 of 60 right, the 8 refused tilted 2.8 to 4 degrees.
TEST(OfficeFloor, PosesTiltedBeyondTheSweepAreRefusedNotWrong) {
  const Tally t = runPoses(4.0, 60, 1717);
  std::printf("office, tilt <= 4 deg: %d/%d right, %d confidently wrong, slowest %.1f ms\n",
              t.right, t.tried, t.wrong, t.worstMs);
  EXPECT_EQ(t.wrong, 0);
}

}  // namespace
}  // namespace syclop
