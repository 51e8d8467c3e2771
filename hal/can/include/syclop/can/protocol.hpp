// The syclopd → drive controller CAN protocol: IDs, bit layouts, E2E parameters, codecs.
//
// This header is the code side of board/can/syclop.dbc; tests/hal/can parses the DBC and checks
// every constant here against it (IDs, names, start bits, lengths, signs, factors, ranges, data
// IDs, reason codes). board/can/README.md explains the design. No heap, no exceptions, no I/O:
// the encoder runs inside the firmware loop.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string_view>

#include "syclop/can/frame.hpp"

namespace syclop::can {

// ---- Bus ---------------------------------------------------------------------------------------

inline constexpr std::uint32_t kDefaultBitrate = 500000;  // bit/s
// 0x680..0x686: outside CANopen's predefined connection set (a base of 0x180 would put the
// messages on the TPDO1 IDs of nodes 1..6) and below the drives' process data in priority, so a
// burst of seven frames never delays a drive's PDO. Configurable; see isValidBaseId().
inline constexpr std::uint32_t kDefaultBaseId = 0x680;
// Every message is 8 bytes; a frame with any other DLC is an error.
inline constexpr std::uint8_t kFrameLength = 8;
inline constexpr std::uint32_t kNominalCycleMs = 40;  // one group per camera frame (25 Hz)

// ---- Messages ----------------------------------------------------------------------------------

// In CAN ID order, which is the order syclopd sends a group in: Status opens the group.
enum class MessageKind : std::uint8_t {
  kStatus,    // validity, reason, frame sequence, latency
  kPoseXy,    // x, y
  kPoseZRz,   // z, rz (heading)
  kPoseTilt,  // rx, ry
  kSigmaPos,  // 1-sigma of x, y, z
  kSigmaRot,  // 1-sigma of rx, ry, rz
  kQuality,   // reprojection RMS, inliers, dropped frames
};
inline constexpr std::size_t kMessageCount = 7;

struct MessageSpec {
  MessageKind kind;
  const char* name;        // the DBC message name
  std::uint32_t idOffset;  // CAN ID = base ID + idOffset
  std::uint16_t dataId;    // E2E data ID: enters the CRC, never sent (README "E2E")
};

inline constexpr std::array<MessageSpec, kMessageCount> kMessages{{
    {MessageKind::kStatus, "SYCLOP_Status", 0, 0x5C10},
    {MessageKind::kPoseXy, "SYCLOP_PoseXY", 1, 0x5C11},
    {MessageKind::kPoseZRz, "SYCLOP_PoseZRz", 2, 0x5C12},
    {MessageKind::kPoseTilt, "SYCLOP_PoseTilt", 3, 0x5C13},
    {MessageKind::kSigmaPos, "SYCLOP_SigmaPos", 4, 0x5C14},
    {MessageKind::kSigmaRot, "SYCLOP_SigmaRot", 5, 0x5C15},
    {MessageKind::kQuality, "SYCLOP_Quality", 6, 0x5C16},
}};

constexpr const MessageSpec& messageSpec(MessageKind kind) {
  return kMessages[static_cast<std::size_t>(kind)];
}

// A base ID is usable when all seven IDs are 11-bit standard IDs.
constexpr bool isValidBaseId(std::uint32_t baseId) {
  return baseId + (kMessageCount - 1) <= kCanSffMask;
}

constexpr std::uint32_t messageId(MessageKind kind, std::uint32_t baseId = kDefaultBaseId) {
  return baseId + messageSpec(kind).idOffset;
}

// The message a frame carries, or nothing when the frame is not ours (other ID, extended, RTR or
// error frame).
std::optional<MessageKind> messageKindOf(const CanFrame& frame, std::uint32_t baseId);

// ---- Signals -----------------------------------------------------------------------------------

// How a physical value becomes a raw value (physical = raw * factor + offset).
enum class Conversion : std::uint8_t {
  kInteger,    // a count: saturates at rawMin / rawMax
  kModulo,     // a sequence number: the low `length` bits
  kSigned,     // NaN -> invalidRaw; saturates at rawMin / rawMax
  kMagnitude,  // >= 0: NaN or a value rounding below 0 -> invalidRaw; saturates at rawMax
  kAngle,  // degrees, wrapped into [rawMin, rawMax] * factor (a 360° span); NaN, inf -> invalid
};

struct SignalSpec {
  MessageKind message;
  const char* name;       // the DBC signal name
  std::uint8_t startBit;  // Intel (little-endian, "@1") numbering: bit 0 = LSB of data[0]
  std::uint8_t length;    // bits
  bool isSigned;          // two's complement
  double factor;          // physical = raw * factor + offset
  std::int32_t rawMin;    // range of meaningful raw values: the DBC's [min|max] / factor
  std::int32_t rawMax;
  std::optional<std::int32_t> invalidRaw;  // "not available" (DBC VAL_ "Invalid"), if any
  Conversion conversion;
  const char* unit;   // the DBC unit string
  double offset = 0;  // 0 for every signal; kept so the DBC check covers it
};

inline constexpr std::optional<std::int32_t> kNoInvalid = std::nullopt;

// Bytes 0 and 1 of every message: the E2E header. These signals exist in every DBC message under
// the same names; `message` means nothing for them. FrameTag is the low 4 bits of the frame
// sequence, so the receiver can tell which messages belong to one camera frame without waiting
// for Status.
// clang-format off
inline constexpr SignalSpec kCrcSignal{
    MessageKind::kStatus, "CRC",      0, 8, false, 1, 0, 255, kNoInvalid, Conversion::kInteger, ""};
inline constexpr SignalSpec kCounterSignal{
    MessageKind::kStatus, "Counter",  8, 4, false, 1, 0, 15,  kNoInvalid, Conversion::kModulo,  ""};
inline constexpr SignalSpec kFrameTagSignal{
    MessageKind::kStatus, "FrameTag", 12, 4, false, 1, 0, 15, kNoInvalid, Conversion::kModulo,  ""};
// clang-format on
inline constexpr std::array<SignalSpec, 3> kE2eSignals{kCrcSignal, kCounterSignal, kFrameTagSignal};

// Every data signal, grouped by message in ID order. Bits not covered by a signal are reserved:
// sent as 0, covered by the CRC, ignored on reception.
inline constexpr std::array<SignalSpec, 20> kDataSignals = [] {
  using enum MessageKind;
  using enum Conversion;
  constexpr auto kNone = kNoInvalid;
  // clang-format off
  return std::array<SignalSpec, 20>{{
  // message    name           start bits signed factor rawMin    rawMax   invalid   conversion  unit
    {kStatus,   "Valid",         16,  1,  false, 1,     0,        1,       kNone,    kInteger,   ""},
    {kStatus,   "Reason",        17,  7,  false, 1,     0,        127,     kNone,    kInteger,   ""},
    {kStatus,   "FrameSeq",      24,  16, false, 1,     0,        65535,   kNone,    kModulo,    ""},
    {kStatus,   "Latency",       40,  16, false, 0.1,   0,        65534,   65535,    kMagnitude, "ms"},
    {kStatus,   "Source",        56,  2,  false, 1,     0,        3,       kNone,    kInteger,   ""},
    {kPoseXy,   "X",             16,  24, true,  0.1,   -8388607, 8388607, -8388608, kSigned,    "mm"},
    {kPoseXy,   "Y",             40,  24, true,  0.1,   -8388607, 8388607, -8388608, kSigned,    "mm"},
    {kPoseZRz,  "Z",             16,  24, true,  0.1,   -8388607, 8388607, -8388608, kSigned,    "mm"},
    {kPoseZRz,  "Rz",            40,  16, false, 0.01,  0,        35999,   65535,    kAngle,     "deg"},
    {kPoseTilt, "Rx",            16,  16, true,  0.01,  -18000,   17999,   -32768,   kAngle,     "deg"},
    {kPoseTilt, "Ry",            32,  16, true,  0.01,  -18000,   17999,   -32768,   kAngle,     "deg"},
    {kSigmaPos, "SigmaX",        16,  16, false, 0.1,   0,        65534,   65535,    kMagnitude, "mm"},
    {kSigmaPos, "SigmaY",        32,  16, false, 0.1,   0,        65534,   65535,    kMagnitude, "mm"},
    {kSigmaPos, "SigmaZ",        48,  16, false, 0.1,   0,        65534,   65535,    kMagnitude, "mm"},
    {kSigmaRot, "SigmaRx",       16,  16, false, 0.01,  0,        65534,   65535,    kMagnitude, "deg"},
    {kSigmaRot, "SigmaRy",       32,  16, false, 0.01,  0,        65534,   65535,    kMagnitude, "deg"},
    {kSigmaRot, "SigmaRz",       48,  16, false, 0.01,  0,        65534,   65535,    kMagnitude, "deg"},
    {kQuality,  "ReprojRms",     16,  16, false, 0.01,  0,        65534,   65535,    kMagnitude, "px"},
    {kQuality,  "Inliers",       32,  16, false, 1,     0,        65535,   kNone,    kInteger,   ""},
    {kQuality,  "DroppedFrames", 48,  16, false, 1,     0,        65535,   kNone,    kInteger,   ""},
  }};
  // clang-format on
}();

// The data signal of `message` called `name`; nullptr when there is none.
const SignalSpec* findSignal(MessageKind message, std::string_view name);

// Physical value -> raw value as `spec.conversion` says (saturating, NaN -> invalidRaw).
std::int32_t toRaw(const SignalSpec& spec, double physical);
// Raw value -> physical value; invalidRaw -> NaN.
double toPhysical(const SignalSpec& spec, std::int32_t raw);
// Writes / reads the signal's bits; putRaw keeps the other bits, getRaw sign-extends.
void putRaw(CanFrame& frame, const SignalSpec& spec, std::int32_t raw);
std::int32_t getRaw(const CanFrame& frame, const SignalSpec& spec);

// ---- Reason codes ------------------------------------------------------------------------------

// Why a pose is not valid (Status.Reason). Ordered by where in the pipeline it arises. A receiver
// treats any value it does not know as "invalid, unknown reason".
enum class Reason : std::uint8_t {
  kOk = 0,              // pose valid
  kStarting = 1,        // no pose computed yet since start-up
  kNoFrame = 2,         // no camera frame by the cycle deadline
  kTriggerTimeout = 3,  // trigger sent, no frame followed in time
  kCameraLost = 4,      // camera gone or stream stopped; driver resetting
  kCorruptFrame = 5,    // frame failed its integrity checks (size, truncation)
  kTooFewPoints = 6,    // too few landmarks extracted to localize
  kNoMatch = 7,         // no image-base entry close enough (Hausdorff threshold)
  kAmbiguous = 8,       // two candidate poses too close in score
  kDiverged = 9,        // the pose refinement did not converge
  kHighRms = 10,        // converged, reprojection RMS above the limit
  kOutOfRange = 11,     // pose outside the map or the encodable range
  kOverrun = 12,        // result older than the latency limit when it was ready
  kBusRecovered = 13,   // first group after the CAN controller left bus-off
  kStopping = 14,       // syclopd shutting down: last group
  kInternalError = 15,  // anything else; see the syclopd log
};

struct ReasonName {
  Reason reason;
  const char* name;  // the DBC VAL_ name
};
inline constexpr std::array<ReasonName, 16> kReasonNames{{
    {Reason::kOk, "Ok"},
    {Reason::kStarting, "Starting"},
    {Reason::kNoFrame, "NoFrame"},
    {Reason::kTriggerTimeout, "TriggerTimeout"},
    {Reason::kCameraLost, "CameraLost"},
    {Reason::kCorruptFrame, "CorruptFrame"},
    {Reason::kTooFewPoints, "TooFewPoints"},
    {Reason::kNoMatch, "NoMatch"},
    {Reason::kAmbiguous, "Ambiguous"},
    {Reason::kDiverged, "Diverged"},
    {Reason::kHighRms, "HighRms"},
    {Reason::kOutOfRange, "OutOfRange"},
    {Reason::kOverrun, "Overrun"},
    {Reason::kBusRecovered, "BusRecovered"},
    {Reason::kStopping, "Stopping"},
    {Reason::kInternalError, "InternalError"},
}};

// The DBC name of a reason, or nullptr for a value this firmware does not define.
const char* reasonName(Reason reason);

// ---- Message contents (physical units) ---------------------------------------------------------

// "Not available": what a double field holds when the wire carries the signal's invalid value.
// Fields default to it, so a field the firmware forgets to fill goes out as invalid, never as 0.
inline constexpr double kNotAvailable = std::numeric_limits<double>::quiet_NaN();

// How a valid pose was found (Status.Source): by the global search with no track to follow, by
// tracking from the last pose, or by the global search although a track was being followed (the
// track was lost: the robot moved farther than tracking follows, e.g. picked up and put down
// elsewhere). A receiver fusing odometry resets on Relocalized. Global when not valid.
enum class Source : std::uint8_t {
  kGlobal = 0,
  kTracked = 1,
  kRelocalized = 2,
};
inline constexpr std::array<const char*, 3> kSourceNames{"Global", "Tracked", "Relocalized"};

struct StatusMsg {
  bool valid = false;                 // the pose of this group may be used
  Reason reason = Reason::kStarting;  // kOk when valid
  std::uint32_t frameSeq = 0;        // camera frame counter; the low 16 bits are sent (FrameTag: 4)
  double latencyMs = kNotAvailable;  // capture of the frame -> group handed to the CAN driver
  Source source = Source::kGlobal;   // how the pose was found; kGlobal when not valid
};

// Pose of the cone frame in the world, X_W = R(rx,ry,rz) X_C + (x,y,z) (SPEC §1): mm and degrees.
struct PoseXyMsg {
  double xMm = kNotAvailable;
  double yMm = kNotAvailable;
};
struct PoseZRzMsg {
  double zMm = kNotAvailable;
  double rzDeg = kNotAvailable;  // sent wrapped into [0, 360)
};
struct PoseTiltMsg {
  double rxDeg = kNotAvailable;  // sent wrapped into [-180, 180)
  double ryDeg = kNotAvailable;  // sent wrapped into [-180, 180)
};
// 1-sigma uncertainties of the pose parameters above (same units).
struct SigmaPosMsg {
  double xMm = kNotAvailable;
  double yMm = kNotAvailable;
  double zMm = kNotAvailable;
};
struct SigmaRotMsg {
  double rxDeg = kNotAvailable;
  double ryDeg = kNotAvailable;
  double rzDeg = kNotAvailable;
};
struct QualityMsg {
  double reprojRmsPx = kNotAvailable;  // RMS reprojection error of the inliers, pixels
  std::uint32_t inliers = 0;           // correspondences kept by the solver (saturates)
  std::uint32_t droppedFrames = 0;     // frames captured but never sent, since start (saturates)
};

// Everything syclopd sends for one camera frame (or one cycle without a frame).
struct PoseGroup {
  StatusMsg status;
  PoseXyMsg xy;
  PoseZRzMsg zRz;
  PoseTiltMsg tilt;
  SigmaPosMsg sigmaPos;
  SigmaRotMsg sigmaRot;
  QualityMsg quality;
};

// ---- E2E protection ----------------------------------------------------------------------------

// CRC-8 SAE J1850 (check value 0x4B over "123456789").
inline constexpr std::uint8_t kCrcPolynomial = 0x1D;
inline constexpr std::uint8_t kCrcInit = 0xFF;
inline constexpr std::uint8_t kCrcXorOut = 0xFF;
std::uint8_t crc8J1850(std::span<const std::uint8_t> bytes);

// The E2E CRC of a message: CRC-8 over the data ID (low byte, then high byte) followed by
// data[1..7] (everything but the CRC byte itself).
std::uint8_t e2eCrc(std::uint16_t dataId, const CanFrame& frame);

struct E2eHeader {
  std::uint8_t counter = 0;   // alive counter, 0..15, +1 mod 16 per message ID per frame sent
  std::uint8_t frameTag = 0;  // frameSeq mod 16
};

// ---- Encoding (sender) -------------------------------------------------------------------------

// One message -> one 8-byte frame with the header and its CRC filled in.
CanFrame encode(const StatusMsg& m, E2eHeader h, std::uint32_t baseId);
CanFrame encode(const PoseXyMsg& m, E2eHeader h, std::uint32_t baseId);
CanFrame encode(const PoseZRzMsg& m, E2eHeader h, std::uint32_t baseId);
CanFrame encode(const PoseTiltMsg& m, E2eHeader h, std::uint32_t baseId);
CanFrame encode(const SigmaPosMsg& m, E2eHeader h, std::uint32_t baseId);
CanFrame encode(const SigmaRotMsg& m, E2eHeader h, std::uint32_t baseId);
CanFrame encode(const QualityMsg& m, E2eHeader h, std::uint32_t baseId);

// The firmware's side: keeps one alive counter per message and turns a PoseGroup into the seven
// frames of a group, in send order. Two rules hold on the wire whatever the group holds:
// - Valid is 1 exactly when Reason is Ok (valid with another reason goes out invalid; invalid
//   with reason Ok goes out as kInternalError);
// - when Valid is 0 every pose and sigma signal is sent as invalid, so a receiver that reads only
//   PoseXY can never take an invalid pose for a real one.
class GroupEncoder {
 public:
  explicit GroupEncoder(std::uint32_t baseId = kDefaultBaseId) : baseId_(baseId) {}

