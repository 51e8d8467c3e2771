// The firmware's exposure controller against a fake camera whose brightness follows exposure x
// gain (linear, clipped at 255, settings applied two frames late like a real pipeline): it
// settles, comes back within a stated number of frames after the light drops to 25 % and
// returns, approaches monotonically (no oscillation), respects its limits, and says once when
// the camera has no controls.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <vector>

#include "exposure_controller.hpp"
#include "syclop/algo/core/image.hpp"

namespace syclop {
namespace {

constexpr int kWidth = 160;
constexpr int kHeight = 120;
constexpr int kLatencyFrames = 2;   // a setting shows from the second frame after it
constexpr double kGreyPerUs = 0.1;  // grey level per (albedo x us x gain x light)

MeteringRegion testRegion() {
  MeteringRegion region;
  region.centreU = 80;
  region.centreV = 60;
  region.innerRadius = 12;
  region.outerRadius = 55;
  region.width = kWidth;
  region.height = kHeight;
  return region;
}

// A mirror disc of 2x2 targets: 16 sectors by rings of 8 px, black (albedo 0.15) and white
// (0.85) alternating, dark outside the disc; read noise of +-2 grey levels from a fixed seed.
class FakeCamera final : public ExposureControl {
 public:
  explicit FakeCamera(ExposureRanges ranges) : ranges_(ranges) {
    applied_ = {ranges.exposureUs.value, ranges.gain.present ? ranges.gain.value : 1};
  }

  ExposureRanges exposureRanges() const override { return ranges_; }
  bool setExposure(const ExposureSetting& setting) override {
    if (refuse) return false;
    ExposureSetting clamped = setting;
    clamped.exposureUs =
        std::clamp(setting.exposureUs, ranges_.exposureUs.min, ranges_.exposureUs.max);
    if (ranges_.gain.present)
      clamped.gain = std::clamp(setting.gain, ranges_.gain.min, ranges_.gain.max);
    else
      clamped.gain = 1;
    pending_.push_back({frame_ + kLatencyFrames, clamped});
    requests.push_back(clamped);
    return true;
  }

  // The next frame, under `light` (1: the room as lit when the camera was set up).
  ImageView capture(double light) {
    while (!pending_.empty() && pending_.front().fromFrame <= frame_) {
      applied_ = pending_.front().setting;
      pending_.pop_front();
    }
    const double scale = kGreyPerUs * applied_.exposureUs * applied_.gain * light;
    for (int v = 0; v < kHeight; ++v)
      for (int u = 0; u < kWidth; ++u) {
        const double du = u - 80.0;
        const double dv = v - 60.0;
        const double radius = std::sqrt(du * du + dv * dv);
        const int sector = int((std::atan2(dv, du) + M_PI) / (2 * M_PI) * 16);
        const int ring = int(radius / 8);
        const double albedo = radius > 58 ? 0.02 : (sector + ring) % 2 == 0 ? 0.85 : 0.15;
        seed_ = seed_ * 1103515245u + 12345u;
        const double noise = double((seed_ >> 16) % 5) - 2.0;
        image_.at(u, v) = std::uint8_t(std::clamp(std::lround(albedo * scale + noise), 0L, 255L));
      }
    ++frame_;
    return image_.view();
  }

  std::vector<ExposureSetting> requests;  // every setting taken, in order
  bool refuse = false;                    // the device refuses every setting (EIO, EBUSY)

