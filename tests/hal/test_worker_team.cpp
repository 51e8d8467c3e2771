// The thread team the localizer's parallel stages run on: each run calls every share once, on
// as many threads, and returns only when all have returned.
#include <gtest/gtest.h>
#include <sched.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <set>
#include <thread>

#include "syclop/hal/worker_team.hpp"

namespace syclop {
namespace {

struct Tally {
  std::array<std::atomic<int>, 8> calls{};
  std::array<std::thread::id, 8> thread{};
  std::atomic<int> running{0}, most{0};
};

void count(void* context, int share) {
  auto& t = *static_cast<Tally*>(context);
  const int now = ++t.running;
  for (int seen = t.most; now > seen && !t.most.compare_exchange_weak(seen, now);) {
  }
  t.thread[std::size_t(share)] = std::this_thread::get_id();
  ++t.calls[std::size_t(share)];
  std::this_thread::sleep_for(std::chrono::microseconds(200));  // so that the shares overlap
  --t.running;
}

TEST(WorkerTeam, EveryRunCallsEachShareOnceAndWaitsForAll) {
  for (const int size : {1, 2, 3, 5}) {
    WorkerTeam team(size);
    ASSERT_EQ(team.shares(), size);
    Tally t;
    constexpr int kRuns = 200;
    for (int run = 0; run < kRuns; ++run) {
      team.run(count, &t);
      EXPECT_EQ(t.running, 0) << "run returned before its shares";
    }
    std::set<std::thread::id> threads;
    for (int share = 0; share < 8; ++share) {
      EXPECT_EQ(t.calls[std::size_t(share)], share < size ? kRuns : 0) << "size " << size;
      if (share < size) threads.insert(t.thread[std::size_t(share)]);
    }
    EXPECT_EQ(int(threads.size()), size) << "each share on a thread of its own";
    EXPECT_EQ(t.thread[0], std::this_thread::get_id()) << "share 0 on the caller's thread";
    EXPECT_LE(t.most, size);
    EXPECT_GE(t.most, size > 1 ? 2 : 1) << "the shares ran at once";
  }
}

TEST(WorkerTeam, SizeBelowOneRunsOnTheCallerAlone) {
  WorkerTeam team(0);
  EXPECT_EQ(team.shares(), 1);
  Tally t;
  team.run(count, &t);
  EXPECT_EQ(t.calls[0], 1);
  EXPECT_EQ(t.thread[0], std::this_thread::get_id());
}

// Members poll for work only when each has a CPU of its own: on fewer CPUs (the emulated
// board's one) a polling member would take the CPU from the share that has work. Either way
// every run completes.
TEST(WorkerTeam, PollsOnlyWithACpuPerMember) {
  cpu_set_t set;
  CPU_ZERO(&set);
  ASSERT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
  const int cpus = CPU_COUNT(&set);
  for (const int size : {1, 2, cpus, cpus + 1, 2 * cpus + 1}) {
    if (size > 8) continue;  // the tally's room
    WorkerTeam team(size);
    EXPECT_EQ(team.polls(), team.shares() > 1 && team.shares() <= cpus) << "size " << size;
    Tally t;
    for (int run = 0; run < 50; ++run) team.run(count, &t);
    for (int share = 0; share < std::min(team.shares(), 8); ++share)
      EXPECT_EQ(t.calls[std::size_t(share)], 50) << "size " << size;
  }
}

TEST(WorkerTeam, AnIdleTeamStopsWhenDestroyed) {
  for (int i = 0; i < 50; ++i) WorkerTeam team(4);  // joins its threads; a hang fails the test
  SUCCEED();
}

}  // namespace
}  // namespace syclop
