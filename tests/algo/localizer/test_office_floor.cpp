// Global localization on the office floor (issue 13) at poses drawn at random over its whole
// free floor, tilted, from the points a sensor there would see: the exact projections of the
// landmarks the scene does not hide and whose squares are large enough to be found, plus
// clutter. Point level, so hundreds of poses take seconds. And frames: the recorded drive's,
// each localized on its own (`experiment office` tracks them), and degraded ones rendered here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "localizer_fixture.hpp"
#include "syclop/algo/simulator/bvh.hpp"
#include "syclop/algo/simulator/landmark_sight.hpp"
#include "syclop/algo/simulator/renderer.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/truth_file.hpp"
#include "syclop/hal/localizer_loader.hpp"

namespace syclop {
namespace {

using test::addSpurious;
using test::angleErrorDeg;
using test::planarErrorMm;

// What the sensor meets at a random pose: a tilt up to maxTiltDeg in any direction, a person
// (or a cart) beside it hiding every landmark in one sector of `hiddenDeg` of the image, and
// `clutter` false points.
struct Conditions {
  double maxTiltDeg = 0;
  double hiddenDeg = 0;
  int clutter = 5;
};

struct Tally {
  int tried = 0, right = 0, wrong = 0;
  double worst = 0, worstMs = 0;
};

// The office floor's localizer (its base built in memory) and scene, loaded once.
struct Office {
  std::unique_ptr<LoadedLocalizer> engine;
  std::optional<Bvh> bvh;
};
Office& office() {
  static Office o = [] {
    Office x;
    auto engine =
        loadLocalizer(SYCLOP_SOURCE_DIR "/board/sensors/syclop-paper.toml", SYCLOP_OFFICE_MAP, "");
    auto map = loadMap(SYCLOP_OFFICE_MAP);
    if (engine && map) {
      x.engine = std::move(*engine);
      x.bvh.emplace(map->scene);
    }
    return x;
  }();
  return o;
}

// Property: a sensor anywhere on the free floor (300 mm clear of the walls), turned at random,
// 505..518 mm high, under `c`, sees the landmarks it sees (noise 0.05 px) but those hidden, and
// the clutter. Returns the counts of poses tried, right (planar <= 5 mm, every angle <= 0.1
// degree) and confidently wrong (valid, > 50 mm or > 1 degree off), and the worst planar error
// of the right ones.
Tally runPoses(const Conditions& c, int poses, std::uint32_t seed) {
  Tally t;
  Office& o = office();
  if (!o.engine) {
    ADD_FAILURE() << "office floor missing at " SYCLOP_OFFICE_MAP " (made by the tests/app build)";
    return t;
  }
  const SensorModel<double> model(o.engine->sensor);
  const Bvh& bvh = *o.bvh;
  Localizer& loc = *o.engine->localizer;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(100, 11900), y(100, 7900), z(505, 518),
      turn(0, 2 * kPi<double>), tilt(0, degToRad(c.maxTiltDeg));
  std::normal_distribution<double> noise(0, 0.05);
  while (t.tried < poses) {
    Pose<double> truth;
    truth.t << x(rng), y(rng), z(rng);
    if (!isFreeFloor(bvh, truth.t.head<2>(), truth.t.z(), 300)) continue;
    const double tau = tilt(rng);
    const double dir = turn(rng);
    truth.r << tau * std::cos(dir), tau * std::sin(dir), turn(rng);
    const double hiddenFrom = turn(rng);
    std::vector<ImagePoint> pts;
    for (const Landmark& l : o.engine->landmarks) {
      Vec2<double> px;
      if (landmarkSight(model, bvh, truth, l, SightOptions{}, &px) != Sight::kVisible) continue;
      const double angle =
          std::atan2(px.y() - test::kPaperApexPx.y(), px.x() - test::kPaperApexPx.x());
      if (radToDeg(wrapAngle(angle - hiddenFrom) + kPi<double>) < c.hiddenDeg) continue;
      pts.push_back({float(px.x() + noise(rng)), float(px.y() + noise(rng)), 1000});
    }
    ++t.tried;
    addSpurious(&pts, c.clutter, rng);
    std::shuffle(pts.begin(), pts.end(), rng);
    const LocalizeResult r = loc.locatePoints(pts);
    const double planar = planarErrorMm(r.pose, truth);
    const double angle = angleErrorDeg(r.pose, truth);
    t.worstMs = std::max(t.worstMs, (r.searchUs + r.refineUs + r.solveUs) / 1000);
    if (r.valid && (planar > 50 || angle > 1)) {
      ++t.wrong;
      ADD_FAILURE() << "pose (" << truth.t.x() << ", " << truth.t.y() << ", tilt " << radToDeg(tau)
                    << " deg): valid but " << planar << " mm, " << angle << " deg off; pose "
                    << r.pose.t.transpose() << " r " << radToDeg(1.0) * r.pose.r.transpose()
                    << " truth r " << radToDeg(1.0) * truth.r.transpose() << " inliers "
                    << r.inliers << " rms " << r.rmsPx << " points " << pts.size();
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
// few right, none wrong. Measured on this seed: 198 of 200 right (the others refused, too few
// matched), worst 2.78 mm, 0 wrong; within 1.2 degrees on seeds 1, 2 and 5, 1197 of 1200 right
// (worst 2.57 mm) and none wrong.
TEST(OfficeFloor, TiltedPosesAreLocalizedGlobally) {
  const Tally t = runPoses({.maxTiltDeg = 2.4}, 200, 1313);
  std::printf(
      "office, tilt <= 2.4 deg: %d/%d right (worst %.3f mm), %d confidently wrong, "
      "slowest %.1f ms\n",
      t.right, t.tried, t.worst, t.wrong, t.worstMs);
  EXPECT_EQ(t.wrong, 0);
  EXPECT_GE(t.right, t.tried - 2);
  EXPECT_LE(t.worst, 5.0);  // the 5 mm: 1.8x the measured 2.78 mm
}

// Beyond the sweep (up to 4 degrees): poses refused with their reason, never wrong. Measured:
// 49 of 60 right, the 11 refused tilted 2.5 to 4 degrees.
TEST(OfficeFloor, PosesTiltedBeyondTheSweepAreRefusedNotWrong) {
  const Tally t = runPoses({.maxTiltDeg = 4.0}, 60, 1717);
  std::printf("office, tilt <= 4 deg: %d/%d right, %d confidently wrong, slowest %.1f ms\n",
              t.right, t.tried, t.wrong, t.worstMs);
  EXPECT_EQ(t.wrong, 0);
  EXPECT_GE(t.right, 40);
}

// People in the way and false corners: a sector of 90 degrees of the image hidden and 15
// clutter points, tilted up to a degree: what is refused says why, nothing is wrong. Measured:
// 81 of 100 right (worst 1.2 mm), the others refused with too few points matched or diverged,
// with 9 to 22 landmarks left in sight; none wrong.
TEST(OfficeFloor, HiddenSectorAndClutterAreRefusedOrRight) {
  const Tally t = runPoses({.maxTiltDeg = 1.0, .hiddenDeg = 90, .clutter = 15}, 100, 2121);
  std::printf(
      "office, 90 deg hidden, 15 clutter: %d/%d right (worst %.3f mm), %d confidently "
      "wrong, slowest %.1f ms\n",
      t.right, t.tried, t.worst, t.wrong, t.worstMs);
  EXPECT_EQ(t.wrong, 0);
  EXPECT_GE(t.right, 75);
  EXPECT_LE(t.worst, 2.5);  // 2x the measured 1.2 mm
}

// The drive's frames as a robot put down there would see them: every one localized globally, no
// prior. Its corridor and doorways are where the base search is hardest: landmarks a metre
// away move by ten pixels and more between a grid position and the sensor 150 mm from it, so
// a base listing the nearest landmarks first refused frame 13 (beside a doorway) and found 12
// and 34 only through the tilt sweep. Measured: 35 of 35, worst 2.37 mm.
TEST(OfficeFloor, EveryDriveFrameIsLocalizedGloballyOnItsOwn) {
  Office& o = office();
  ASSERT_TRUE(o.engine) << "office floor missing at " SYCLOP_OFFICE_MAP;
  const auto truth = loadTruth(SYCLOP_SOURCE_DIR "/tests/data/frames/office/drive");
  ASSERT_TRUE(truth) << truth.error().message;
  ASSERT_EQ(truth->size(), 35u);
  double worst = 0;
  for (const TruthPose& t : *truth) {
    const auto frame = readImage(t.image);
    ASSERT_TRUE(frame) << t.image;
    const LocalizeResult r = o.engine->localizer->locate(frame->view());
    const double planar = planarErrorMm(r.pose, t.pose);
    EXPECT_TRUE(r.valid) << t.image << ": " << localizeStatusName(r.status);
    if (!r.valid) continue;
    EXPECT_LE(planar, 5.0) << t.image;
    EXPECT_LE(angleErrorDeg(r.pose, t.pose), 0.1) << t.image;
    worst = std::max(worst, planar);
  }
  std::printf("office drive, each frame global: worst %.3f mm\n", worst);
}

// The searches on a team of threads (LoadedLocalizer::useThreads) find what one thread finds,
// to the bit: the recorded drive's frames and the random ones (tilted: the sweep's searches
// too), each located globally on one thread and on three.
TEST(OfficeFloor, ResultsDoNotDependOnTheThreads) {
  Office& o = office();
  ASSERT_TRUE(o.engine) << "office floor missing at " SYCLOP_OFFICE_MAP;
  std::vector<Image> frames;
  for (const char* set : {"drive", "random"}) {
    const auto truth = loadTruth(std::string(SYCLOP_SOURCE_DIR "/tests/data/frames/office/") + set);
    ASSERT_TRUE(truth) << truth.error().message;
    for (const TruthPose& t : *truth) {
      auto frame = readImage(t.image);
      ASSERT_TRUE(frame) << t.image;
      frames.push_back(std::move(*frame));
    }
  }
  std::vector<LocalizeResult> one;
  for (const Image& f : frames) one.push_back(o.engine->localizer->locate(f.view()));
  o.engine->useThreads(3);
  int valid = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const LocalizeResult r = o.engine->localizer->locate(frames[i].view());
    EXPECT_EQ(r.valid, one[i].valid) << "frame " << i;
    EXPECT_EQ(r.status, one[i].status) << "frame " << i;
    EXPECT_EQ(r.inliers, one[i].inliers) << "frame " << i;
    EXPECT_EQ(r.pose.t, one[i].pose.t) << "frame " << i;
    EXPECT_EQ(r.pose.r, one[i].pose.r) << "frame " << i;
    valid += r.valid;
  }
  o.engine->useThreads(1);
  EXPECT_EQ(valid, int(frames.size()));
}

// A camera drawn at random: dim (gain 0.4..1.2), vignetted (0.4..1 at the rim), noisy (1..4 grey
// levels) and a little out of focus (blur 0.5..1.2 px); 2 x 2 supersampling, on two threads.
RenderOptions randomCamera(std::mt19937& rng, std::uint64_t seed) {
  std::uniform_real_distribution<double> gain(0.4, 1.2), rim(0.4, 1.0), noise(1, 4), blur(0.5, 1.2);
  RenderOptions ro;
  ro.supersample = 2;
  ro.gain = gain(rng);
  ro.vignettingRim = rim(rng);
  ro.noiseSigma = noise(rng);
  ro.blurSigma = blur(rng);
  ro.seed = seed;
  ro.threads = 2;
  return ro;
}

// Rendered frames, not points: the walls' clutter motifs make false corners, and a camera that
// is dim, vignetted, noisy and a little out of focus (each drawn at random per frame) at poses
// drawn over the whole free floor, tilted up to 1.2 degrees: what is refused says why, nothing
// is wrong. Measured on this seed: 23 of 24 right (one refused, ill-posed), worst 1.23 mm; on
// seeds 77 and 991, 24 and 23 of 24 (the other refused, too few points), worst 1.68 and 2.65 mm.
TEST(OfficeFloor, DegradedTiltedFramesAreRightOrRefused) {
  Office& o = office();
  ASSERT_TRUE(o.engine) << "office floor missing at " SYCLOP_OFFICE_MAP;
  const Renderer renderer(o.engine->sensor, *o.bvh);
  Localizer& loc = *o.engine->localizer;
  std::mt19937 rng(2412);
  std::uniform_real_distribution<double> x(100, 11900), y(100, 7900), z(509, 514),
      turn(0, 2 * kPi<double>), tilt(0, degToRad(1.2));
  constexpr int kPoses = 24;
  int tried = 0, right = 0;
  double worst = 0;
  while (tried < kPoses) {
    Pose<double> truth;
    truth.t << x(rng), y(rng), z(rng);
    if (!isFreeFloor(*o.bvh, truth.t.head<2>(), truth.t.z(), 300)) continue;
    const double tau = tilt(rng);
    const double dir = turn(rng);
    truth.r << tau * std::cos(dir), tau * std::sin(dir), turn(rng);
    const RenderOptions ro = randomCamera(rng, std::uint64_t(5000 + tried));
    ++tried;
    const LocalizeResult r = loc.locate(renderer.render(truth, ro).view());
    const double planar = planarErrorMm(r.pose, truth);
    const double angle = angleErrorDeg(r.pose, truth);
    std::printf(
        "pose (%.0f, %.0f mm, tilt %.2f deg, gain %.2f, rim %.2f, noise %.1f, blur %.2f): "
        "%s, %.3f mm\n",
        truth.t.x(), truth.t.y(), radToDeg(tau), ro.gain, ro.vignettingRim, ro.noiseSigma,
        ro.blurSigma, localizeStatusName(r.status), r.valid ? planar : 0.0);
    EXPECT_FALSE(r.valid && (planar > 50 || angle > 1))
        << "confidently wrong: " << planar << " mm, " << angle << " deg";
    if (r.valid && planar <= 5 && angle <= 0.1) ++right, worst = std::max(worst, planar);
  }
  std::printf("office, degraded tilted frames: %d/%d right, worst %.3f mm\n", right, tried, worst);
  EXPECT_GE(right, kPoses - 2);
  EXPECT_LE(worst, 5.0);  // the 5 mm (2.65 mm measured on another seed)
}

// A robot whose sensor stands tilted on its mounting (0.8 degrees here, rocking by a few
// hundredths), lost and put down elsewhere on every frame, each through a camera drawn at random:
// the global search starts from the last pose's tilt and so needs one base search, where without
// it each frame needs the level one, which the tilt misleads or stops, and another for the
// pose's own tilt (or the sweep). A prior whose tilt is wrong (the robot carried onto another
// slope: 1.6 degrees the other way) costs searches, never the pose. Measured: 11 of 12 right
// either way, each with the right tilt after one search; the twelfth (8476, 6514 mm) refused,
// too few points, with any prior or none; 49 searches in all with the right tilt, 71 with none.
TEST(OfficeFloor, ALostTiltedSensorIsFoundByOneSearchForItsLastTilt) {
  Office& o = office();
  ASSERT_TRUE(o.engine) << "office floor missing at " SYCLOP_OFFICE_MAP;
  const Renderer renderer(o.engine->sensor, *o.bvh);
  Localizer& loc = *o.engine->localizer;
  std::mt19937 rng(808);
  std::uniform_real_distribution<double> x(100, 11900), y(100, 7900), turn(0, 2 * kPi<double>);
  std::normal_distribution<double> rock(0, degToRad(0.02));
  const double mount = degToRad(0.8);
  const double dir = degToRad(40);
  constexpr int kFrames = 12;
  std::optional<Pose<double>> last;
  int frames = 0, right = 0, rightAlone = 0, rightWrongTilt = 0, oneSearch = 0;
  int searchesWith = 0, searchesWithout = 0;
  while (frames < kFrames) {
    Pose<double> truth;
    truth.t << x(rng), y(rng), 511.5;
    if (!isFreeFloor(*o.bvh, truth.t.head<2>(), truth.t.z(), 300)) continue;
    truth.r << mount * std::cos(dir) + rock(rng), mount * std::sin(dir) + rock(rng), turn(rng);
    const Image frame = renderer.render(truth, randomCamera(rng, std::uint64_t(7000 + frames)));
    const LocalizeResult alone = loc.locate(frame.view());
    if (last && (last->t - truth.t).norm() > 1000) {  // lost: the last pose is elsewhere
      Pose<double> otherSlope = *last;
      otherSlope.r.x() = -degToRad(1.6) * std::cos(dir);
      otherSlope.r.y() = -degToRad(1.6) * std::sin(dir);
      const LocalizeResult r = loc.locate(frame.view(), &*last);
      const LocalizeResult q = loc.locate(frame.view(), &otherSlope);
      const auto isRight = [&](const LocalizeResult& p, const char* which) {
        const double planar = planarErrorMm(p.pose, truth);
        const double angle = angleErrorDeg(p.pose, truth);
        EXPECT_FALSE(p.valid && (planar > 50 || angle > 1))
            << which << ": confidently wrong, " << planar << " mm, " << angle << " deg";
        EXPECT_FALSE(p.tracked) << which;
        return p.valid && planar <= 5 && angle <= 0.1;
      };
      std::printf(
          "pose (%.0f, %.0f mm): %s, %.3f mm, base searches %d with the last tilt, %d with "
          "another, %d with none\n",
          truth.t.x(), truth.t.y(), localizeStatusName(r.status),
          r.valid ? planarErrorMm(r.pose, truth) : 0.0, r.baseSearches, q.baseSearches,
          alone.baseSearches);
      ++frames;
      const bool ok = isRight(r, "last tilt");
      right += ok;
      oneSearch += ok && r.baseSearches == 1;
      rightWrongTilt += isRight(q, "another tilt");
      rightAlone += isRight(alone, "no prior");
      searchesWith += r.baseSearches;
      searchesWithout += alone.baseSearches;
    }
    if (alone.valid) last = alone.pose;
  }
  std::printf(
      "lost on a 0.8 degree mounting: %d/%d right (%d with another tilt, %d with none), %d by one "
      "search; %d base searches in all, %d without the prior\n",
      right, frames, rightWrongTilt, rightAlone, oneSearch, searchesWith, searchesWithout);
  EXPECT_GE(right, kFrames - 1);
  EXPECT_GE(right, rightAlone);  // the prior's tilt loses no frame
  EXPECT_EQ(rightWrongTilt, rightAlone);
  EXPECT_GE(oneSearch, right - 1);
  EXPECT_GE(searchesWithout, 2 * kFrames);  // each frame on its own: two at the least
}

}  // namespace
}  // namespace syclop
