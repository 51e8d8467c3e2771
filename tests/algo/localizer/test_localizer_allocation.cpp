// The localizer allocates nothing per frame: 1,000 located frames (global and tracking, good and
// unusable frames) between two readings of the allocation counters; and the searches a tilted
// or raised sensor takes (the tilt sweep, the bearing search, the search again at the solved
// tilt) the same; and with the base scan and the fine search on a team of threads.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "localizer_fixture.hpp"
#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/hal/worker_team.hpp"

namespace syclop {
namespace {

// No allocation since `before`: printed (`what`, with its count of valid poses), then asserted.
void expectNoAllocations(const char* what, int valid, const test::AllocCounts& before) {
  const test::AllocCounts after = test::allocationCounts();
  std::printf("%s (%d valid): %ld operator new, %ld malloc%s\n", what, valid,
              after.news - before.news, after.mallocs - before.mallocs,
              test::kMallocCounted ? "" : " (malloc not counted under a sanitizer)");
  EXPECT_EQ(after.news - before.news, 0);
  EXPECT_EQ(after.mallocs - before.mallocs, 0);
}

TEST(LocalizerAllocation, ThousandFramesAllocateNothing) {
  const auto frames = test::recordedFrames("table4");
  ASSERT_FALSE(frames.empty());
  const test::PaperLab& lab = test::paperLab();
  Localizer loc(SensorModel<double>(lab.sensor), lab.landmarks, lab.base(), LocalizerConfig{});
  const Image black(768, 576), small(32, 32);
  loc.locate(frames[0].image.view());  // warm-up: first-use statics (kernel choice) are start-up

  int valid = 0;
  Pose<double> prior;
  bool have = false;
  const test::AllocCounts before = test::allocationCounts();
  for (int i = 0; i < 1000; ++i) {
    const ImageView view = i % 97 == 5   ? black.view()
                           : i % 89 == 3 ? small.view()
                                         : frames[size_t(i) % frames.size()].image.view();
    const LocalizeResult r = loc.locate(view, (have && i % 3 != 0) ? &prior : nullptr);
    valid += r.valid;
    have = r.valid;
    prior = r.pose;
  }
  expectNoAllocations("1000 frames", valid, before);
  EXPECT_GT(valid, 900);
}

TEST(LocalizerAllocation, TiltedAndRaisedSensorsAllocateNothing) {
  const test::PaperLab& lab = test::paperLab();
  const SensorModel<double> model(lab.sensor);
  Localizer loc(model, lab.landmarks, lab.base(), LocalizerConfig{});
  // The points of 40 poses tilted up to 4 degrees and up to 30 mm off the base's height, made
  // before counting.
  std::mt19937 rng(404);
  std::uniform_real_distribution<double> x(600, 2000), y(500, 1500), turn(0, 2 * kPi<double>),
      tilt(0, degToRad(4.0)), dz(-30, 30);
  std::vector<std::vector<ImagePoint>> frames;
  while (frames.size() < 40) {
    Pose<double> p;
    const double t = tilt(rng);
    const double dir = turn(rng);
    p.t << x(rng), y(rng), 511.5 + dz(rng);
    p.r << t * std::cos(dir), t * std::sin(dir), turn(rng);
    std::vector<ImagePoint> pts;
    for (const Landmark& l : lab.landmarks) {
      Vec2<double> px;
      if (projectExact(model, PoseTransform<double>(p), l.position, &px) == Visibility::kSeen)
        pts.push_back({float(px.x()), float(px.y()), 1000});
    }
    if (pts.size() < 9) continue;
    test::addSpurious(&pts, 5, rng);
    frames.push_back(std::move(pts));
  }
  loc.locatePoints(frames[0]);  // warm-up
  int valid = 0;
  const test::AllocCounts before = test::allocationCounts();
  for (const auto& pts : frames) valid += loc.locatePoints(pts).valid;
  expectNoAllocations("40 tilted or raised poses", valid, before);
  EXPECT_GT(valid, 30);
}

TEST(LocalizerAllocation, SearchesOnThreadsAllocateNothing) {
  const auto frames = test::recordedFrames("table4");
  ASSERT_FALSE(frames.empty());
  const test::PaperLab& lab = test::paperLab();
  Localizer loc(SensorModel<double>(lab.sensor), lab.landmarks, lab.base(), LocalizerConfig{});
  WorkerTeam team(3);  // threads started here, at start-up
  loc.useRunner(&team);
  loc.locate(frames[0].image.view());  // warm-up
  int valid = 0;
  const test::AllocCounts before = test::allocationCounts();
  for (int i = 0; i < 200; ++i)
    valid += loc.locate(frames[size_t(i) % frames.size()].image.view()).valid;
  expectNoAllocations("200 frames, searches on 3 threads", valid, before);
  EXPECT_EQ(valid, 200);
}

}  // namespace
}  // namespace syclop
