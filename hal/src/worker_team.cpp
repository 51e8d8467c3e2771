#include "syclop/hal/worker_team.hpp"

#include <algorithm>

namespace syclop {

WorkerTeam::WorkerTeam(int size) {
  for (int member = 1; member < std::max(size, 1); ++member)
    threads_.emplace_back([this, member] { serve(member); });
}

WorkerTeam::~WorkerTeam() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  start_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void WorkerTeam::run(Trampoline call, void* task) {
  if (threads_.empty()) {
    call(task, 0);
    return;
  }
  {
    const std::lock_guard lock(mutex_);
    task_ = task;
    call_ = call;
    pending_ = int(threads_.size());
    ++generation_;
  }
  start_.notify_all();
  call(task, 0);
  std::unique_lock lock(mutex_);
  done_.wait(lock, [this] { return pending_ == 0; });
}

void WorkerTeam::serve(int member) {
  std::uint64_t seen = 0;
  for (;;) {
    void* task = nullptr;
    Trampoline call = nullptr;
    {
      std::unique_lock lock(mutex_);
      start_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      task = task_;
      call = call_;
    }
    call(task, member);
    bool last = false;
    {
      const std::lock_guard lock(mutex_);
      last = --pending_ == 0;
    }
    if (last) done_.notify_one();
  }
}

}  // namespace syclop
