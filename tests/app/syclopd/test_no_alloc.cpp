// syclopd_no_alloc: after start-up the loop allocates nothing. This binary links the tests'
// counting allocation functions (tests/support/alloc_counter: operator new/delete and every C
// allocation function, which glibc's own code uses), builds the loop from host parts (replay
// source over frames in memory, fake localizer, both outputs: CAN into a candump sink on a
// pre-opened descriptor and the UDP JSON stream to a loopback socket, the exposure controller on
// a fake camera control), and counts allocations over 1,000 iterations in each mode, faults and
// latency reports included. The JSON line of any numbers is counted too. The real localizer is
// counted by its own tests (tests/algo/localizer); the assembled daemon, its real localizer and
// drivers, by syclopd_memory (test_memory.cpp) with the same functions preloaded into it.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <malloc.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <limits>
#include <new>
#include <thread>

#include "alloc_counter.hpp"
#include "loop_fakes.hpp"
#include "pose_loop.hpp"
#include "pose_outputs.hpp"
#include "syclop/drivers/udp_output.hpp"
#include "syclop/hal/can_output.hpp"
#include "syclop/hal/candump_sink.hpp"
#include "syclop/hal/pose_json.hpp"
#include "syclop/hal/replay_frame_source.hpp"
#include "syclop/hal/timer_trigger.hpp"

