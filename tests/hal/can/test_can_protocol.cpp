// The protocol's own rules: CRC-8, E2E checking, saturation and invalid values, group encoding.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "can_test_support.hpp"
#include "syclop/can/protocol.hpp"

namespace syclop::test {
namespace {

using namespace syclop::can;

std::vector<std::uint8_t> bytes(std::initializer_list<int> v) {
  std::vector<std::uint8_t> out;
  for (int b : v) out.push_back(static_cast<std::uint8_t>(b));
  return out;
}

PoseGroup validGroup(std::uint32_t seq) {
  PoseGroup g;
  g.status = {true, Reason::kOk, seq, 31.4};
  g.xy = {1430.26, 1052.05};
  g.zRz = {512.35, 33.0};
  g.tilt = {0.5, -0.3};
  g.sigmaPos = {2.5, 3.1, 0.8};
  g.sigmaRot = {0.05, 0.06, 0.12};
  g.quality = {0.42, 12, 3};
  return g;
}

// The standard check value and further published SAE J1850 CRC-8 vectors; the production CRC
// and the test's bit-serial one agree on random data.
TEST(Crc8J1850, MatchesKnownValuesAndTheReferenceImplementation) {
  const char* check = "123456789";
  const auto* p = reinterpret_cast<const std::uint8_t*>(check);
  EXPECT_EQ(crc8J1850({p, 9}), 0x4B);
  EXPECT_EQ(referenceCrc8({p, 9}), 0x4B);
  EXPECT_EQ(crc8J1850(bytes({0x00, 0x00, 0x00, 0x00})), 0x59);
  EXPECT_EQ(crc8J1850(bytes({0xF2, 0x01, 0x83})), 0x37);
  EXPECT_EQ(crc8J1850(bytes({0x0F, 0xAA, 0x00, 0x55})), 0x79);
  EXPECT_EQ(crc8J1850(bytes({0x00, 0xFF, 0x55, 0x11})), 0xB8);
  EXPECT_EQ(crc8J1850(bytes({0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF})), 0xCB);
  EXPECT_EQ(crc8J1850(bytes({0x92, 0x6B, 0x55})), 0x8C);
  EXPECT_EQ(crc8J1850(bytes({0xFF, 0xFF, 0xFF, 0xFF})), 0x74);
  EXPECT_EQ(crc8J1850({}), 0x00);  // init 0xFF, nothing shifted, xor 0xFF

  std::mt19937 rng(5);
  for (int i = 0; i < 2000; ++i) {
    std::vector<std::uint8_t> d(rng() % 12);
    for (auto& b : d) b = static_cast<std::uint8_t>(rng());
    ASSERT_EQ(crc8J1850(d), referenceCrc8(d));
  }
}

// The E2E CRC covers the data ID (low byte first) and bytes 1..7, and nothing else.
TEST(E2eCrc, CoversDataIdAndPayload) {
  CanFrame f;
  f.id = 0x681;
  f.len = 8;
  for (int i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(0x10 * i + 1);
  const std::uint8_t crc = e2eCrc(0x5C11, f);
  EXPECT_EQ(crc, crc8J1850(bytes({0x11, 0x5C, 0x11, 0x21, 0x31, 0x41, 0x51, 0x61, 0x71})));
  EXPECT_NE(e2eCrc(0x5C12, f), crc);
  CanFrame g = f;
  g.data[0] ^= 0xFF;  // the CRC byte itself is not an input
  EXPECT_EQ(e2eCrc(0x5C11, g), crc);
  g.id = 0x682;  // neither is the CAN ID: the data ID stands for it
  EXPECT_EQ(e2eCrc(0x5C11, g), crc);
  // A CRC detects every single-bit error.
  for (int bit = 8; bit < 64; ++bit) {
    CanFrame h = f;
    h.data[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    EXPECT_NE(e2eCrc(0x5C11, h), crc) << "bit " << bit;
  }
}

// Counter sequence as a receiver sees it: first frame, in order, repeated, lost, wrap-around.
TEST(E2eChecker, FollowsTheAliveCounter) {
  E2eChecker checker;
  const PoseXyMsg xy{1.0, 2.0};
  auto frame = [&](int counter) {
    return encode(xy, {static_cast<std::uint8_t>(counter), 0}, kDefaultBaseId);
  };
  EXPECT_EQ(checker.check(frame(14)).status, E2eStatus::kInitial);
  EXPECT_EQ(checker.check(frame(15)).status, E2eStatus::kOk);
  EXPECT_EQ(checker.check(frame(0)).status, E2eStatus::kOk) << "15 -> 0 is the next value";
  EXPECT_EQ(checker.check(frame(0)).status, E2eStatus::kRepeated);
  EXPECT_EQ(checker.check(frame(1)).status, E2eStatus::kOk) << "a repeat keeps the reference";
  const E2eResult jump = checker.check(frame(5));
  EXPECT_EQ(jump.status, E2eStatus::kLost);
  EXPECT_EQ(jump.lost, 3);
  EXPECT_TRUE(isUsable(jump.status));
  const E2eResult wrapJump = checker.check(frame(2));  // 5 -> 2: 12 missed
  EXPECT_EQ(wrapJump.status, E2eStatus::kLost);
  EXPECT_EQ(wrapJump.lost, 12);
  EXPECT_FALSE(isUsable(E2eStatus::kRepeated));

  // Counters are per message: a Status frame does not move PoseXY's reference.
  EXPECT_EQ(checker.check(encode(StatusMsg{}, {9, 0}, kDefaultBaseId)).status, E2eStatus::kInitial);
  EXPECT_EQ(checker.check(frame(3)).status, E2eStatus::kOk);
  checker.reset();
  EXPECT_EQ(checker.check(frame(4)).status, E2eStatus::kInitial);
}

// Corruption anywhere in the 8 bytes, a wrong length, a frame under another message's ID and
// frames that are not ours are all caught; a corrupt frame does not move the counter.
TEST(E2eChecker, DetectsCorruptionAndForeignFrames) {
  E2eChecker checker;
  const PoseGroup g = validGroup(7);
  const CanFrame good = encode(g.xy, {1, 7}, kDefaultBaseId);
  ASSERT_EQ(checker.check(good).status, E2eStatus::kInitial);

  for (int byte = 0; byte < 8; ++byte) {
    CanFrame bad = encode(g.xy, {2, 7}, kDefaultBaseId);
    bad.data[byte] ^= 0x04;
    EXPECT_EQ(checker.check(bad).status, E2eStatus::kWrongCrc) << "byte " << byte;
  }
  EXPECT_EQ(checker.check(encode(g.xy, {2, 7}, kDefaultBaseId)).status, E2eStatus::kOk)
      << "the corrupt frames must not have advanced the reference";

  CanFrame shortFrame = encode(g.xy, {3, 7}, kDefaultBaseId);
  shortFrame.len = 7;
  EXPECT_EQ(checker.check(shortFrame).status, E2eStatus::kWrongLength);

  // PoseXY bytes sent under PoseZRz's ID: the data ID differs, so the CRC does not match.
  CanFrame masquerade = encode(g.xy, {0, 7}, kDefaultBaseId);
  masquerade.id = messageId(MessageKind::kPoseZRz);
  EXPECT_EQ(checker.check(masquerade).status, E2eStatus::kWrongCrc);

  CanFrame other = good;
  other.id = kDefaultBaseId + 7;
  EXPECT_EQ(checker.check(other).status, E2eStatus::kNotOurs);
  other.id = kDefaultBaseId - 1;
  EXPECT_EQ(checker.check(other).status, E2eStatus::kNotOurs);
  other.id = good.id | kCanEffFlag;
  EXPECT_EQ(checker.check(other).status, E2eStatus::kNotOurs);
  other.id = good.id | kCanRtrFlag;
  EXPECT_EQ(checker.check(other).status, E2eStatus::kNotOurs);

  // Frames at another base are foreign to a checker at the default base, ours to one at theirs.
  const CanFrame moved = encode(g.xy, {0, 7}, 0x300);
  EXPECT_EQ(checker.check(moved).status, E2eStatus::kNotOurs);
  E2eChecker at300(0x300);
  EXPECT_EQ(at300.check(moved).status, E2eStatus::kInitial);
  EXPECT_EQ(at300.check(moved).kind, MessageKind::kPoseXy);
}

// Out-of-range values saturate at the limits (never onto the invalid value); NaN becomes the
// invalid value and decodes as NaN; negative spreads are invalid; counts saturate.
TEST(CanCodec, SaturatesAndMarksInvalid) {
  const PoseXyMsg far = decodePoseXy(encode(PoseXyMsg{1e12, -1e12}, {}, kDefaultBaseId));
  EXPECT_DOUBLE_EQ(far.xMm, 838860.7);
  EXPECT_DOUBLE_EQ(far.yMm, -838860.7);
  const PoseXyMsg inf = decodePoseXy(encode(PoseXyMsg{INFINITY, -INFINITY}, {}, kDefaultBaseId));
  EXPECT_DOUBLE_EQ(inf.xMm, 838860.7);
  EXPECT_DOUBLE_EQ(inf.yMm, -838860.7);
  const PoseXyMsg nan = decodePoseXy(encode(PoseXyMsg{}, {}, kDefaultBaseId));
  EXPECT_TRUE(std::isnan(nan.xMm));
  EXPECT_TRUE(std::isnan(nan.yMm));

  const SigmaPosMsg s = decodeSigmaPos(encode(SigmaPosMsg{-1.0, 1e9, -0.04}, {}, kDefaultBaseId));
  EXPECT_TRUE(std::isnan(s.xMm)) << "a negative sigma is a bug upstream, not 0";
  EXPECT_DOUBLE_EQ(s.yMm, 6553.4);
  EXPECT_DOUBLE_EQ(s.zMm, 0.0) << "rounds to 0: numerical noise, not a negative sigma";

  StatusMsg st;
  st.frameSeq = 70000;  // 0x11170
  st.latencyMs = -2;
  st.reason = static_cast<Reason>(200);
  const CanFrame f = encode(st, {}, kDefaultBaseId);
  const StatusMsg back = decodeStatus(f);
  EXPECT_EQ(back.frameSeq, 70000u & 0xFFFF);
  EXPECT_TRUE(std::isnan(back.latencyMs));
  EXPECT_EQ(static_cast<int>(back.reason), 127);
  EXPECT_EQ(reasonName(back.reason), nullptr);

  const QualityMsg q = decodeQuality(encode(QualityMsg{1e6, 100000, 4000000000u}, {}, 0x680));
  EXPECT_DOUBLE_EQ(q.reprojRmsPx, 655.34);
  EXPECT_EQ(q.inliers, 65535u);
  EXPECT_EQ(q.droppedFrames, 65535u);
}

// Angles are sent wrapped, rounding to the top of the range wraps to the bottom, and NaN or an
// infinite angle is invalid.
TEST(CanCodec, WrapsAngles) {
  auto rz = [](double deg) {
    return decodePoseZRz(encode(PoseZRzMsg{0, deg}, {}, kDefaultBaseId)).rzDeg;
  };
  auto rx = [](double deg) {
    return decodePoseTilt(encode(PoseTiltMsg{deg, 0}, {}, kDefaultBaseId)).rxDeg;
  };
  EXPECT_NEAR(rz(106.0), 106.0, 1e-9);
  EXPECT_NEAR(rz(360.0), 0.0, 1e-9);
  EXPECT_NEAR(rz(-90.0), 270.0, 1e-9);
  EXPECT_NEAR(rz(725.5), 5.5, 1e-9);
  EXPECT_NEAR(rz(-0.004), 0.0, 1e-9) << "359.996 rounds to 360, which is 0";
  EXPECT_NEAR(rz(359.994), 359.99, 1e-9);
  EXPECT_TRUE(std::isnan(rz(NAN)));
  EXPECT_TRUE(std::isnan(rz(INFINITY)));
  EXPECT_NEAR(rx(180.0), -180.0, 1e-9);
  EXPECT_NEAR(rx(-180.0), -180.0, 1e-9);
  EXPECT_NEAR(rx(179.996), -180.0, 1e-9);
  EXPECT_NEAR(rx(190.0), -170.0, 1e-9);
  EXPECT_NEAR(rx(-0.3), -0.3, 1e-9);
  EXPECT_TRUE(std::isnan(rx(-INFINITY)));
}

// Resolution: values come back within half a step, and decimal values on the grid exactly.
TEST(CanCodec, RoundsToTheNearestStep) {
  const PoseGroup g = validGroup(1);
  const PoseXyMsg xy = decodePoseXy(encode(g.xy, {}, kDefaultBaseId));
  EXPECT_NEAR(xy.xMm, 1430.3, 1e-9);
  EXPECT_NEAR(xy.yMm, 1052.1, 1e-9);  // an exact half step: rounds away from zero
  const PoseTiltMsg tilt = decodePoseTilt(encode(g.tilt, {}, kDefaultBaseId));
  EXPECT_NEAR(tilt.rxDeg, 0.5, 1e-12);
  EXPECT_NEAR(tilt.ryDeg, -0.3, 1e-12);
  const StatusMsg st = decodeStatus(encode(g.status, {}, kDefaultBaseId));
  EXPECT_NEAR(st.latencyMs, 31.4, 1e-12);
}

// A group comes out as seven frames in ID order, each counter advancing by one per group, every
// frame tagged with the frame sequence, reserved bits zero.
TEST(GroupEncoder, SendsSevenTaggedFramesPerGroup) {
  GroupEncoder enc(0x680);
  E2eChecker checker(0x680);
  for (std::uint32_t seq = 100; seq < 140; ++seq) {
    const auto frames = enc.encode(validGroup(seq));
    for (std::size_t i = 0; i < kMessageCount; ++i) {
      const CanFrame& f = frames[i];
      EXPECT_EQ(f.id, 0x680 + i);
      EXPECT_EQ(f.len, 8);
      const E2eResult r = checker.check(f);
      EXPECT_EQ(r.status, seq == 100 ? E2eStatus::kInitial : E2eStatus::kOk);
      EXPECT_EQ(r.header.counter, (seq - 100) % 16);
      EXPECT_EQ(r.header.frameTag, seq % 16);
    }
    EXPECT_EQ(frames[0].data[7], 0) << "Status byte 7 is reserved";
    EXPECT_EQ(frames[2].data[7], 0) << "PoseZRz byte 7 is reserved";
    EXPECT_EQ(frames[3].data[6] | frames[3].data[7], 0) << "PoseTilt bytes 6, 7 are reserved";
  }
}

// Valid is 1 exactly when Reason is Ok, and an invalid group carries no pose at all, whatever
// the firmware left in it.
TEST(GroupEncoder, InvalidGroupsCarryNoPose) {
  GroupEncoder enc;
  PoseGroup g = validGroup(3);
  g.status.valid = false;
  g.status.reason = Reason::kHighRms;
  auto frames = enc.encode(g);
  EXPECT_FALSE(decodeStatus(frames[0]).valid);
  EXPECT_EQ(decodeStatus(frames[0]).reason, Reason::kHighRms);
  EXPECT_TRUE(std::isnan(decodePoseXy(frames[1]).xMm));
  EXPECT_TRUE(std::isnan(decodePoseXy(frames[1]).yMm));
  EXPECT_TRUE(std::isnan(decodePoseZRz(frames[2]).zMm));
  EXPECT_TRUE(std::isnan(decodePoseZRz(frames[2]).rzDeg));
  EXPECT_TRUE(std::isnan(decodePoseTilt(frames[3]).rxDeg));
  EXPECT_TRUE(std::isnan(decodePoseTilt(frames[3]).ryDeg));
  EXPECT_TRUE(std::isnan(decodeSigmaPos(frames[4]).xMm));
  EXPECT_TRUE(std::isnan(decodeSigmaRot(frames[5]).rzDeg));
  EXPECT_NEAR(decodeQuality(frames[6]).reprojRmsPx, 0.42, 1e-12) << "quality explains why";

  g.status.valid = true;  // claims valid with a failure reason: sent as invalid
  frames = enc.encode(g);
  EXPECT_FALSE(decodeStatus(frames[0]).valid);
  EXPECT_TRUE(std::isnan(decodePoseXy(frames[1]).xMm));

  g.status.valid = false;  // invalid with no reason: sent as an internal error
  g.status.reason = Reason::kOk;
  frames = enc.encode(g);
  EXPECT_FALSE(decodeStatus(frames[0]).valid);
  EXPECT_EQ(decodeStatus(frames[0]).reason, Reason::kInternalError);

  // A default group (nothing filled in) goes out invalid, reason Starting.
  frames = enc.encode(PoseGroup{});
  EXPECT_FALSE(decodeStatus(frames[0]).valid);
  EXPECT_EQ(decodeStatus(frames[0]).reason, Reason::kStarting);
  EXPECT_TRUE(std::isnan(decodeStatus(frames[0]).latencyMs));
  EXPECT_TRUE(std::isnan(decodeQuality(frames[6]).reprojRmsPx));
}

// The ID <-> message mapping at the edges of the range, and valid base IDs.
TEST(CanIds, MapBaseAndOffset) {
  CanFrame f;
  f.id = 0x680;
  EXPECT_EQ(messageKindOf(f, 0x680), MessageKind::kStatus);
  f.id = 0x686;
  EXPECT_EQ(messageKindOf(f, 0x680), MessageKind::kQuality);
  f.id = 0x687;
  EXPECT_EQ(messageKindOf(f, 0x680), std::nullopt);
  f.id = 0x67F;
  EXPECT_EQ(messageKindOf(f, 0x680), std::nullopt);
  f.id = 0x680 | kCanErrFlag;
  EXPECT_EQ(messageKindOf(f, 0x680), std::nullopt);
  EXPECT_EQ(messageId(MessageKind::kPoseTilt, 0x100), 0x103u);
  EXPECT_TRUE(isValidBaseId(0));
  EXPECT_TRUE(isValidBaseId(0x7F9));
  EXPECT_FALSE(isValidBaseId(0x7FA));
  for (std::size_t i = 0; i < kMessageCount; ++i) {
    EXPECT_EQ(static_cast<std::size_t>(kMessages[i].kind), i) << "kMessages is in enum order";
    EXPECT_EQ(kMessages[i].idOffset, i);
  }
}

}  // namespace
}  // namespace syclop::test
