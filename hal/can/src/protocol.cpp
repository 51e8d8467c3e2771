// Encoding, decoding and E2E checking of the syclopd CAN messages (layouts in can_protocol.hpp).
#include "syclop/can/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace syclop::can {

namespace {

// The conversions that can say "not available" need a raw value for it, and only they have one.
static_assert(std::ranges::all_of(kDataSignals, [](const SignalSpec& s) {
  const bool canBeInvalid = s.conversion == Conversion::kSigned ||
                            s.conversion == Conversion::kMagnitude ||
                            s.conversion == Conversion::kAngle;
  return s.invalidRaw.has_value() == canBeInvalid;
}));

[[noreturn]] void unknownSignal() {
  std::abort();
}

// Looked up while compiling: a misspelt name reaches unknownSignal(), which is not constexpr, so
// the constants below would not compile.
constexpr const SignalSpec& sig(MessageKind message, std::string_view name) {
  for (const SignalSpec& s : kDataSignals)
    if (s.message == message && name == s.name) return s;
  unknownSignal();
}

constexpr const SignalSpec& kValid = sig(MessageKind::kStatus, "Valid");
constexpr const SignalSpec& kReason = sig(MessageKind::kStatus, "Reason");
constexpr const SignalSpec& kFrameSeq = sig(MessageKind::kStatus, "FrameSeq");
constexpr const SignalSpec& kLatency = sig(MessageKind::kStatus, "Latency");
constexpr const SignalSpec& kSource = sig(MessageKind::kStatus, "Source");
constexpr const SignalSpec& kX = sig(MessageKind::kPoseXy, "X");
constexpr const SignalSpec& kY = sig(MessageKind::kPoseXy, "Y");
constexpr const SignalSpec& kZ = sig(MessageKind::kPoseZRz, "Z");
constexpr const SignalSpec& kRz = sig(MessageKind::kPoseZRz, "Rz");
constexpr const SignalSpec& kRx = sig(MessageKind::kPoseTilt, "Rx");
constexpr const SignalSpec& kRy = sig(MessageKind::kPoseTilt, "Ry");
constexpr const SignalSpec& kSigmaX = sig(MessageKind::kSigmaPos, "SigmaX");
constexpr const SignalSpec& kSigmaY = sig(MessageKind::kSigmaPos, "SigmaY");
constexpr const SignalSpec& kSigmaZ = sig(MessageKind::kSigmaPos, "SigmaZ");
constexpr const SignalSpec& kSigmaRx = sig(MessageKind::kSigmaRot, "SigmaRx");
constexpr const SignalSpec& kSigmaRy = sig(MessageKind::kSigmaRot, "SigmaRy");
constexpr const SignalSpec& kSigmaRz = sig(MessageKind::kSigmaRot, "SigmaRz");
constexpr const SignalSpec& kReprojRms = sig(MessageKind::kQuality, "ReprojRms");
constexpr const SignalSpec& kInliers = sig(MessageKind::kQuality, "Inliers");
constexpr const SignalSpec& kDroppedFrames = sig(MessageKind::kQuality, "DroppedFrames");

// A frame of `kind` with its ID and length set and every data bit 0 (reserved bits stay 0).
CanFrame emptyFrame(MessageKind kind, std::uint32_t baseId) {
  CanFrame f;
  f.id = messageId(kind, baseId);
  f.len = kFrameLength;
  return f;
}

void put(CanFrame& f, const SignalSpec& s, double physical) {
  putRaw(f, s, toRaw(s, physical));
}

double get(const CanFrame& f, const SignalSpec& s) {
  return toPhysical(s, getRaw(f, s));
}

// Header and CRC go in last: the CRC covers everything else.
CanFrame seal(CanFrame f, MessageKind kind, E2eHeader h) {
  putRaw(f, kCounterSignal, h.counter & 0x0F);
  putRaw(f, kFrameTagSignal, h.frameTag & 0x0F);
  putRaw(f, kCrcSignal, e2eCrc(messageSpec(kind).dataId, f));
  return f;
}

std::int32_t clampRound(double scaled, std::int32_t lo, std::int32_t hi) {
  // Clamp before rounding: llround of a value outside long long's range is undefined.
  const double c = std::clamp(scaled, static_cast<double>(lo), static_cast<double>(hi));
  return static_cast<std::int32_t>(std::llround(c));
}

}  // namespace

