// A CAN sink writing the can-utils log format, "(sec.usec) can0 ID#DATA" per frame, to a file:
// the host's bus. canplayer replays the log onto a real bus; cantools and the tests decode it.
#pragma once

#include <memory>
#include <string>

#include "syclop/algo/core/result.hpp"
#include "syclop/hal/can_sink.hpp"

namespace syclop {

class CandumpSink final : public CanSink {
 public:
  // Creates (truncates) `path`; `interface` names the bus in every line ("can0").
  static Result<std::unique_ptr<CandumpSink>> create(const std::string& path,
                                                     const std::string& interface);
  // Writes to an open descriptor, which the sink then owns and closes; `name` names it in
  // errors.
  static Result<std::unique_ptr<CandumpSink>> fromFd(int fd, const std::string& interface,
                                                     const std::string& name);
  // Whether create(path) could write there, without creating or truncating anything (for
  // syclopd --check): an existing file must be writable and not a folder; a new one needs a
  // writable folder. The error is the one create() would give.
  static Status checkTarget(const std::string& path);
  ~CandumpSink() override;
  CandumpSink(const CandumpSink&) = delete;
  CandumpSink& operator=(const CandumpSink&) = delete;

  // Stamps each frame with the wall clock (as candump does). A failed write drops the frame and
  // is fatal: a log with a hole in it is no record of the bus, so the daemon stops and says why.
  SendResult send(std::span<const CanFrame> frames) override;
  void poll(MonoNs) override {}
  BusState state() const override { return BusState::kActive; }
  bool takeRecovered() override { return false; }
  CanSinkCounters counters() const override { return counters_; }
  const char* lastError() const override { return lastError_; }
  const char* fatalError() const override { return fatal_; }

 private:
  CandumpSink(int fd, const std::string& interface, const std::string& name)
      : fd_(fd), interface_(interface), name_(name) {}

  int fd_;
  std::string interface_;
  std::string name_;
  CanSinkCounters counters_;
  const char* lastError_ = "";
  char fatal_[320] = {};
};

}  // namespace syclop
