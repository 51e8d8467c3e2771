// Where syclopd tells an allocation tracer that its loop starts and ends. The tracer
// (tests/support/alloc_trace.cpp, preloaded with LD_PRELOAD) defines the hook; in production
// nothing does, and the checkpoints cost a null test.
#pragma once

#include <cstdint>

namespace syclop {

class AllocCheckpoint {
 public:
  // Looks the hook up by name in the process (dlsym): at start-up, since that may allocate.
  AllocCheckpoint();

  // Tells the tracer, if there is one, that the loop is at `name` ("loop-start", "loop-end")
  // after `steps` steps.
  void operator()(const char* name, std::uint64_t steps) const {
    if (hook_ != nullptr) hook_(name, steps);
  }

 private:
  void (*hook_)(const char* name, std::uint64_t steps) = nullptr;
};

}  // namespace syclop
