// How the localizer runs a stage on several threads without owning any (algo makes no OS
// calls): the layers above hand it a runner (hal's WorkerTeam).
#pragma once

namespace syclop {

class ShareRunner {
 public:
  virtual ~ShareRunner() = default;
  // How many shares a run splits a task into.
  virtual int shares() const = 0;
  // Calls task(context, share) for share = 0 .. shares() - 1, at once, and returns when every
  // call has; allocates nothing. Not reentrant.
  virtual void run(void (*task)(void*, int), void* context) = 0;
};

}  // namespace syclop
