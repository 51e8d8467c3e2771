// The committed frames tests/data/frames/{table4,random}/ are what the renderer makes now:
// each re-rendered with its recorded settings matches to 1 grey level on >= 99.9 % of pixels.
#include <gtest/gtest.h>

#include "sim_fixtures.hpp"
#include "syclop/algo/simulator/renderer.hpp"
#include "syclop/formats/image_io.hpp"

namespace syclop {
namespace {

void checkSet(const std::string& set, size_t expected) {
  const Map& map = test::committedMap("paper-lab");
  const SensorParams<double> sp = test::paperSensorFile();
  const Bvh bvh(map.scene);
  const Renderer renderer(sp, bvh);
  const auto frames = test::recordedFrames(set);
  ASSERT_EQ(frames.size(), expected);
  double worstShare = 1;
  int worstDiff = 0;
  for (const auto& f : frames) {
    const auto recorded = readImage(f.image);
    ASSERT_TRUE(recorded) << recorded.error().message;
    ASSERT_EQ(recorded->width(), sp.width);
    ASSERT_EQ(recorded->height(), sp.height);
    RenderOptions o;  // as tests/data/frames/regenerate.sh renders them
    o.supersample = 4;
    o.blurSigma = 0.7;
    o.noiseSigma = 2;
    o.seed = f.seed;
    o.threads = 2;
    const Image now = renderer.render(f.pose, o);
    size_t close = 0;
    const size_t n = size_t(sp.width) * size_t(sp.height);
    for (size_t k = 0; k < n; ++k) {
      const int d = std::abs(int(now.data()[k]) - int(recorded->data()[k]));
      close += d <= 1;
      worstDiff = std::max(worstDiff, d);
    }
    const double share = double(close) / double(n);
    worstShare = std::min(worstShare, share);
    EXPECT_GE(share, 0.999) << f.image;
  }
  std::printf("%s: %zu frames, worst share within 1 grey level %.6f, largest difference %d\n",
              set.c_str(), frames.size(), worstShare, worstDiff);
}

TEST(RecordedFrames, Table4FramesAreWhatTheRendererMakes) {
  checkSet("table4", 21);
}

TEST(RecordedFrames, RandomFramesAreWhatTheRendererMakes) {
  checkSet("random", 20);
}

}  // namespace
}  // namespace syclop