std::optional<MessageKind> messageKindOf(const CanFrame& frame, std::uint32_t baseId) {
  if ((frame.id & (kCanEffFlag | kCanRtrFlag | kCanErrFlag)) != 0) return std::nullopt;
  if (frame.id < baseId || frame.id - baseId >= kMessageCount) return std::nullopt;
  return static_cast<MessageKind>(frame.id - baseId);
}

const SignalSpec* findSignal(MessageKind message, std::string_view name) {
  for (const SignalSpec& s : kDataSignals)
    if (s.message == message && name == s.name) return &s;
  return nullptr;
}

std::int32_t toRaw(const SignalSpec& s, double v) {
  // The factors are 1, 0.1 and 0.01, whose reciprocals are exact doubles: v * (1 / factor) rounds
  // like the decimal value the reader expects, where v / factor can land just below a half.
  const double inv = 1.0 / s.factor;
  switch (s.conversion) {
    case Conversion::kInteger:
      if (std::isnan(v)) return s.rawMin;
      return clampRound((v - s.offset) * inv, s.rawMin, s.rawMax);
    case Conversion::kModulo: {
      if (!std::isfinite(v)) return 0;
      const double span = std::ldexp(1.0, s.length);
      double m = std::fmod(std::floor((v - s.offset) * inv), span);
      if (m < 0) m += span;
      return static_cast<std::int32_t>(m);
    }
    case Conversion::kSigned:
      if (std::isnan(v)) return *s.invalidRaw;
      return clampRound((v - s.offset) * inv, s.rawMin, s.rawMax);
    case Conversion::kMagnitude: {
      if (std::isnan(v)) return *s.invalidRaw;
      const double scaled = (v - s.offset) * inv;
      if (scaled < -0.5) return *s.invalidRaw;  // a negative spread or duration is a bug upstream
      return clampRound(scaled, 0, s.rawMax);
    }
    case Conversion::kAngle: {
      if (!std::isfinite(v)) return *s.invalidRaw;
      // Wrap in degrees first (exact for fmod), then round; rounding can reach the top of the
      // span, which is the bottom again.
      const std::int32_t steps = s.rawMax - s.rawMin + 1;
      const double span = steps * s.factor;
      double d = std::fmod(v - s.offset - s.rawMin * s.factor, span);
      if (d < 0) d += span;
      std::int32_t r = static_cast<std::int32_t>(std::llround(d * inv));
      if (r >= steps) r -= steps;
      return r + s.rawMin;
    }
  }
  return s.invalidRaw.value_or(0);
}

double toPhysical(const SignalSpec& s, std::int32_t raw) {
  if (raw == s.invalidRaw) return kNotAvailable;  // false when there is none
  return raw * s.factor + s.offset;
}

void putRaw(CanFrame& f, const SignalSpec& s, std::int32_t raw) {
  const auto bits = static_cast<std::uint32_t>(raw);
  for (int i = 0; i < s.length; ++i) {
    const int pos = s.startBit + i;  // Intel order: signal bit i sits at start + i
    const auto mask = static_cast<std::uint8_t>(1u << (pos % 8));
    if ((bits >> i) & 1u)
      f.data[pos / 8] |= mask;
    else
      f.data[pos / 8] &= static_cast<std::uint8_t>(~mask);
  }
}

std::int32_t getRaw(const CanFrame& f, const SignalSpec& s) {
  std::uint32_t bits = 0;
  for (int i = 0; i < s.length; ++i) {
    const int pos = s.startBit + i;
    bits |= static_cast<std::uint32_t>((f.data[pos / 8] >> (pos % 8)) & 1u) << i;
  }
  if (s.isSigned && s.length < 32 && (bits >> (s.length - 1)) & 1u) bits |= ~0u << s.length;
  return static_cast<std::int32_t>(bits);
}

const char* reasonName(Reason reason) {
  for (const ReasonName& r : kReasonNames)
    if (r.reason == reason) return r.name;
  return nullptr;
}

std::uint8_t crc8J1850(std::span<const std::uint8_t> bytes) {
  std::uint8_t crc = kCrcInit;
  for (std::uint8_t b : bytes) {
    crc ^= b;
    for (int i = 0; i < 8; ++i)
      crc = (crc & 0x80) ? static_cast<std::uint8_t>((crc << 1) ^ kCrcPolynomial)
                         : static_cast<std::uint8_t>(crc << 1);
  }
  return crc ^ kCrcXorOut;
}

std::uint8_t e2eCrc(std::uint16_t dataId, const CanFrame& frame) {
  std::array<std::uint8_t, 2 + kFrameLength - 1> bytes{};
  bytes[0] = static_cast<std::uint8_t>(dataId & 0xFF);
  bytes[1] = static_cast<std::uint8_t>(dataId >> 8);
  std::copy(frame.data + 1, frame.data + kFrameLength, bytes.begin() + 2);
  return crc8J1850(bytes);
}

