// The tracer's hook found by dlsym rather than as a weak symbol: a weak undefined reference in a
// PIE may be resolved to null at link time, and a preloaded library could then never supply it.
#include "alloc_checkpoint.hpp"

#include <dlfcn.h>

namespace syclop {

AllocCheckpoint::AllocCheckpoint() {
  void* symbol = ::dlsym(RTLD_DEFAULT, "syclop_alloc_checkpoint");
  hook_ = reinterpret_cast<void (*)(const char*, std::uint64_t)>(symbol);
}

}  // namespace syclop
