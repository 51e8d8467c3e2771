// A fixed team of threads for the localizer's parallel stages: started once, then each run
// hands every member one share of a task and waits for all, allocating nothing.
#pragma once

#include <pthread.h>

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <vector>

#include "syclop/algo/localization/share_runner.hpp"

namespace syclop {

class WorkerTeam final : public ShareRunner {
 public:
  // `size` members: the caller's thread and size - 1 started here (size >= 1), each on a stack
  // of kStackBytes (the default of 8 MB would all be resident in a process that locks its
  // memory, as syclopd does). A thread the system refuses is left out: shares() says how many.
  static constexpr std::size_t kStackBytes = 512 * 1024;
  explicit WorkerTeam(int size);
  ~WorkerTeam();
  WorkerTeam(const WorkerTeam&) = delete;
  WorkerTeam& operator=(const WorkerTeam&) = delete;

  int shares() const override { return int(threads_.size()) + 1; }
  // Share 0 on the caller's thread.
  void run(void (*task)(void*, int), void* context) override;
  // Runs come in bursts (a search's base scan, then its fine search, then the next tilt's):
  // when every member has a CPU of its own, a member polls this long for the next run after
  // one, and the caller for the members' end, before sleeping. Waking a sleeping thread took
  // 32 us p50, 54 us p99 here, twice a run.
  static constexpr int kPollMicros = 1000;
  bool polls() const { return poll_; }

 private:
  using Trampoline = void (*)(void*, int);
  struct Start {
    WorkerTeam* team;
    int member;
  };
  static void* entry(void* start);
  void serve(int member);

  std::vector<Start> starts_;
  std::vector<pthread_t> threads_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  std::atomic<std::uint64_t> generation_{0};  // of the run the members are to do
  std::atomic<int> pending_{0};               // members of this run still working
  std::atomic<bool> stop_{false};
  bool poll_ = false;  // every member has a CPU of its own
  void* task_ = nullptr;
  Trampoline call_ = nullptr;
};

}  // namespace syclop