// ---- Encoding ----------------------------------------------------------------------------------

CanFrame encode(const StatusMsg& m, E2eHeader h, std::uint32_t baseId) {
  constexpr MessageKind k = MessageKind::kStatus;
  CanFrame f = emptyFrame(k, baseId);
  put(f, kValid, m.valid ? 1 : 0);
  put(f, kReason, static_cast<double>(m.reason));
  put(f, kFrameSeq, m.frameSeq);
  put(f, kLatency, m.latencyMs);
  put(f, kSource, static_cast<double>(m.source));
  return seal(f, k, h);
}

CanFrame encode(const PoseXyMsg& m, E2eHeader h, std::uint32_t baseId) {
  constexpr MessageKind k = MessageKind::kPoseXy;
  CanFrame f = emptyFrame(k, baseId);
  put(f, kX, m.xMm);
  put(f, kY, m.yMm);
  return seal(f, k, h);
}

CanFrame encode(const PoseZRzMsg& m, E2eHeader h, std::uint32_t baseId) {
  constexpr MessageKind k = MessageKind::kPoseZRz;
  CanFrame f = emptyFrame(k, baseId);
  put(f, kZ, m.zMm);
  put(f, kRz, m.rzDeg);
  return seal(f, k, h);
}

CanFrame encode(const PoseTiltMsg& m, E2eHeader h, std::uint32_t baseId) {
  constexpr MessageKind k = MessageKind::kPoseTilt;
  CanFrame f = emptyFrame(k, baseId);
  put(f, kRx, m.rxDeg);
  put(f, kRy, m.ryDeg);
  return seal(f, k, h);
}

CanFrame encode(const SigmaPosMsg& m, E2eHeader h, std::uint32_t baseId) {
  constexpr MessageKind k = MessageKind::kSigmaPos;
  CanFrame f = emptyFrame(k, baseId);
  put(f, kSigmaX, m.xMm);
  put(f, kSigmaY, m.yMm);
  put(f, kSigmaZ, m.zMm);
  return seal(f, k, h);
}

CanFrame encode(const SigmaRotMsg& m, E2eHeader h, std::uint32_t baseId) {
  constexpr MessageKind k = MessageKind::kSigmaRot;
  CanFrame f = emptyFrame(k, baseId);
  put(f, kSigmaRx, m.rxDeg);
  put(f, kSigmaRy, m.ryDeg);
  put(f, kSigmaRz, m.rzDeg);
  return seal(f, k, h);
}

CanFrame encode(const QualityMsg& m, E2eHeader h, std::uint32_t baseId) {
  constexpr MessageKind k = MessageKind::kQuality;
  CanFrame f = emptyFrame(k, baseId);
  put(f, kReprojRms, m.reprojRmsPx);
  put(f, kInliers, m.inliers);
  put(f, kDroppedFrames, m.droppedFrames);
  return seal(f, k, h);
}

E2eHeader GroupEncoder::next(MessageKind kind, std::uint32_t frameSeq) {
  std::uint8_t& c = counters_[static_cast<std::size_t>(kind)];
  const E2eHeader h{c, static_cast<std::uint8_t>(frameSeq & 0x0F)};
  c = static_cast<std::uint8_t>((c + 1) & 0x0F);
  return h;
}

std::array<CanFrame, kMessageCount> GroupEncoder::encode(const PoseGroup& group) {
  // On the wire Valid is 1 exactly when Reason is Ok, so a receiver may test either.
  StatusMsg status = group.status;
  status.valid = status.valid && status.reason == Reason::kOk;
  if (!status.valid && status.reason == Reason::kOk) status.reason = Reason::kInternalError;
  if (!status.valid) status.source = Source::kGlobal;
  const bool valid = status.valid;
  const std::uint32_t seq = status.frameSeq;
  // Default-constructed messages are all "not available".
  const PoseXyMsg xy = valid ? group.xy : PoseXyMsg{};
  const PoseZRzMsg zRz = valid ? group.zRz : PoseZRzMsg{};
  const PoseTiltMsg tilt = valid ? group.tilt : PoseTiltMsg{};
  const SigmaPosMsg sigmaPos = valid ? group.sigmaPos : SigmaPosMsg{};
  const SigmaRotMsg sigmaRot = valid ? group.sigmaRot : SigmaRotMsg{};
  return {
      can::encode(status, next(MessageKind::kStatus, seq), baseId_),
      can::encode(xy, next(MessageKind::kPoseXy, seq), baseId_),
      can::encode(zRz, next(MessageKind::kPoseZRz, seq), baseId_),
      can::encode(tilt, next(MessageKind::kPoseTilt, seq), baseId_),
      can::encode(sigmaPos, next(MessageKind::kSigmaPos, seq), baseId_),
      can::encode(sigmaRot, next(MessageKind::kSigmaRot, seq), baseId_),
      can::encode(group.quality, next(MessageKind::kQuality, seq), baseId_),
  };
}

