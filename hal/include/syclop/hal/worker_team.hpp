// A fixed team of threads for the localizer's parallel stages: started once, then each run
// hands every member one share of a task and waits for all, allocating nothing.
#pragma once

#include <pthread.h>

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
  std::uint64_t generation_ = 0;  // of the run the members are to do
  int pending_ = 0;               // members of this run still working
  bool stop_ = false;
  void* task_ = nullptr;
  Trampoline call_ = nullptr;
};

}  // namespace syclop
