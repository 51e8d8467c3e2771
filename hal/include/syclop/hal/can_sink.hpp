// Where the CAN output's frames go: the bus (SocketCAN) on the robot, a candump log on the host.
#pragma once

#include <cstdint>
#include <span>

#include "syclop/can/frame.hpp"
#include "syclop/hal/clock.hpp"

namespace syclop {

// The bus as the sink last saw it.
enum class BusState : std::uint8_t {
  kActive,   // frames go out
  kPassive,  // error-passive or warning: frames still go out, the bus is noisy
  kBusOff,   // the controller left the bus; frames are dropped until it comes back
  kDown,     // interface down or gone; the sink retries with back-off, frames are dropped
};

const char* busStateName(BusState state);

struct CanSinkCounters {
  std::uint64_t sent = 0;         // frames handed to the bus
  std::uint64_t dropped = 0;      // frames not sent (queue full, bus-off, down): never waited for
  std::uint64_t errorFrames = 0;  // error frames reported by the controller
  std::uint64_t busOffs = 0;      // entries into bus-off
  std::uint64_t recoveries = 0;   // returns from bus-off or down to a working bus
  std::uint64_t errors = 0;       // failed system calls other than a full queue
};

struct SendResult {
  int sent = 0;     // frames accepted, from the front of the span
  int dropped = 0;  // frames given up (the rest)
};

// Contract: send() never blocks and never allocates: a frame the bus cannot take now is dropped
// and counted, because a stale pose is worth less than the next one. poll() reads the
// controller's error reports and tries a reconnect when due; the CAN output calls it once per
// cycle. When the bus comes back after kBusOff or kDown, takeRecovered() is true once, so the
// next group can say so (Reason BusRecovered). fatalError() is empty while frames can still go
// out; a sink that never can again (a log file that cannot be written) says why in one line.
class CanSink {
 public:
  virtual ~CanSink() = default;

  virtual SendResult send(std::span<const CanFrame> frames) = 0;
  virtual void poll(MonoNs now) = 0;
  virtual BusState state() const = 0;
  virtual bool takeRecovered() = 0;
  virtual CanSinkCounters counters() const = 0;
  virtual const char* lastError() const = 0;
  virtual const char* fatalError() const = 0;
};

}  // namespace syclop
