// Names of bus states, for logs and status lines.
#include "syclop/hal/can_sink.hpp"

namespace syclop {

const char* busStateName(BusState state) {
  switch (state) {
    case BusState::kActive:
      return "active";
    case BusState::kPassive:
      return "passive";
    case BusState::kBusOff:
      return "bus-off";
    case BusState::kDown:
      return "down";
  }
  return "?";
}

}  // namespace syclop
