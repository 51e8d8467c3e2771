// Groups of the CAN pose stream assembled from frames in bus order and verified (E2E, FrameTag,
// completeness, the sender's contract).
#include "syclop/can/group_assembler.hpp"

#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace syclop::can {

namespace {

std::size_t index(MessageKind kind) {
  return static_cast<std::size_t>(kind);
}

MessageKind kindAt(std::size_t i) {
  return static_cast<MessageKind>(i);
}

bool contains(MessageSet set, MessageKind kind) {
  return (set & messageBit(kind)) != 0;
}

// printf into a fixed buffer, remembering the length the whole text needs.
class TextOut {
 public:
  explicit TextOut(std::span<char> out) : out_(out) {
    if (!out_.empty()) out_[0] = '\0';
  }

  [[gnu::format(printf, 2, 3)]] void add(const char* format, ...) {
    char* at = length_ < out_.size() ? out_.data() + length_ : nullptr;
    const std::size_t room = at ? out_.size() - length_ : 0;
    va_list args;
    va_start(args, format);
    const int n = std::vsnprintf(at, room, format, args);
    va_end(args);
    if (n > 0) length_ += static_cast<std::size_t>(n);
  }

  // "A, B and C" from the names of the messages in `set`.
  void addNames(MessageSet set) {
    const char* separator = "";
    for (std::size_t i = 0; i < kMessageCount; ++i) {
      if (!contains(set, kindAt(i))) continue;
      add("%s%s", separator, kMessages[i].name);
      separator = ", ";
    }
  }

  std::size_t length() const { return length_; }

 private:
  std::span<char> out_;
  std::size_t length_ = 0;
};

}  // namespace

const char* faultName(GroupFault fault) {
  switch (fault) {
    case GroupFault::kNone:
      return "ok";
    case GroupFault::kWrongLength:
      return "bad-length";
    case GroupFault::kWrongCrc:
      return "bad-crc";
    case GroupFault::kIncomplete:
      return "incomplete";
    case GroupFault::kFrameTagMismatch:
      return "frame-tag";
    case GroupFault::kCounterRepeated:
      return "counter-repeat";
    case GroupFault::kCounterJump:
      return "counter-jump";
    case GroupFault::kInconsistent:
      return "inconsistent";
    case GroupFault::kUnknownId:
      return "unknown-id";
  }
  return "?";
}

std::size_t describe(const GroupFailure& f, std::span<char> out) {
  TextOut text(out);
  const char* name = messageSpec(f.message).name;
  switch (f.fault) {
    case GroupFault::kNone:
      text.add("verified");
      break;
    case GroupFault::kWrongLength:
      text.add("%s: DLC %u, not %u", name, unsigned(f.got), unsigned(kFrameLength));
      break;
    case GroupFault::kWrongCrc:
      text.add("%s: CRC 0x%02X, its bytes give 0x%02X", name, unsigned(f.got),
               unsigned(f.expected));
      break;
    case GroupFault::kIncomplete:
      text.add("missing ");
      text.addNames(f.messages);
      break;
    case GroupFault::kFrameTagMismatch:
      text.add("FrameTag %u in ", unsigned(f.got));
      text.addNames(f.messages);
      text.add(", Status says %u", unsigned(f.expected));
      break;
    case GroupFault::kCounterRepeated:
      text.add("%s: alive counter %u repeated, expected %u", name, unsigned(f.got),
               unsigned(f.expected));
      break;
    case GroupFault::kCounterJump:
      text.add("%s: alive counter %u, expected %u", name, unsigned(f.got), unsigned(f.expected));
      break;
    case GroupFault::kInconsistent:
      if (f.message == MessageKind::kStatus)
        text.add("%s: Valid and Reason disagree", name);
      else
        text.add("%s: pose not available in a valid group", name);
      break;
    case GroupFault::kUnknownId:
      if (f.id & kCanErrFlag)
        text.add("error frame 0x%08X", unsigned(f.id));
      else if (f.id & kCanEffFlag)
        text.add("unknown id 0x%08X (extended)", unsigned(f.id & kCanEffMask));
      else
        text.add("unknown id 0x%03X%s", unsigned(f.id & kCanSffMask),
                 (f.id & kCanRtrFlag) ? " (remote frame)" : "");
      break;
  }
  return text.length();
}

std::string describe(const GroupFailure& failure) {
  std::string s(describe(failure, std::span<char>{}), '\0');
  // The buffer holds the terminating NUL too; std::string keeps one past size().
  describe(failure, std::span<char>(s.data(), s.size() + 1));
  return s;
}

GroupAssembler::GroupAssembler(std::uint32_t baseId) : checker_(baseId) {
  reset();
}

void GroupAssembler::reset() {
  checker_.reset();
  reportedLost_.fill(0);
  open_ = false;
}

std::optional<GroupResult> GroupAssembler::frameOnly(GroupFailure failure) {
  GroupResult r;
  r.failure = failure;
  return r;
}

void GroupAssembler::open() {
  open_ = true;
  lastOffset_ = 0;
  seen_ = 0;
  intact_ = 0;
  tags_.fill(0);
  lengthFault_.reset();
  crcFault_.reset();
  counterFault_.reset();
  group_ = PoseGroup{};
}