// ---- Decoding ----------------------------------------------------------------------------------

E2eHeader decodeHeader(const CanFrame& f) {
  return {static_cast<std::uint8_t>(getRaw(f, kCounterSignal)),
          static_cast<std::uint8_t>(getRaw(f, kFrameTagSignal))};
}

StatusMsg decodeStatus(const CanFrame& f) {
  StatusMsg m;
  m.valid = getRaw(f, kValid) != 0;
  m.reason = static_cast<Reason>(getRaw(f, kReason));
  m.frameSeq = static_cast<std::uint32_t>(getRaw(f, kFrameSeq));
  m.latencyMs = get(f, kLatency);
  m.source = static_cast<Source>(getRaw(f, kSource));
  return m;
}

PoseXyMsg decodePoseXy(const CanFrame& f) {
  return {get(f, kX), get(f, kY)};
}

PoseZRzMsg decodePoseZRz(const CanFrame& f) {
  return {get(f, kZ), get(f, kRz)};
}

PoseTiltMsg decodePoseTilt(const CanFrame& f) {
  return {get(f, kRx), get(f, kRy)};
}

SigmaPosMsg decodeSigmaPos(const CanFrame& f) {
  return {get(f, kSigmaX), get(f, kSigmaY), get(f, kSigmaZ)};
}

SigmaRotMsg decodeSigmaRot(const CanFrame& f) {
  return {get(f, kSigmaRx), get(f, kSigmaRy), get(f, kSigmaRz)};
}

QualityMsg decodeQuality(const CanFrame& f) {
  QualityMsg m;
  m.reprojRmsPx = get(f, kReprojRms);
  m.inliers = static_cast<std::uint32_t>(getRaw(f, kInliers));
  m.droppedFrames = static_cast<std::uint32_t>(getRaw(f, kDroppedFrames));
  return m;
}

void decodeInto(MessageKind kind, const CanFrame& f, PoseGroup& g) {
  switch (kind) {
    case MessageKind::kStatus:
      g.status = decodeStatus(f);
      break;
    case MessageKind::kPoseXy:
      g.xy = decodePoseXy(f);
      break;
    case MessageKind::kPoseZRz:
      g.zRz = decodePoseZRz(f);
      break;
    case MessageKind::kPoseTilt:
      g.tilt = decodePoseTilt(f);
      break;
    case MessageKind::kSigmaPos:
      g.sigmaPos = decodeSigmaPos(f);
      break;
    case MessageKind::kSigmaRot:
      g.sigmaRot = decodeSigmaRot(f);
      break;
    case MessageKind::kQuality:
      g.quality = decodeQuality(f);
      break;
  }
}

E2eResult E2eChecker::check(const CanFrame& frame) {
  E2eResult r;
  const std::optional<MessageKind> kind = messageKindOf(frame, baseId_);
  if (!kind) return r;  // kNotOurs
  r.kind = *kind;
  if (frame.len != kFrameLength) {
    r.status = E2eStatus::kWrongLength;
    return r;
  }
  r.header = decodeHeader(frame);
  if (frame.data[0] != e2eCrc(messageSpec(*kind).dataId, frame)) {
    r.status = E2eStatus::kWrongCrc;
    return r;
  }
  std::uint8_t& last = last_[static_cast<std::size_t>(*kind)];
  const std::uint8_t counter = r.header.counter;
  if (last == kNone) {
    r.status = E2eStatus::kInitial;
  } else {
    const auto delta = static_cast<std::uint8_t>((counter - last) & 0x0F);
    if (delta == 0) {
      r.status = E2eStatus::kRepeated;  // reference unchanged: the next good frame is +1 from it
      return r;
    }
    r.status = delta == 1 ? E2eStatus::kOk : E2eStatus::kLost;
    r.lost = static_cast<std::uint8_t>(delta - 1);
  }
  last = counter;
  return r;
}

}  // namespace syclop::can
