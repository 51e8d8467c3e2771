// The pose output on CAN: each report becomes the seven-message group of board/can/syclop.dbc
// (can::GroupEncoder) and goes to a CanSink (the bus on the robot, a candump log on the host).
#pragma once

#include <cstddef>
#include <cstdint>

#include "syclop/can/protocol.hpp"
#include "syclop/hal/can_sink.hpp"
#include "syclop/hal/log.hpp"
#include "syclop/hal/pose_output.hpp"

namespace syclop {

// The wire code of a status (the same name in the DBC's VAL_ table).
can::Reason canReason(PoseStatus status);

// The group a report goes out as: mm and degrees, the pose and its sigmas only when valid,
// FrameSeq and DroppedFrames cut to their 32-bit fields (the wire keeps fewer bits still).
can::PoseGroup canGroup(const PoseReport& report);

// Borrows the sink, which outlives it. When the sink says the bus came back (takeRecovered),
// the next group goes out invalid with Reason BusRecovered whatever the report held: frames
// queued before the bus-off may be gone, and the receiver resynchronises on that group. Only the
// bus needs that; other outputs publish the report as it is.
class CanOutput final : public PoseOutput {
 public:
  CanOutput(CanSink& sink, std::uint32_t baseId, Log& log);

  void publish(const PoseReport& report) override;
  // Polls the sink and logs each change of the bus state.
  void poll(MonoNs now) override;
  void formatState(char* out, std::size_t size) const override;
  void report(Log& log) const override;
  const char* fatalError() const override { return sink_.fatalError(); }

 private:
  CanSink& sink_;
  can::GroupEncoder encoder_;
  Log& log_;
  BusState lastState_;
};

}  // namespace syclop