std::optional<GroupResult> GroupAssembler::feed(const CanFrame& frame) {
  const E2eResult e = checker_.check(frame);
  if (e.status == E2eStatus::kNotOurs)
    return frameOnly({.fault = GroupFault::kUnknownId, .id = frame.id});
  const std::size_t offset = index(e.kind);

  // A repeated frame is old data: it fails the group it lands in but does not place the group
  // boundaries (a duplicated Status must not split a group).
  if (e.status == E2eStatus::kRepeated) {
    const GroupFailure repeat{.fault = GroupFault::kCounterRepeated,
                              .message = e.kind,
                              .expected = static_cast<std::uint8_t>((e.header.counter + 1) & 0x0F),
                              .got = e.header.counter};
    if (!open_) return frameOnly(repeat);
    if (!counterFault_) counterFault_ = repeat;
    return std::nullopt;
  }

  std::optional<GroupResult> ended;
  if (open_ && (e.kind == MessageKind::kStatus || offset <= lastOffset_)) ended = close();
  if (!open_) open();
  lastOffset_ = offset;
  seen_ |= messageBit(e.kind);

  if (e.status == E2eStatus::kWrongLength) {
    if (!lengthFault_)
      lengthFault_ = {.fault = GroupFault::kWrongLength, .message = e.kind, .got = frame.len};
    ++reportedLost_[offset];
  } else if (e.status == E2eStatus::kWrongCrc) {
    if (!crcFault_)
      crcFault_ = {.fault = GroupFault::kWrongCrc,
                   .message = e.kind,
                   .expected = e2eCrc(messageSpec(e.kind).dataId, frame),
                   .got = frame.data[0]};
    ++reportedLost_[offset];
  } else {
    checkCounter(e);
    intact_ |= messageBit(e.kind);
    tags_[offset] = e.header.frameTag;
    decodeInto(e.kind, frame, group_);
  }

  // Quality is the highest ID, so a Quality never ended the group before it: `ended` is empty.
  if (e.kind == MessageKind::kQuality) return close();
  return ended;
}

std::optional<GroupResult> GroupAssembler::finish() {
  if (!open_) return std::nullopt;
  return close();
}

void GroupAssembler::checkCounter(const E2eResult& e) {
  std::uint8_t& reported = reportedLost_[index(e.kind)];
  if (e.status == E2eStatus::kInitial) {
    reported = 0;  // nothing to compare with yet
    return;
  }
  // The counter moved by lost + 1; every frame a group already reported missing or corrupt
  // accounts for one of those steps. Fewer steps than reports is harmless (a corrupt frame that
  // was not ours to count); more means frames vanished that no group reported.
  const auto expected = static_cast<std::uint8_t>((e.header.counter - e.lost + reported) & 0x0F);
  const bool unreported = e.lost > reported;
  reported = 0;
  if (!unreported || counterFault_) return;
  counterFault_ = {.fault = GroupFault::kCounterJump,
                   .message = e.kind,
                   .expected = expected,
                   .got = e.header.counter};
}

GroupResult GroupAssembler::close() {
  open_ = false;
  // A message with no frame at all in the group: lost before us, one step of its counter.
  for (std::size_t i = 0; i < kMessageCount; ++i)
    if (!contains(seen_, kindAt(i))) ++reportedLost_[i];

  GroupResult r;
  if (contains(intact_, MessageKind::kStatus)) r.frameSeq = group_.status.frameSeq;
  r.failure = firstFault();
  if (r.failure.fault == GroupFault::kNone) r.group = group_;
  return r;
}

GroupFailure GroupAssembler::firstFault() const {
  if (lengthFault_) return *lengthFault_;
  if (crcFault_) return *crcFault_;
  if (intact_ != kAllMessages)
    return {.fault = GroupFault::kIncomplete,
            .messages = static_cast<MessageSet>(kAllMessages & ~intact_)};
  if (const std::optional<GroupFailure> tag = tagFault()) return *tag;
  if (counterFault_) return *counterFault_;
  if (const std::optional<GroupFailure> contract = contractFault()) return *contract;
  return {};
}

// Status' FrameSeq names the camera frame; every message, Status included, must carry its low
// four bits.
std::optional<GroupFailure> GroupAssembler::tagFault() const {
  const auto expected = static_cast<std::uint8_t>(group_.status.frameSeq & 0x0F);
  GroupFailure f{.fault = GroupFault::kFrameTagMismatch, .expected = expected};
  for (std::size_t i = 0; i < kMessageCount; ++i) {
    if (tags_[i] == expected) continue;
    if (f.messages == 0) f.got = tags_[i];
    f.messages |= messageBit(kindAt(i));
  }
  if (f.messages == 0) return std::nullopt;
  return f;
}

// What GroupEncoder guarantees on the wire, so a group that breaks it did not come from a
// working sender (README "Encoding rules").
std::optional<GroupFailure> GroupAssembler::contractFault() const {
  const StatusMsg& s = group_.status;
  if (s.valid != (s.reason == Reason::kOk))
    return GroupFailure{.fault = GroupFault::kInconsistent, .message = MessageKind::kStatus};
  if (!s.valid) return std::nullopt;
  const auto missing = [](MessageKind kind) {
    return GroupFailure{.fault = GroupFault::kInconsistent, .message = kind};
  };
  if (std::isnan(group_.xy.xMm) || std::isnan(group_.xy.yMm)) return missing(MessageKind::kPoseXy);
  if (std::isnan(group_.zRz.zMm) || std::isnan(group_.zRz.rzDeg))
    return missing(MessageKind::kPoseZRz);
  if (std::isnan(group_.tilt.rxDeg) || std::isnan(group_.tilt.ryDeg))
    return missing(MessageKind::kPoseTilt);
  return std::nullopt;
}

}  // namespace syclop::can
