// The CAN sink on a real bus: SocketCAN raw socket, non-blocking, error frames watched.
#pragma once

#include <memory>
#include <string>

#include "syclop/algo/core/result.hpp"
#include "syclop/hal/can_sink.hpp"
#include "syclop/hal/clock.hpp"
#include "syclop/hal/log.hpp"

namespace syclop {

struct SocketCanOptions {
  std::string interface = "can0";
  MonoNs backoffMinNs = msToNs(100);  // reopen delay when the interface is down or gone
  MonoNs backoffMaxNs = msToNs(2000);
  MonoNs linkCheckNs = msToNs(100);  // while bus-off or down: how often to look at the link
};

// States: kDown (no socket, or the interface is not up) -> kActive <-> kPassive -> kBusOff ->
// (controller restart seen, or the link running again) -> kActive with takeRecovered() once.
// A full transmit queue (ENOBUFS / EAGAIN) drops the frame and counts it: never blocks.
class SocketCanSink final : public CanSink {
 public:
  // Only an unusable name is an error; an interface that is not there yet starts as kDown.
  static Result<std::unique_ptr<SocketCanSink>> create(const SocketCanOptions& options, Log& log,
                                                       Clock& clock);
  ~SocketCanSink() override;
  SocketCanSink(const SocketCanSink&) = delete;
  SocketCanSink& operator=(const SocketCanSink&) = delete;

  SendResult send(std::span<const CanFrame> frames) override;
  void poll(MonoNs now) override;
  BusState state() const override { return state_; }
  bool takeRecovered() override;
  CanSinkCounters counters() const override { return counters_; }
  const char* lastError() const override { return error_; }
  // A bus comes back (or the interface reappears): never fatal.
  const char* fatalError() const override { return ""; }

 private:
  SocketCanSink(const SocketCanOptions& options, Log& log, Clock& clock);
  bool open();
  void close();
  bool linkRunning() const;
  void readErrors();
  void enter(BusState state, const char* why);
  void fail(const char* what, int err);

  SocketCanOptions options_;
  Log& log_;
  Clock& clock_;
  int fd_ = -1;
  BusState state_ = BusState::kDown;
  bool recovered_ = false;
  bool everUp_ = false;
  MonoNs backoffNs_ = 0;
  MonoNs retryAt_ = 0;
  MonoNs lastLinkCheck_ = 0;
  CanSinkCounters counters_;
  char error_[160] = {};
};

}  // namespace syclop
