// The calibration's purpose, end to end: the paper's Table 4 trajectory rendered with the
// perturbed sensor, localized with the sensor file that calibration recovers (and an image base
// built from it), meets the localization issue's accuracy targets (tests/algo/localizer:
// every frame valid, planar error at most 5 mm and 2 mm RMS, rz within 0.1 degree).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>

#include "../solver/trajectory_scene.hpp"
#include "calib_fixture.hpp"
#include "syclop/algo/localization/localizer.hpp"
#include "syclop/algo/matching/image_base.hpp"
#include "syclop/formats/map_file.hpp"
#include "syclop/formats/sensor_file.hpp"

namespace syclop {
namespace {

struct Trajectory {
  double maxPlanar = 0;
  double sum2 = 0;
  double maxRz = 0;
  int valid = 0;
  double rms() const { return valid ? std::sqrt(sum2 / valid) : INFINITY; }
};

// Localizes the frames with `sensor` and a base built for it.
Trajectory localize(const SensorParams<double>& sensor, const std::vector<Landmark>& landmarks,
                    const std::vector<Image>& frames) {
  const SensorModel<double> model(sensor);
  const BaseGrid grid = gridForLandmarks(landmarks);
  const ImageBase base =
      buildImageBase(model, landmarks, grid, cellsForGrid(grid), imageSight(model));
  Localizer loc(model, landmarks, base.view(), LocalizerConfig{});
  Trajectory t;
  for (int k = 0; k < int(frames.size()); ++k) {
    const Pose<double> truth = test::trajectoryPose(k);
    const LocalizeResult r = loc.locate(frames[size_t(k)].view());
    if (!r.valid) continue;
    ++t.valid;
    const double e = std::hypot(r.pose.t.x() - truth.t.x(), r.pose.t.y() - truth.t.y());
    t.maxPlanar = std::max(t.maxPlanar, e);
    t.sum2 += e * e;
    t.maxRz =
        std::max(t.maxRz, std::abs(std::remainder(radToDeg(r.pose.r.z() - truth.r.z()), 360.0)));
  }
  return t;
}

// Property: calibrate from the five box images, write and read back the sensor file, build the
// base from it, and localize the 21 Table 4 frames taken by the true sensor: all valid, within
// 5 mm (max), 2 mm (RMS) and 0.1 degree, and within about twice the measured errors. The
// nominal sensor file on the same frames does worse (fewer valid poses).
TEST(CalibratedLocalization, Table4WithTheRecoveredSensor) {
  const PatternDetector det(test::boxPattern(), test::nominalSensor());
  const auto images = test::detectAll(det, test::trueImages());
  const CalibrationResult cal = Calibrator(test::nominalSensor()).solve(images);
  ASSERT_TRUE(cal.converged);
  const std::string path =
      testing::TempDir() + "/syclop-calibrated-" + std::to_string(getpid()) + ".toml";
  ASSERT_TRUE(writeSensorFile(path, cal.sensor, "test"));
  const auto recovered = loadSensorFile(path);
  std::remove(path.c_str());
  ASSERT_TRUE(recovered) << recovered.error().message;

  auto map = loadMap(SYCLOP_SOURCE_DIR "/board/maps/paper-lab");
  ASSERT_TRUE(map) << map.error().message;
  const Bvh bvh(map->scene);
  const Renderer ren(test::trueSensor(), bvh);
  std::vector<Image> frames;
  for (int k = 0; k < test::kTrajectoryPositions; ++k) {
    RenderOptions o;
    o.supersample = 4;
    o.blurSigma = 0.7;
    o.noiseSigma = 2;
    o.seed = std::uint64_t(k + 1);
    o.threads = 2;
    frames.push_back(ren.render(test::trajectoryPose(k), o));
  }
  const Trajectory nominal = localize(test::nominalSensor(), map->landmarks, frames);
  std::printf("nominal sensor:   %d/21 valid, max planar %.3f mm, RMS %.3f mm, max rz %.4f deg\n",
              nominal.valid, nominal.maxPlanar, nominal.rms(), nominal.maxRz);
  const Trajectory t = localize(*recovered, map->landmarks, frames);
  std::printf("recovered sensor: %d/21 valid, max planar %.3f mm, RMS %.3f mm, max rz %.4f deg\n",
              t.valid, t.maxPlanar, t.rms(), t.maxRz);
  EXPECT_EQ(t.valid, test::kTrajectoryPositions);
  EXPECT_LE(t.maxPlanar, 5.0);  // the targets
  EXPECT_LE(t.rms(), 2.0);
  EXPECT_LE(t.maxRz, 0.1);
  // About twice the measured 0.195 mm, 0.079 mm RMS, 0.0031 degree (docs/calibration.md: 0.20 mm,
  // 0.003 degree).
  EXPECT_LE(t.maxPlanar, 0.40);
  EXPECT_LE(t.rms(), 0.16);
  EXPECT_LE(t.maxRz, 0.0065);
  // The nominal sensor file gives no valid pose on these frames (measured 0 of 21): without
  // calibration the localizer refuses rather than guesses.
  EXPECT_LT(nominal.valid, t.valid);
}

}  // namespace
}  // namespace syclop
