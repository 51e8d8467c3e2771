// The receiver's side of the CAN protocol above E2eChecker: frames in bus order in, verified
// groups or the reason a group failed out (board/can/README.md "Receiving"). What a C++ drive
// controller links; no heap, no exceptions, no I/O (describe() into a caller's buffer).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "syclop/can/frame.hpp"
#include "syclop/can/protocol.hpp"

namespace syclop::can {

// A set of messages: bit i is MessageKind i.
using MessageSet = std::uint8_t;
constexpr MessageSet messageBit(MessageKind kind) {
  return static_cast<MessageSet>(1u << static_cast<unsigned>(kind));
}
inline constexpr MessageSet kAllMessages = (1u << kMessageCount) - 1;

// Why a group was not verified. The assembler checks in this order and reports the first that
// applies, so a corrupt frame is named before the gap it leaves.
enum class GroupFault : std::uint8_t {
  kNone,              // every check passed
  kWrongLength,       // `message` has a DLC of `got`, not 8
  kWrongCrc,          // `message` carries CRC `got`, its bytes give `expected`
  kIncomplete,        // `messages` never arrived before the group ended
  kFrameTagMismatch,  // `messages` carry FrameTag `got` (the first of them), Status says `expected`
  kCounterRepeated,   // `message` came again with alive counter `got`; `expected` was next
  kCounterJump,       // `message` has alive counter `got`, not `expected`: frames were lost
                      // that no group reported missing, or the stream was cut and rejoined
  kInconsistent,      // intact, but breaks the sender's contract: Valid is not (Reason == Ok),
                      // or a valid group whose `message` carries a pose signal "not available"
  kUnknownId,         // a frame that is none of the seven messages (`id`); part of no group
};

// The short name of a fault, for tables and JSON ("ok", "bad-crc", "incomplete", ...).
const char* faultName(GroupFault fault);

struct GroupFailure {
  GroupFault fault = GroupFault::kNone;
  MessageKind message = MessageKind::kStatus;  // the message at fault (single-message faults)
  MessageSet messages = 0;    // kIncomplete: those missing; kFrameTagMismatch: those disagreeing
  std::uint8_t expected = 0;  // CRC, counter or FrameTag the receiver expected (see the fault)
  std::uint8_t got = 0;       // what the frame carried (or its DLC)
  std::uint32_t id = 0;       // kUnknownId: the frame's CAN ID with its flags
};

// One line in plain words, e.g. "SYCLOP_PoseXY: FrameTag 10, Status says 9". Writes at most
// out.size() - 1 characters and a terminating NUL; returns the length the whole text needs.
std::size_t describe(const GroupFailure& failure, std::span<char> out);
std::string describe(const GroupFailure& failure);

// What the assembler hands over when a group ends (or a frame belongs to none).
struct GroupResult {
  // The decoded group, set exactly when every check passed: a failed group never yields a pose.
  // A verified group may still be invalid (Status.Valid 0 and its Reason): the sender's verdict.
  std::optional<PoseGroup> group;
  // Status.FrameSeq when the group's Status arrived intact, to say which group failed.
  std::optional<std::uint32_t> frameSeq;
  GroupFailure failure;  // fault kNone exactly when `group` is set

  bool verified() const { return group.has_value(); }
  // The pose may be used: verified, and the sender says valid.
  bool usable() const { return group && group->status.valid; }
};

// Frames in bus order -> groups. A group starts at a Status, or at a message whose ID is not
// above the one before it (the sender sends in ID order, so that frame begins the next group),
// and ends at its Quality, at the start of the next group, or at finish(). Every frame of ours
// belongs to the group its position says, even one whose CRC fails: a corrupt Status still
// closes the group before it. Each lost or corrupt frame is reported once, by the group it was
// missing from; the alive counter then only flags losses that no group saw (a whole group lost,
// a stream cut and rejoined), so the group after a reported loss verifies again.
class GroupAssembler {
 public:
  explicit GroupAssembler(std::uint32_t baseId = kDefaultBaseId);

  // Takes the next frame; returns the group it ended (at most one per frame), or the frame's own
  // failure when it belongs to no group (an unknown ID; a repeated frame with no group open).
  std::optional<GroupResult> feed(const CanFrame& frame);
  // Ends the open group, if any (end of a log; a receiver's timeout: the group will not finish).
  std::optional<GroupResult> finish();
  // Forgets everything, counters included (e.g. after the receiver's own bus-off).
  void reset();

  std::uint32_t baseId() const { return checker_.baseId(); }

 private:
  std::optional<GroupResult> frameOnly(GroupFailure failure);
  void open();
  GroupResult close();
  void checkCounter(const E2eResult& e);
  GroupFailure firstFault() const;
  std::optional<GroupFailure> tagFault() const;
  std::optional<GroupFailure> contractFault() const;

  E2eChecker checker_;
  // Per message, across groups: frames reported missing or corrupt since its last good frame,
  // which the next good frame's counter jump is allowed to account for.
  std::array<std::uint8_t, kMessageCount> reportedLost_{};

  // The open group.
  bool open_ = false;
  std::size_t lastOffset_ = 0;  // ID offset of the last frame placed in it
  MessageSet seen_ = 0;         // messages with a frame in this group, intact or not
  MessageSet intact_ = 0;       // messages with an intact, new frame (decoded into group_)
  std::array<std::uint8_t, kMessageCount> tags_{};
  std::optional<GroupFailure> lengthFault_;
  std::optional<GroupFailure> crcFault_;
  std::optional<GroupFailure> counterFault_;
  PoseGroup group_;
};

}  // namespace syclop::can
