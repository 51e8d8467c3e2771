// The paper-lab map seen from the recorded poses: every landmark usable, each landmark's
// X-corner rendered where the exact projection of its 3-D point puts it, and frames that do
// not depend on the thread count.
#include <gtest/gtest.h>

#include <cmath>

#include "sim_fixtures.hpp"
#include "syclop/algo/extraction/xcorner.hpp"
#include "syclop/algo/simulator/renderer.hpp"

namespace syclop {
namespace {

std::vector<test::RecordedFrame> allRecordedPoses() {
  std::vector<test::RecordedFrame> all = test::recordedFrames("table4");
  for (const auto& f : test::recordedFrames("random")) all.push_back(f);
  return all;
}

// Property: from each of the 41 recorded poses, all twelve landmarks are seen (exact model),
// 80..245 px from the image centre (clear of the apex's image and of the rim) and at least
// 25 px from each other, so that none is ever confused with another.
TEST(PaperLab, EveryLandmarkIsUsableFromEveryRecordedPose) {
  const Map& map = test::committedMap("paper-lab");
  const SensorModel<double> m(test::paperSensorFile());
  const auto poses = allRecordedPoses();
  ASSERT_EQ(poses.size(), 41u);
  double rMin = 1e9;
  double rMax = 0;
  double sepMin = 1e9;
  for (const auto& f : poses) {
    const PoseTransform<double> pose(f.pose);
    std::vector<Vec2<double>> px;
    for (const Landmark& l : map.landmarks) {
      Vec2<double> p;
      ASSERT_EQ(projectExact(m, pose, l.position, &p), Visibility::kSeen)
          << f.image << " landmark " << l.id;
      const double r = std::hypot(p.x() - m.params().u0, p.y() - m.params().v0);
      rMin = std::min(rMin, r);
      rMax = std::max(rMax, r);
      EXPECT_GE(r, 80) << f.image << " landmark " << l.id;
      EXPECT_LE(r, 245) << f.image << " landmark " << l.id;
      for (const Vec2<double>& q : px) sepMin = std::min(sepMin, (q - p).norm());
      px.push_back(p);
    }
  }
  std::printf("landmarks: %.1f..%.1f px from the centre, at least %.1f px apart\n", rMin, rMax,
              sepMin);
  EXPECT_GE(sepMin, 25);
}

// Property: in clean renders (4 x 4 supersampling, no blur, no noise) from Table 4 positions 1,
// 11 and 21 and three random poses, the X-corner refined from 0.8 px off is within 0.1 px of
// the exact projection of its landmark, for all twelve landmarks.
TEST(PaperLab, LandmarkCornersRenderAtTheirExactProjection) {
  const Map& map = test::committedMap("paper-lab");
  const SensorParams<double> sp = test::paperSensorFile();
  const Bvh bvh(map.scene);
  const Renderer renderer(sp, bvh);
  std::vector<test::RecordedFrame> poses;
  const auto table4 = test::recordedFrames("table4");
  const auto random = test::recordedFrames("random");
  ASSERT_EQ(table4.size(), 21u);
  ASSERT_GE(random.size(), 3u);
  for (int k : {0, 10, 20}) poses.push_back(table4[size_t(k)]);
  for (int k : {0, 1, 2}) poses.push_back(random[size_t(k)]);
  double worst = 0;
  double sumSq = 0;
  int n = 0;
  for (const auto& f : poses) {
    const PoseTransform<double> pose(f.pose);
    for (const Landmark& l : map.landmarks) {
      Vec2<double> p;
      ASSERT_EQ(projectExact(renderer.model(), pose, l.position, &p), Visibility::kSeen);
      // Only the pixels around the landmark: a window leaves the pixels it keeps unchanged.
      RenderOptions o;
      const int i = int(std::lround(p.x()));
      const int j = int(std::lround(p.y()));
      o.window = {i - 14, j - 14, i + 14, j + 14};
      const Image img = renderer.render(f.pose, o);
      const auto c = refineXCorner(img.view(), p + Vec2<double>(0.6, -0.5));
      ASSERT_TRUE(c.has_value()) << f.image << " landmark " << l.id;
      EXPECT_TRUE(c->saddle) << f.image << " landmark " << l.id;
      const double e = (c->position - p).norm();
      EXPECT_LT(e, 0.1) << f.image << " landmark " << l.id;
      worst = std::max(worst, e), sumSq += e * e, ++n;
    }
  }
  std::printf("landmark corners vs exact projection: worst %.4f px, rms %.4f px over %d\n", worst,
              std::sqrt(sumSq / n), n);
}

// Property: a full frame with blur and noise is byte-identical on 1 and 3 threads.
TEST(PaperLab, FramesDoNotDependOnTheThreadCount) {
  const Map& map = test::committedMap("paper-lab");
  const Bvh bvh(map.scene);
  const Renderer renderer(test::paperSensorFile(), bvh);
  RenderOptions o;
  o.blurSigma = 0.7;
  o.noiseSigma = 2;
  o.seed = 5;
  const Pose<double> pose = test::recordedFrames("table4")[4].pose;
  o.threads = 1;
  const Image one = renderer.render(pose, o);
  o.threads = 3;
  const Image three = renderer.render(pose, o);
  EXPECT_TRUE(std::equal(one.data(), one.data() + size_t(one.width()) * size_t(one.height()),
                         three.data()));
}

}  // namespace
}  // namespace syclop