  std::array<CanFrame, kMessageCount> encode(const PoseGroup& group);
  std::uint32_t baseId() const { return baseId_; }

 private:
  E2eHeader next(MessageKind kind, std::uint32_t frameSeq);

  std::uint32_t baseId_;
  std::array<std::uint8_t, kMessageCount> counters_{};
};

// ---- Decoding (receiver) -----------------------------------------------------------------------

// Contents of a frame whose kind is known. No checks here: run E2eChecker::check first.
StatusMsg decodeStatus(const CanFrame& frame);
PoseXyMsg decodePoseXy(const CanFrame& frame);
PoseZRzMsg decodePoseZRz(const CanFrame& frame);
PoseTiltMsg decodePoseTilt(const CanFrame& frame);
SigmaPosMsg decodeSigmaPos(const CanFrame& frame);
SigmaRotMsg decodeSigmaRot(const CanFrame& frame);
QualityMsg decodeQuality(const CanFrame& frame);
E2eHeader decodeHeader(const CanFrame& frame);
// The message of `kind` in `frame` into its field of `group` (the other fields are untouched).
void decodeInto(MessageKind kind, const CanFrame& frame, PoseGroup& group);

enum class E2eStatus : std::uint8_t {
  kOk,           // CRC right, counter = previous + 1
  kInitial,      // CRC right, first frame of this message since start or reset()
  kLost,         // CRC right, counter jumped: E2eResult::lost frames were missed before this one
  kRepeated,     // CRC right, same counter as before: a stale or duplicated frame
  kWrongCrc,     // corrupt, or sent under another message's ID or data ID
  kWrongLength,  // DLC is not 8
  kNotOurs,      // not one of the seven IDs (or extended / RTR / error frame)
};

// Whether the frame's contents may be used: its bits are intact and new. Staleness of the stream
// as a whole is the receiver's timeout (README "Receiving").
constexpr bool isUsable(E2eStatus s) {
  return s == E2eStatus::kOk || s == E2eStatus::kInitial || s == E2eStatus::kLost;
}

struct E2eResult {
  E2eStatus status = E2eStatus::kNotOurs;
  MessageKind kind = MessageKind::kStatus;  // valid unless status is kNotOurs
  std::uint8_t lost = 0;                    // frames missed, for kLost (1..14)
  E2eHeader header;
};

// The receiver's side: checks length and CRC and follows each message's alive counter. Only a
// frame with a right CRC moves the counter reference, so a corrupt frame cannot resynchronise it.
class E2eChecker {
 public:
  explicit E2eChecker(std::uint32_t baseId = kDefaultBaseId) : baseId_(baseId) { reset(); }

  E2eResult check(const CanFrame& frame);
  void reset() { last_.fill(kNone); }  // e.g. after the receiver's own bus-off
  std::uint32_t baseId() const { return baseId_; }

 private:
  static constexpr std::uint8_t kNone = 0xFF;

  std::uint32_t baseId_;
  std::array<std::uint8_t, kMessageCount> last_{};
};

}  // namespace syclop::can
