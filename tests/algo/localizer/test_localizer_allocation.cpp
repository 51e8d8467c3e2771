// The localizer allocates nothing per frame: 1,000 located frames (global and tracking, good and
// unusable frames) between two readings of the allocation counters.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "localizer_fixture.hpp"

namespace syclop {
namespace {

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
  const test::AllocCounts after = test::allocationCounts();
  std::printf("1000 frames (%d valid): %ld operator new, %ld malloc%s\n", valid,
              after.news - before.news, after.mallocs - before.mallocs,
              test::kMallocCounted ? "" : " (malloc not counted under a sanitizer)");
  EXPECT_EQ(after.news - before.news, 0);
  EXPECT_EQ(after.mallocs - before.mallocs, 0);
  EXPECT_GT(valid, 900);
}

}  // namespace
}  // namespace syclop
