#include "syclop/hal/worker_team.hpp"

#include <algorithm>

namespace syclop {

WorkerTeam::WorkerTeam(int size) {
  const int members = std::max(size, 1);
  starts_.reserve(std::size_t(members));  // stable addresses for the threads' arguments
  threads_.reserve(std::size_t(members));
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, kStackBytes);
  for (int member = 1; member < members; ++member) {
    starts_.push_back({this, int(threads_.size()) + 1});
    pthread_t t;
    if (pthread_create(&t, &attr, entry, &starts_.back()) != 0) {
      starts_.pop_back();
      break;
    }
    threads_.push_back(t);
  }
  pthread_attr_destroy(&attr);
}

void* WorkerTeam::entry(void* start) {
  const Start& s = *static_cast<const Start*>(start);
  s.team->serve(s.member);
  return nullptr;
}

WorkerTeam::~WorkerTeam() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  start_.notify_all();
  for (const pthread_t t : threads_) pthread_join(t, nullptr);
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
