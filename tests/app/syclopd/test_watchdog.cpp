// syclopd_watchdog: systemd's watchdog as the loop feeds it. systemd stops the service when two
// kicks are further apart than WatchdogSec, so the longest gap between kicks must stay within
// the longest step (the cycle deadline), whatever the steps' rhythm; on a manual clock the gaps
// are exact.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "loop_fakes.hpp"
#include "pose_loop.hpp"
#include "syclop/hal/can_output.hpp"
#include "syclop/hal/log.hpp"
#include "syclop/hal/watchdog.hpp"

namespace syclop::test {
namespace {

// An armed watchdog (as under systemd with WatchdogSec=) that records when it was kicked.
class RecordingWatchdog final : public Watchdog {
 public:
  RecordingWatchdog(const Clock& clock, MonoNs interval) : clock_(clock), interval_(interval) {}
  void ready() override {}
  void kick() override { kicks.push_back(clock_.now()); }
  void status(const char*) override {}
  void stopping() override {}
  MonoNs intervalNs() const override { return interval_; }

  // The longest time between two kicks (and from `start` to the first).
  MonoNs longestGap(MonoNs start) const {
    MonoNs longest = 0;
    MonoNs last = start;
    for (MonoNs k : kicks) {
      longest = std::max(longest, k - last);
      last = k;
    }
    return longest;
  }
  std::vector<MonoNs> kicks;

 private:
  const Clock& clock_;
  MonoNs interval_;
};

struct Gaps {
  MonoNs longest = 0;
  std::size_t kicks = 0;
};

// A triggered loop whose trigger stays silent (each step waits out the cycle deadline, then
// reports NoFrame) or fires every `edgePeriod`, with systemd's 2 s watchdog.
Gaps runLoop(MonoNs cycleDeadline, MonoNs edgePeriod, int steps) {
  constexpr int kW = 96;
  constexpr int kH = 72;
  const MonoNs start = 1000 * kNsPerSecond;
  ManualClock clock(start);
  FakeFrameLocalizer localizer(kW, kH);
  ScriptedCanSink sink;
  NullLog log;
  CanOutput output(sink, can::kDefaultBaseId, log);
  RecordingWatchdog watchdog(clock, 2 * kNsPerSecond);
  std::vector<MonoNs> edges;
  for (int i = 1; edgePeriod > 0 && i <= steps; ++i) edges.push_back(start + i * edgePeriod);
  ScriptedTrigger trigger(clock, edges);
  using S = ScriptedSource::Step;
  // Each edge's frame is captured 10 ms after it.
  ScriptedSource source(clock, kW, kH, 10 * kNsPerMs,
                        std::vector<S>(std::size_t(steps), S::kFrame));
  LoopOptions options;
  options.timing.cycleDeadlineNs = cycleDeadline;
  options.timing.startupGraceNs = 0;
  PoseLoop loop({clock, source, &trigger, localizer, output, watchdog, log}, options);
  for (int i = 0; i < steps && loop.step() == PoseLoop::StepResult::kContinue; ++i) {
  }
  return {watchdog.longestGap(start), watchdog.kicks.size()};
}

TEST(SyclopdWatchdog, SilentTriggerStepsJustUnderHalfTheIntervalKeepGapsToOneStep) {
  // Steps of 990 ms: a kick rate-limited to half the 2 s interval skipped every other step and
  // let kicks come 1.98 s apart, a hair from systemd's limit before any localization time.
  const MonoNs deadline = 990 * kNsPerMs;
  const Gaps g = runLoop(deadline, 0, 20);
  EXPECT_EQ(g.kicks, 20u);
  EXPECT_LE(g.longest, deadline + kNsPerMs) << "longest gap " << g.longest / kNsPerMs << " ms";
}

TEST(SyclopdWatchdog, TriggeredFramesKickEveryStep) {
  // Edges every 700 ms inside a 1 s cycle deadline: one step per edge, one kick per step (a
  // limit of half the interval kicked every other edge, 1.4 s apart).
  const MonoNs period = 700 * kNsPerMs;
  const Gaps g = runLoop(1000 * kNsPerMs, period, 12);
  EXPECT_EQ(g.kicks, 12u);
  EXPECT_LE(g.longest, period + 10 * kNsPerMs) << "longest gap " << g.longest / kNsPerMs << " ms";
}

}  // namespace
}  // namespace syclop::test