namespace syclop::test {
namespace {

constexpr int kW = 160;
constexpr int kH = 120;
constexpr int kIterations = 1000;

// Allocations since `before`: on glibc every operator new goes through the counted malloc, so the
// malloc count is all of them; elsewhere only operator new is seen.
long allocationsSince(const AllocCounts& before) {
  const AllocCounts now = allocationCounts();
  return kMallocCounted ? now.mallocs - before.mallocs : now.news - before.news;
}

// A ring of 16 frames played in a loop: good ones, a corrupt one, ids the fake localizer
// refuses, one where tracking fails and the global search succeeds.
std::vector<ReplayEntry> ring() {
  std::vector<ReplayEntry> entries(16);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    entries[i].number = std::uint32_t(i);
    entries[i].image = makeFrame(kW, kH, std::uint32_t(i));
  }
  entries[5].image = Image();
  entries[5].error = "frame_0005.pgm: truncated (test)";
  return entries;
}

struct Counted {
  long allocations;
  std::uint64_t reports;
  LoopCounters counters;
  ExposureCounters exposure;
  std::uint64_t exposureChangesBefore;  // at the start of the counted iterations
};

// Exposure from 10 s down to 1 us, no gain: the test frames (mean about 127, whites near 255)
// ask for darker settings on every decision, so the controller changes them throughout.
class FakeExposureControl final : public ExposureControl {
 public:
  ExposureRanges exposureRanges() const override {
    ExposureRanges ranges;
    ranges.exposureUs = {true, 1, 1e7, 1e7};
    return ranges;
  }
  bool setExposure(const ExposureSetting&) override { return true; }
};

MeteringRegion frameRegion() {
  MeteringRegion region;
  region.centreU = kW / 2.0;
  region.centreV = kH / 2.0;
  region.innerRadius = 10;
  region.outerRadius = 55;
  region.width = kW;
  region.height = kH;
  return region;
}

Counted runLoop(Clock& clock, FrameSource& source, Trigger* trigger) {
  FakeFrameLocalizer localizer(kW, kH);
  localizer.failures[7] = PoseStatus::kNoMatch;
  localizer.trackingFailures[9] = PoseStatus::kNoMatch;
  const int fd = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  Result<std::unique_ptr<CandumpSink>> sink = CandumpSink::fromFd(fd, "can0", "/dev/null");
  EXPECT_TRUE(sink.ok());
  NullWatchdog watchdog;
  NullLog log;
  CanOutput can(**sink, can::kDefaultBaseId, log);
  // Never read: the first datagrams are taken, then its buffer is full and the drop path runs.
  LoopbackReceiver receiver(AF_INET);
  EXPECT_GE(receiver.fd(), 0);
  Result<std::unique_ptr<UdpOutput>> udp = UdpOutput::create({"127.0.0.1", receiver.port()}, log);
  EXPECT_TRUE(udp.ok());
  PoseOutputs output;
  output.add(can);
  output.add(**udp);
  LoopOptions options;
  options.timing.statusPeriodNs = 0;  // STATUS= formatting every step
  FakeExposureControl control;
  ExposureLimits limits;
  limits.enabled = true;
  limits.minExposureUs = 1;
  limits.maxExposureUs = 1e7;
  limits.maxStep = 1.01;  // small steps: still changing at the end of the counted iterations
  limits.everyFrames = 1;
  ExposureController exposure(limits, frameRegion(), &control, log);
  PoseLoop loop({clock, source, trigger, localizer, output, watchdog, log, &exposure}, options);

  // Start-up is allowed to allocate; the first steps also run glibc's lazy set-ups (stdio
  // locale data), which are start-up too.
  for (int i = 0; i < 20; ++i) loop.step();
  const std::uint64_t exposureChangesBefore = exposure.counters().changes;
  const AllocCounts before = allocationCounts();
  for (int i = 0; i < kIterations; ++i) {
    loop.step();
    if (i % 100 == 0) loop.report();  // SIGUSR1
  }
  const long allocations = allocationsSince(before);
  EXPECT_GT(log.lines(LogLevel::kWarning), 0);  // the fault paths really ran
  EXPECT_GT((*udp)->counters().sent, 100u);     // the datagrams really went out
  return {allocations, loop.counters().reports, loop.counters(), exposure.counters(),
          exposureChangesBefore};
}

// The counted iterations went through valid poses, refusals, corrupt frames and fallbacks.
void expectAllPaths(const LoopCounters& c) {
  EXPECT_GT(c.validReports, 500u);
  EXPECT_GT(c.statuses[std::size_t(PoseStatus::kCorruptFrame)], 50u);
  EXPECT_GT(c.statuses[std::size_t(PoseStatus::kNoMatch)], 50u);
  EXPECT_GT(c.fallbacks, 50u);
}

// The exposure controller ran in the counted iterations and changed the setting there.
void expectExposureRan(const Counted& c) {
  EXPECT_GT(c.exposure.frames, 500u);
  EXPECT_GT(c.exposure.changes, c.exposureChangesBefore + 100);
}

TEST(SyclopdNoAlloc, FreeRunningLoopAllocatesNothing) {
  MonotonicClock clock;
  ReplayOptions ro;
  ro.rateHz = 0;  // frames as fast as the loop takes them
  ro.loop = true;
  Result<std::unique_ptr<ReplayFrameSource>> source =
      ReplayFrameSource::fromEntries(ring(), ro, clock);
  ASSERT_TRUE(source.ok()) << source.error().message;
  const Counted c = runLoop(clock, **source, nullptr);
  EXPECT_EQ(c.allocations, 0);
  EXPECT_EQ(c.reports, std::uint64_t(kIterations + 20));
  expectAllPaths(c.counters);
  expectExposureRan(c);
}

TEST(SyclopdNoAlloc, TriggeredLoopAllocatesNothing) {
  ManualClock clock(5 * kNsPerSecond);  // the same code paths, without waiting 40 s
  ReplayOptions ro;
  ro.rateHz = 50;
  ro.loop = true;
  Result<std::unique_ptr<ReplayFrameSource>> source =
      ReplayFrameSource::fromEntries(ring(), ro, clock);
  ASSERT_TRUE(source.ok()) << source.error().message;
  TimerTrigger trigger(clock, 40 * kNsPerMs);
  const Counted c = runLoop(clock, **source, &trigger);
  EXPECT_EQ(c.allocations, 0);
  EXPECT_EQ(c.reports, std::uint64_t(kIterations + 20));
  expectAllPaths(c.counters);
  expectExposureRan(c);
  EXPECT_GT(c.counters.staleFrames, 0u);
}

// The JSON line allocates nothing whatever the numbers (printf's long-number paths included).
TEST(SyclopdNoAlloc, JsonLineOfAnyNumbersAllocatesNothing) {
  std::array<char, kPoseJsonMax> line{};
  PoseReport report;
  report.status = PoseStatus::kOk;
  report.haveFrame = true;
  std::size_t written = 0;
  const AllocCounts before = allocationCounts();
  for (double v : {std::numeric_limits<double>::max(), std::numeric_limits<double>::denorm_min(),
                   -1e300, 1234.5678, std::numeric_limits<double>::quiet_NaN()}) {
    report.latencyMs = v;
    report.reprojRmsPx = v;
    report.pose.t = {v, v, v};
    report.pose.r = {v, v, v};
    report.covariance.setConstant(v);
    written += formatPoseJson(report, 7, line);
  }
  EXPECT_EQ(allocationsSince(before), 0);
  EXPECT_GT(written, 0u);
}

// The counter itself works: an allocation inside the window is seen.
TEST(SyclopdNoAlloc, CounterSeesAllocations) {
  const AllocCounts before = allocationCounts();
  // Called directly: a new-expression with its delete may be elided by the compiler.
  void* volatile p = std::malloc(64);
  std::free(p);
  void* volatile q = ::operator new(40);
  ::operator delete(q);
  EXPECT_EQ(allocationsSince(before), kMallocCounted ? 2 : 1);
}

// Every C allocation function glibc offers is counted, the obsolete ones too, and reallocarray
// refuses a size that overflows as glibc's does (null, ENOMEM), counted all the same.
TEST(SyclopdNoAlloc, CounterSeesEveryCAllocationFunction) {
  if (!kMallocCounted) GTEST_SKIP() << "the C allocator is counted on glibc without sanitizers";
  const AllocCounts before = allocationCounts();
  void* volatile p = std::calloc(4, 16);
  p = std::realloc(p, 128);
  p = reallocarray(p, 8, 32);
  std::free(p);
  p = std::aligned_alloc(64, 128);
  std::free(p);
  void* out = nullptr;
  EXPECT_EQ(posix_memalign(&out, 64, 100), 0);
  std::free(out);
  p = memalign(64, 100);
  std::free(p);
  p = valloc(100);
  std::free(p);
  p = pvalloc(100);
  std::free(p);
  EXPECT_EQ(allocationsSince(before), 8);
  errno = 0;
  const volatile std::size_t half = std::numeric_limits<std::size_t>::max() / 2;  // not folded
  EXPECT_EQ(reallocarray(nullptr, half, 3), nullptr);
  EXPECT_EQ(errno, ENOMEM);
  EXPECT_EQ(allocationsSince(before), 9);
}

// The watched thread's calls are counted apart: another thread's allocation is in the total
// only (what the tracer preloaded into syclopd reports for libcamera's threads).
TEST(SyclopdNoAlloc, WatchedThreadIsCountedApart) {
  if (!kMallocCounted) GTEST_SKIP() << "the C allocator is counted on glibc without sanitizers";
  std::atomic<int> stage{0};
  std::thread other([&stage] {
    while (stage.load() != 1) std::this_thread::yield();
    void* volatile p = std::malloc(32);
    std::free(p);
    stage.store(2);
  });
  const AllocCounts before = allocationCounts();
  watchThisThread();
  stage.store(1);
  while (stage.load() != 2) std::this_thread::yield();
  EXPECT_EQ(watchedThreadCounts().mallocs, 0);
  EXPECT_EQ(allocationsSince(before), 1);
  void* volatile p = std::malloc(32);
  std::free(p);
  EXPECT_EQ(watchedThreadCounts().mallocs, 1);
  other.join();
}

}  // namespace
}  // namespace syclop::test