 private:
  struct Pending {
    int fromFrame;
    ExposureSetting setting;
  };
  ExposureRanges ranges_;
  ExposureSetting applied_;
  std::deque<Pending> pending_;
  Image image_{kWidth, kHeight};
  int frame_ = 0;
  std::uint32_t seed_ = 14;
};

// A UVC-like camera: exposure 10 us .. 33 ms (at 8 ms now: the frame is clipped), gain 1 .. 16.
ExposureRanges usbCameraRanges() {
  ExposureRanges ranges;
  ranges.exposureUs = {true, 10, 33000, 8000};
  ranges.gain = {true, 1, 16, 1};
  return ranges;
}

ExposureLimits enabledLimits() {
  ExposureLimits limits;
  limits.enabled = true;
  return limits;  // target 100 +- 10, whites <= 235, 100 us .. 10 ms, gain 1 .. 8, x2, 3 frames
}

// In range: the mean on target within the tolerance, whites unclipped, and the contrast the
// bright extraction needs between the targets' squares (40 grey levels) with room to spare.
constexpr int kMinContrast = 100;
bool inRange(const Metering& m, const ExposureLimits& limits) {
  return std::abs(m.mean - limits.targetBrightness) <= limits.tolerance &&
         m.high <= limits.whiteLevel && m.contrast() >= kMinContrast;
}

// +1 brighter, -1 darker (the product exposure x gain), per request after the first.
std::vector<int> directions(const std::vector<ExposureSetting>& requests, std::size_t from) {
  std::vector<int> out;
  for (std::size_t k = std::max<std::size_t>(from, 1); k < requests.size(); ++k) {
    const double before = requests[k - 1].exposureUs * requests[k - 1].gain;
    const double after = requests[k].exposureUs * requests[k].gain;
    out.push_back(after > before ? 1 : -1);
  }
  return out;
}

struct Phase {
  int settleFrames = -1;      // frames from the light's change to the first in range; -1 never
  bool stayedInRange = true;  // every frame after that one, up to the phase's end
  std::vector<int> directions;
};

// Runs `frames` frames under `light`, from the camera's and controller's present state.
Phase runPhase(FakeCamera& camera, ExposureController& controller, const ExposureLimits& limits,
               double light, int frames) {
  Phase phase;
  const std::size_t firstRequest = camera.requests.size();
  for (int k = 0; k < frames; ++k) {
    controller.observe(camera.capture(light));
    const bool ok = inRange(controller.lastMetering(), limits);
    if (phase.settleFrames < 0 && ok) phase.settleFrames = k + 1;
    if (phase.settleFrames >= 0 && !ok) phase.stayedInRange = false;
  }
  phase.directions = directions(camera.requests, firstRequest);
  return phase;
}

// Within this many frames of the light dropping to 25 % (or coming back) the contrast and
// brightness are in range again. Measured: 7 frames after the drop (two doublings, each seen
// three frames later), 10 after the return (the clipped frame reads darker than it is, so three
// smaller steps down); the bound leaves one decision period of margin.
constexpr int kSettleFrames = 13;

TEST(ExposureController, LightOffAndOnIsInRangeAgainWithinStatedFramesWithoutOscillation) {
  NullLog log;
  const ExposureLimits limits = enabledLimits();
  FakeCamera camera(usbCameraRanges());
  ExposureController controller(limits, testRegion(), &camera, log);

  // Start-up: the camera's own 8 ms clips; the controller takes it into its limits and down.
  const Phase start = runPhase(camera, controller, limits, 1.0, 60);
  ASSERT_GE(start.settleFrames, 0) << "never in range from the camera's setting";
  EXPECT_TRUE(start.stayedInRange);
  const ExposureSetting steady = controller.setting();

  // The light drops to 25 %: only brighter changes until in range, and it stays there.
  const Phase off = runPhase(camera, controller, limits, 0.25, 60);
  ASSERT_GE(off.settleFrames, 0) << "never in range under 25 % light";
  EXPECT_LE(off.settleFrames, kSettleFrames);
  EXPECT_TRUE(off.stayedInRange) << "left the range again: oscillation";
  ASSERT_FALSE(off.directions.empty());
  for (const int d : off.directions) EXPECT_EQ(d, 1) << "a darker change while too dark";
  std::printf("light to 25 %%: in range after %d frames, %zu changes\n", off.settleFrames,
              off.directions.size());

  // And back: only darker changes, and the setting returns to about where it was.
  const Phase on = runPhase(camera, controller, limits, 1.0, 60);
  ASSERT_GE(on.settleFrames, 0) << "never in range after the light came back";
  EXPECT_LE(on.settleFrames, kSettleFrames);
  EXPECT_TRUE(on.stayedInRange) << "left the range again: oscillation";
  ASSERT_FALSE(on.directions.empty());
  for (const int d : on.directions) EXPECT_EQ(d, -1) << "a brighter change while too bright";
  std::printf("light back to 100 %%: in range after %d frames, %zu changes\n", on.settleFrames,
              on.directions.size());
  const double ratio = (controller.setting().exposureUs * controller.setting().gain) /
                       (steady.exposureUs * steady.gain);
  EXPECT_NEAR(ratio, 1.0, 0.25);

  // Over the whole run the direction turned only where the light did (the start-up one went
  // down too, so: up after the drop, down after the return).
  EXPECT_LE(controller.counters().directionChanges, 2u);
}

// Whites over their level at the target mean (a scene of strong contrast), by less than the
// mean's band: darker until they are at or below it, then held there, without going back up
// (which would clip them again).
TEST(ExposureController, WhitesAboveTheirLevelWinOverTheMean) {
  NullLog log;
  ExposureLimits limits = enabledLimits();
  limits.whiteLevel = 160;  // the fake's whites are 170 at mean 100: 6 % over, inside the band
  ExposureRanges ranges = usbCameraRanges();
  ranges.exposureUs.value = 2000;  // mean 100: in its band from the start
  FakeCamera camera(ranges);
  ExposureController controller(limits, testRegion(), &camera, log);
  runPhase(camera, controller, limits, 1.0, 60);
  const Metering settled = controller.lastMetering();
  EXPECT_LE(settled.high, limits.whiteLevel);
  EXPECT_LT(settled.mean, limits.targetBrightness);
  const std::vector<int> moves = directions(camera.requests, 0);
  ASSERT_FALSE(moves.empty());
  for (const int d : moves) EXPECT_EQ(d, -1);
  const std::size_t held = camera.requests.size();
  runPhase(camera, controller, limits, 1.0, 60);
  EXPECT_EQ(camera.requests.size(), held) << "hunting at the white level";
}

// Every change is at most max_step and at most one per every_frames frames.
TEST(ExposureController, ChangesAreBoundedAndRateLimited) {
  NullLog log;
  ExposureLimits limits = enabledLimits();
  limits.maxStep = 1.5;
  limits.everyFrames = 5;
  FakeCamera camera(usbCameraRanges());
  ExposureController controller(limits, testRegion(), &camera, log);
  std::vector<int> changeFrames;
  for (int k = 0; k < 200; ++k) {
    const std::size_t before = camera.requests.size();
    controller.observe(camera.capture(k < 100 ? 0.25 : 1.0));
    if (camera.requests.size() != before) changeFrames.push_back(k);
  }
  ASSERT_GE(camera.requests.size(), 3u);
  for (std::size_t k = 1; k < changeFrames.size(); ++k)
    EXPECT_GE(changeFrames[k] - changeFrames[k - 1], limits.everyFrames);
  for (std::size_t k = 1; k < camera.requests.size(); ++k) {
    const double factor = (camera.requests[k].exposureUs * camera.requests[k].gain) /
                          (camera.requests[k - 1].exposureUs * camera.requests[k - 1].gain);
    EXPECT_LE(factor, limits.maxStep * (1 + 1e-9));
    EXPECT_GE(factor, 1 / limits.maxStep * (1 - 1e-9));
  }
}

// A light too dim for the limits: exposure goes to its limit first, then gain to its own, and
// there it stays (no hunting at the limits); nothing beyond them is ever asked.
TEST(ExposureController, TooDimEndsAtTheLimitsExposureFirst) {
  NullLog log;
  const ExposureLimits limits = enabledLimits();
  FakeCamera camera(usbCameraRanges());
  ExposureController controller(limits, testRegion(), &camera, log);
  runPhase(camera, controller, limits, 1.0, 60);
  const std::size_t settled = camera.requests.size();
  runPhase(camera, controller, limits, 0.01, 120);
  ASSERT_GT(camera.requests.size(), settled);
  bool gainRaised = false;
  for (std::size_t k = settled; k < camera.requests.size(); ++k) {
    const ExposureSetting& s = camera.requests[k];
    EXPECT_GE(s.exposureUs, limits.minExposureUs);
    EXPECT_LE(s.exposureUs, limits.maxExposureUs);
    EXPECT_GE(s.gain, limits.minGain);
    EXPECT_LE(s.gain, limits.maxGain);
    if (s.gain > limits.minGain) {
      EXPECT_DOUBLE_EQ(s.exposureUs, limits.maxExposureUs) << "gain raised before exposure";
      gainRaised = true;
    }
  }
  EXPECT_TRUE(gainRaised);
  EXPECT_DOUBLE_EQ(controller.setting().exposureUs, limits.maxExposureUs);
  EXPECT_DOUBLE_EQ(controller.setting().gain, limits.maxGain);
  const std::size_t atLimit = camera.requests.size();
  runPhase(camera, controller, limits, 0.01, 60);
  EXPECT_EQ(camera.requests.size(), atLimit) << "changes asked for at the limits";
}

// No controls (a recording, a camera without them): nothing is asked, and it is said once.
TEST(ExposureController, CameraWithoutControlsIsANoOpSaidOnce) {
  NullLog log;
  FakeCamera camera(ExposureRanges{});
  ExposureController controller(enabledLimits(), testRegion(), &camera, log);
  ExposureController withoutSource(enabledLimits(), testRegion(), nullptr, log);
  for (int k = 0; k < 100; ++k) {
    const ImageView frame = camera.capture(1.0);
    controller.observe(frame);
    withoutSource.observe(frame);
  }
  EXPECT_TRUE(camera.requests.empty());
  EXPECT_EQ(log.lines(LogLevel::kNotice), 2);  // one per controller
  EXPECT_EQ(controller.counters().frames, 100u);
}

// A device that refuses the setting: counted every time, logged once per run of refusals.
TEST(ExposureController, RefusedSettingsAreCountedAndLoggedOnce) {
  NullLog log;
  FakeCamera camera(usbCameraRanges());
  camera.refuse = true;
  ExposureController controller(enabledLimits(), testRegion(), &camera, log);
  for (int k = 0; k < 60; ++k) controller.observe(camera.capture(1.0));
  EXPECT_GE(controller.counters().refused, 5u);
  EXPECT_EQ(log.lines(LogLevel::kWarning), 1);
}

// Disabled ([exposure] enabled = false, the default): the camera is never touched.
TEST(ExposureController, DisabledTouchesNothing) {
  NullLog log;
  FakeCamera camera(usbCameraRanges());
  ExposureController controller(ExposureLimits{}, testRegion(), &camera, log);
  for (int k = 0; k < 50; ++k) controller.observe(camera.capture(0.25));
  EXPECT_TRUE(camera.requests.empty());
  EXPECT_EQ(controller.counters().frames, 0u);
}

// The paper's sensor: the region is centred on the apex's image near the principal point and
// reaches past the landmarks' ring (80 .. 245 px from the centre, README) but not the frame's
// edge; the sample grid fits kMaxSamples.
TEST(ExposureController, MeteringRegionOfThePaperSensor) {
  const SensorParams<double> params;
  const MeteringRegion region = meteringRegion(SensorModel<double>(params));
  EXPECT_NEAR(region.centreU, params.u0, 15);
  EXPECT_NEAR(region.centreV, params.v0, 15);
  EXPECT_GT(region.outerRadius, 245);
  EXPECT_LT(region.outerRadius, params.height / 2.0);
  EXPECT_LT(region.innerRadius, 80);
  EXPECT_EQ(region.width, params.width);
  std::printf("paper sensor: centre (%.1f, %.1f), radii %.1f .. %.1f px\n", region.centreU,
              region.centreV, region.innerRadius, region.outerRadius);
}

}  // namespace
}  // namespace syclop
