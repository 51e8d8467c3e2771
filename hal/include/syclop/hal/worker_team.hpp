// A fixed team of threads for the localizer's parallel stages: started once, then each run
// hands every member one share of a task and waits for all, allocating nothing.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "syclop/algo/localization/share_runner.hpp"

namespace syclop {

class WorkerTeam final : public ShareRunner {
 public:
  // `size` members: the caller's thread and size - 1 started here (size >= 1).
  explicit WorkerTeam(int size);
  ~WorkerTeam();
  WorkerTeam(const WorkerTeam&) = delete;
  WorkerTeam& operator=(const WorkerTeam&) = delete;

  int shares() const override { return int(threads_.size()) + 1; }
  // Share 0 on the caller's thread.
  void run(void (*task)(void*, int), void* context) override;

 private:
  using Trampoline = void (*)(void*, int);
  void serve(int member);

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  std::uint64_t generation_ = 0;  // of the run the members are to do
  int pending_ = 0;               // members of this run still working
  bool stop_ = false;
  void* task_ = nullptr;
  Trampoline call_ = nullptr;
};

}  // namespace syclop
