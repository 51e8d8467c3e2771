// Localization with no prior at poses drawn uniformly over the whole free floor of paper-lab,
// rendered at test time (a few seconds, so label "frames", like the other rendering tests): the
// recorded random frames were kept only where all twelve landmarks are well placed in the image.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "localizer_fixture.hpp"
#include "syclop/algo/simulator/renderer.hpp"
#include "syclop/formats/map_file.hpp"

namespace syclop {
namespace {

using test::paperLab;
using test::Stats;

// Property: at poses drawn uniformly over the free floor (3500 x 2000 mm, 100 mm clear of the
// blocks' faces; any rz, rx and ry within 1 degree, z 509..514 mm; fixed seed) -- near a wall or
// a corner some landmarks leave the mirror's view or crowd each other -- a frame the method
// cannot solve comes out invalid with its reason, and no valid pose is more than 50 mm or 1
// degree off. The valid ones are within about twice the errors measured here, and at least
// the measured share of the frames (minus a frame) is valid. Rendered with 2 x 2 supersampling
// (the recorded frames have 4 x 4, four times the cost; the robustness experiment's default
// is 2), blur 0.7 px and noise 2 grey levels.
TEST(RandomFloor, PosesAreRightOrRefused) {
  auto map = loadMap(SYCLOP_SOURCE_DIR "/board/maps/paper-lab");
  ASSERT_TRUE(map) << map.error().message;
  const Bvh bvh(map->scene);
  const Renderer renderer(paperLab().sensor, bvh);
  Localizer loc(SensorModel<double>(paperLab().sensor), paperLab().landmarks, paperLab().base(),
                LocalizerConfig{});
  std::mt19937 rng(1616);
  std::uniform_real_distribution<double> x(100, 3400), y(100, 1900), z(509, 514),
      tilt(-degToRad(1.0), degToRad(1.0)), turn(0, 2 * kPi<double>);
  constexpr int kPoses = 24;
  Stats s;
  int confidentWrong = 0;
  for (int k = 0; k < kPoses; ++k) {
    Pose<double> truth;
    truth.t << x(rng), y(rng), z(rng);
    truth.r << tilt(rng), tilt(rng), turn(rng);
    RenderOptions o;
    o.supersample = 2;
    o.blurSigma = 0.7;
    o.noiseSigma = 2;
    o.seed = std::uint64_t(1000 + k);
    o.threads = 2;
    const LocalizeResult r = loc.locate(renderer.render(truth, o).view());
    Stats one;
    one.add(r, truth);
    s.add(r, truth);
    std::printf("pose %2d (%4.0f, %4.0f mm, rz %5.1f deg): %s", k, truth.t.x(), truth.t.y(),
                radToDeg(truth.r.z()), localizeStatusName(r.status));
    if (r.valid)
      std::printf(", %.3f mm, z %.3f mm, rz %.4f deg, rx/ry %.4f deg", one.maxPlanar, one.maxZ,
                  one.maxRz, one.maxTilt);
    std::printf("\n");
    EXPECT_EQ(r.valid, r.status == LocalizeStatus::kOk) << "pose " << k;
    if (r.valid &&
        (std::max(one.maxPlanar, one.maxZ) > 50 || std::max(one.maxRz, one.maxTilt) > 1)) {
      ++confidentWrong;
      ADD_FAILURE() << "pose " << k << ": valid but " << one.maxPlanar << " mm, "
                    << std::max(one.maxRz, one.maxTilt) << " deg off";
    }
  }
  s.print("uniform floor");
  EXPECT_EQ(confidentWrong, 0);
  // Measured: 23 of 24 valid (pose 14, 235 mm from B3's face in the south-east corner: too few
  // points; 117 of 120 on a longer run of this seed), worst 0.959 mm, RMS 0.266 mm, rz 0.0242, z
  // 0.111 mm, rx/ry 0.0027 degree.
  EXPECT_GE(s.valid, kPoses - 2);
  test::expectWithin(s, {2.0, 0.55, 0.05, 0.22, 0.0055}, "uniform floor");
}

}  // namespace
}  // namespace syclop
