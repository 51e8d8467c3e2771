#include "syclop/hal/worker_team.hpp"

#include <sched.h>

#include <algorithm>
#include <chrono>

namespace syclop {
namespace {

// Calls ready() until it says yes or kPollMicros have passed; returns what it said last.
template <typename Ready>
bool pollFor(Ready ready) {
  using Clock = std::chrono::steady_clock;
  const auto until = Clock::now() + std::chrono::microseconds(WorkerTeam::kPollMicros);
  while (!ready()) {
    if (Clock::now() >= until) return false;
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    asm volatile("yield");
#endif
  }
  return true;
}

// The CPUs this process may run on.
int cpusAllowed() {
  cpu_set_t set;
  CPU_ZERO(&set);
  return sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : 1;
}

}  // namespace

WorkerTeam::WorkerTeam(int size) {
  const int members = std::max(size, 1);
  // Polling where members share a CPU would take it from the one that has work. Set before
  // the members start, who read it.
  poll_ = members > 1 && members <= cpusAllowed();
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
    stop_.store(true);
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
    pending_.store(int(threads_.size()));
    generation_.fetch_add(1);
  }
  start_.notify_all();
  call(task, 0);
  const auto finished = [this] { return pending_.load() == 0; };
  if (poll_ && pollFor(finished)) return;
  std::unique_lock lock(mutex_);
  done_.wait(lock, finished);
}

void WorkerTeam::serve(int member) {
  std::uint64_t seen = 0;
  for (;;) {
    void* task = nullptr;
    Trampoline call = nullptr;
    const auto due = [&] { return stop_.load() || generation_.load() != seen; };
    if (poll_) pollFor(due);
    {
      std::unique_lock lock(mutex_);
      start_.wait(lock, due);
      if (stop_.load()) return;
      seen = generation_.load();
      task = task_;
      call = call_;
    }
    call(task, member);
    // The last member wakes the caller; under the mutex, so that a caller about to sleep on
    // done_ (it checked pending_ holding it) is already waiting.
    if (pending_.fetch_sub(1) == 1) {
      const std::lock_guard lock(mutex_);
      done_.notify_one();
    }
  }
}

}  // namespace syclop
