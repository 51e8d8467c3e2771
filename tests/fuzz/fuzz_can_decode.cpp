// Fuzz target: the receiver's path, frames from the bus -> E2E check -> decoders, and the same
// frames through the group verifier, whose results must keep its contract. The input is a
// sequence of 10-byte records: flags, length, 8 data bytes; flag bit 7 asks for a right CRC so
// the fuzzer reaches the decoders past the E2E check, bits 0..3 pick the message (8 and up: an
// ID that is not ours), bits 4..6 set the extended / RTR / error flags.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "syclop/can/group_assembler.hpp"
#include "syclop/can/protocol.hpp"

namespace {

using namespace syclop::can;

// Every data signal decodes to a value that encodes back to the same bits, unless the sender put
// a raw value outside the meaningful range there (which only a faulty sender does).
void checkSignals(const syclop::CanFrame& f, MessageKind kind) {
  for (const SignalSpec& s : kDataSignals) {
    if (s.message != kind) continue;
    const std::int32_t raw = getRaw(f, s);
    const double phys = toPhysical(s, raw);
    const bool meaningful = (raw >= s.rawMin && raw <= s.rawMax) || raw == s.invalidRaw;
    if (meaningful && toRaw(s, phys) != raw) std::abort();
    if (std::isnan(phys) != (raw == s.invalidRaw)) std::abort();
  }
}

// A group comes with a pose exactly when it passed; a passed group names its frame, keeps the
// sender's Valid/Reason rule and, when valid, carries a whole pose; the text always fits.
void checkGroup(const GroupResult& r) {
  if (r.group.has_value() != (r.failure.fault == GroupFault::kNone)) std::abort();
  char text[24];
  const std::size_t length = describe(r.failure, text);
  const void* end = std::memchr(text, '\0', sizeof text);
  if (length == 0 || !end || std::strlen(text) != std::min(length, sizeof text - 1)) std::abort();
  if (!r.group) return;
  const PoseGroup& g = *r.group;
  if (r.frameSeq != g.status.frameSeq) std::abort();
  if (g.status.valid != (g.status.reason == Reason::kOk)) std::abort();
  if (g.status.valid &&
      (std::isnan(g.xy.xMm) || std::isnan(g.xy.yMm) || std::isnan(g.zRz.zMm) ||
       std::isnan(g.zRz.rzDeg) || std::isnan(g.tilt.rxDeg) || std::isnan(g.tilt.ryDeg)))
    std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  E2eChecker checker(kDefaultBaseId);
  GroupAssembler assembler(kDefaultBaseId);
  for (std::size_t at = 0; at + 10 <= size; at += 10) {
    const std::uint8_t flags = data[at];
    syclop::CanFrame f;
    f.id = kDefaultBaseId + (flags & 0x0F);
    if (flags & 0x10) f.id |= syclop::kCanEffFlag;
    if (flags & 0x20) f.id |= syclop::kCanRtrFlag;
    if (flags & 0x40) f.id |= syclop::kCanErrFlag;
    f.len = data[at + 1] % 16;  // up to 15, as a corrupt driver might report
    for (int i = 0; i < 8; ++i) f.data[i] = data[at + 2 + i];
    const std::optional<MessageKind> kind = messageKindOf(f, kDefaultBaseId);
    if ((flags & 0x80) && kind) f.data[0] = e2eCrc(messageSpec(*kind).dataId, f);

    if (const std::optional<GroupResult> g = assembler.feed(f)) checkGroup(*g);
    const E2eResult r = checker.check(f);
    if (!kind) {
      if (r.status != E2eStatus::kNotOurs) std::abort();
      continue;
    }
    if (r.kind != *kind) std::abort();
    if (r.status == E2eStatus::kLost && (r.lost < 1 || r.lost > 14)) std::abort();
    if (!isUsable(r.status)) continue;
    if (f.len != kFrameLength || f.data[0] != e2eCrc(messageSpec(*kind).dataId, f)) std::abort();
    checkSignals(f, *kind);
    switch (*kind) {
      case MessageKind::kStatus: {
        const StatusMsg m = decodeStatus(f);
        if (m.frameSeq > 0xFFFF) std::abort();
        break;
      }
      case MessageKind::kPoseXy:
        (void)decodePoseXy(f);
        break;
      case MessageKind::kPoseZRz:
        (void)decodePoseZRz(f);
        break;
      case MessageKind::kPoseTilt:
        (void)decodePoseTilt(f);
        break;
      case MessageKind::kSigmaPos:
        (void)decodeSigmaPos(f);
        break;
      case MessageKind::kSigmaRot:
        (void)decodeSigmaRot(f);
        break;
      case MessageKind::kQuality: {
        const QualityMsg m = decodeQuality(f);
        if (m.inliers > 0xFFFF || m.droppedFrames > 0xFFFF) std::abort();
        break;
      }
    }
  }
  if (const std::optional<GroupResult> g = assembler.finish()) checkGroup(*g);
  return 0;
}
