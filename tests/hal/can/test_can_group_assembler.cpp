// The receiver's group assembler: streams from the firmware's encoder, corrupted one way at a
// time, give each failure with its reason, and no failed group ever yields a pose.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "syclop/can/group_assembler.hpp"
#include "syclop/can/protocol.hpp"

namespace syclop::test {
namespace {

using namespace syclop::can;

PoseGroup validGroup(std::uint32_t seq) {
  PoseGroup g;
  g.status = {true, Reason::kOk, seq, 31.4};
  g.xy = {1000.0 + 50.0 * seq, 2000.0 - 50.0 * seq};
  g.zRz = {512.3, 10.0 * seq};
  g.tilt = {0.5, -0.3};
  g.sigmaPos = {2.5, 3.1, 0.8};
  g.sigmaRot = {0.05, 0.06, 0.12};
  g.quality = {0.42, 12, 0};
  return g;
}

// `count` consecutive groups (FrameSeq first, first + 1, ...) as the firmware sends them.
std::vector<CanFrame> stream(std::uint32_t first, int count) {
  GroupEncoder encoder;
  std::vector<CanFrame> frames;
  for (int i = 0; i < count; ++i)
    for (const CanFrame& f : encoder.encode(validGroup(first + std::uint32_t(i))))
      frames.push_back(f);
  return frames;
}

// The position of message `kind` of group `group` (0-based) in a stream from stream().
std::size_t at(int group, MessageKind kind) {
  return std::size_t(group) * kMessageCount + std::size_t(kind);
}

std::vector<GroupResult> assemble(const std::vector<CanFrame>& frames) {
  GroupAssembler assembler;
  std::vector<GroupResult> out;
  for (const CanFrame& f : frames)
    if (std::optional<GroupResult> r = assembler.feed(f)) out.push_back(*r);
  if (std::optional<GroupResult> r = assembler.finish()) out.push_back(*r);
  return out;
}

// The frame with its CRC made right again after an edit, as a faulty sender would send it.
CanFrame resealed(CanFrame f) {
  f.data[0] = e2eCrc(messageSpec(*messageKindOf(f, kDefaultBaseId)).dataId, f);
  return f;
}

void expectVerified(const GroupResult& r, std::uint32_t seq) {
  ASSERT_TRUE(r.verified()) << describe(r.failure);
  EXPECT_EQ(r.failure.fault, GroupFault::kNone);
  EXPECT_EQ(r.frameSeq, seq);
  EXPECT_EQ(r.group->status.frameSeq, seq);
  EXPECT_NEAR(r.group->xy.xMm, validGroup(seq).xy.xMm, 0.05);
  EXPECT_NEAR(r.group->xy.yMm, validGroup(seq).xy.yMm, 0.05);
}

void expectFailed(const GroupResult& r, GroupFault fault) {
  EXPECT_FALSE(r.verified());
  EXPECT_FALSE(r.usable());
  EXPECT_FALSE(r.group.has_value());
  EXPECT_EQ(r.failure.fault, fault) << faultName(r.failure.fault) << ": " << describe(r.failure);
}

// Property: an untouched stream verifies group by group, each ending at its Quality.
TEST(GroupAssembler, VerifiesAnIntactStream) {
  GroupAssembler assembler;
  const std::vector<CanFrame> frames = stream(40, 3);
  std::vector<GroupResult> out;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    std::optional<GroupResult> r = assembler.feed(frames[i]);
    EXPECT_EQ(r.has_value(), i % kMessageCount == kMessageCount - 1) << "frame " << i;
    if (r) out.push_back(*r);
  }
  EXPECT_FALSE(assembler.finish().has_value());
  ASSERT_EQ(out.size(), 3u);
  for (std::uint32_t i = 0; i < 3; ++i) {
    expectVerified(out[i], 40 + i);
    EXPECT_TRUE(out[i].usable());
  }
}

// Property: a group the sender marks invalid verifies (its bits are intact) but is not usable.
TEST(GroupAssembler, AnInvalidGroupVerifiesButIsNotUsable) {
  GroupEncoder encoder;
  PoseGroup g;
  g.status = {false, Reason::kTooFewPoints, 7, 20.0};
  std::vector<CanFrame> frames;
  for (const CanFrame& f : encoder.encode(g)) frames.push_back(f);
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 1u);
  ASSERT_TRUE(out[0].verified()) << describe(out[0].failure);
  EXPECT_FALSE(out[0].usable());
  EXPECT_EQ(out[0].group->status.reason, Reason::kTooFewPoints);
}

// Property: one flipped bit fails its group with the message, the CRC received and the CRC its
// bytes give; the next group verifies (the corrupt frame was reported once, by its group).
TEST(GroupAssembler, BadCrcNamesTheMessage) {
  std::vector<CanFrame> frames = stream(10, 3);
  CanFrame& f = frames[at(1, MessageKind::kPoseZRz)];
  f.data[3] ^= 0x04;
  const std::uint8_t computed = e2eCrc(messageSpec(MessageKind::kPoseZRz).dataId, f);
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 3u);
  expectVerified(out[0], 10);
  expectFailed(out[1], GroupFault::kWrongCrc);
  EXPECT_EQ(out[1].failure.message, MessageKind::kPoseZRz);
  EXPECT_EQ(out[1].failure.got, f.data[0]);
  EXPECT_EQ(out[1].failure.expected, computed);
  EXPECT_EQ(out[1].frameSeq, 11u);  // Status was intact: the report says which group
  expectVerified(out[2], 12);
  char text[80];
  std::snprintf(text, sizeof text, "SYCLOP_PoseZRz: CRC 0x%02X, its bytes give 0x%02X",
                unsigned(f.data[0]), unsigned(computed));
  EXPECT_EQ(describe(out[1].failure), text);
}

// Property: a frame of ours with a DLC other than 8 fails its group as a length fault.
TEST(GroupAssembler, BadLengthNamesTheMessage) {
  std::vector<CanFrame> frames = stream(0, 2);
  frames[at(0, MessageKind::kSigmaRot)].len = 7;
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 2u);
  expectFailed(out[0], GroupFault::kWrongLength);
  EXPECT_EQ(out[0].failure.message, MessageKind::kSigmaRot);
  EXPECT_EQ(describe(out[0].failure), "SYCLOP_SigmaRot: DLC 7, not 8");
  expectVerified(out[1], 1);
}

// Property: a frame sent twice fails the group it lands in as a repeat, with the counter it
// carried and the one expected; it does not split the group, and the next group verifies.
TEST(GroupAssembler, RepeatedFrameFailsItsGroup) {
  std::vector<CanFrame> frames = stream(0, 3);
  const CanFrame again = frames[at(1, MessageKind::kPoseXy)];
  frames.insert(frames.begin() + std::ptrdiff_t(at(1, MessageKind::kPoseXy)) + 1, again);
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 3u);
  expectVerified(out[0], 0);
  expectFailed(out[1], GroupFault::kCounterRepeated);
  EXPECT_EQ(out[1].failure.message, MessageKind::kPoseXy);
  EXPECT_EQ(out[1].failure.got, 1);
  EXPECT_EQ(out[1].failure.expected, 2);
  EXPECT_EQ(describe(out[1].failure), "SYCLOP_PoseXY: alive counter 1 repeated, expected 2");
  expectVerified(out[2], 2);
}

// Property: a whole group lost leaves no group to report it, so the next group fails on the
// alive counter (expected vs got, first message in bus order); the one after verifies.
TEST(GroupAssembler, LostGroupIsSeenByTheCounter) {
  std::vector<CanFrame> frames = stream(0, 4);
  frames.erase(frames.begin() + std::ptrdiff_t(at(1, MessageKind::kStatus)),
               frames.begin() + std::ptrdiff_t(at(2, MessageKind::kStatus)));
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 3u);
  expectVerified(out[0], 0);
  expectFailed(out[1], GroupFault::kCounterJump);
  EXPECT_EQ(out[1].failure.message, MessageKind::kStatus);
  EXPECT_EQ(out[1].failure.expected, 1);
  EXPECT_EQ(out[1].failure.got, 2);
  EXPECT_EQ(describe(out[1].failure), "SYCLOP_Status: alive counter 2, expected 1");
  expectVerified(out[2], 3);
}

// Property (the hostile tester's first case): two groups whose PoseXY frames are swapped in the
// log both fail on FrameTag, naming PoseXY; neither gives a pose 50 mm off. The swap also sets
// PoseXY's counter back, so the next group fails on it (expected vs got) rather than guess that
// nothing else was lost; the one after verifies.
TEST(GroupAssembler, SwappedPoseXyFailsBothGroups) {
  std::vector<CanFrame> frames = stream(20, 5);
  std::swap(frames[at(1, MessageKind::kPoseXy)], frames[at(2, MessageKind::kPoseXy)]);
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 5u);
  expectVerified(out[0], 20);
  for (int i : {1, 2}) {
    expectFailed(out[i], GroupFault::kFrameTagMismatch);
    EXPECT_EQ(out[i].failure.messages, messageBit(MessageKind::kPoseXy));
  }
  EXPECT_EQ(out[1].failure.expected, 21 % 16);
  EXPECT_EQ(out[1].failure.got, 22 % 16);
  EXPECT_EQ(describe(out[1].failure), "FrameTag 6 in SYCLOP_PoseXY, Status says 5");
  expectFailed(out[3], GroupFault::kCounterJump);
  EXPECT_EQ(describe(out[3].failure), "SYCLOP_PoseXY: alive counter 3, expected 2");
  expectVerified(out[4], 24);
}

// Property: a message of another frame re-sealed with a right CRC and counter is still caught by
// its FrameTag alone.
TEST(GroupAssembler, ForeignTagFailsEvenWithARightCrc) {
  std::vector<CanFrame> frames = stream(3, 1);
  CanFrame& q = frames[at(0, MessageKind::kQuality)];
  q.data[1] = static_cast<std::uint8_t>((q.data[1] & 0x0F) | (9 << 4));
  q = resealed(q);
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 1u);
  expectFailed(out[0], GroupFault::kFrameTagMismatch);
  EXPECT_EQ(out[0].failure.messages, messageBit(MessageKind::kQuality));
}

// Property (the tester's second case): a lost PoseZRz gives an incomplete group naming it, not
// an ok row of NaN; its loss is not counted again against the next group.
TEST(GroupAssembler, LostMessageGivesAnIncompleteGroup) {
  std::vector<CanFrame> frames = stream(5, 3);
  frames.erase(frames.begin() + std::ptrdiff_t(at(1, MessageKind::kPoseZRz)));
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 3u);
  expectVerified(out[0], 5);
  expectFailed(out[1], GroupFault::kIncomplete);
  EXPECT_EQ(out[1].failure.messages, messageBit(MessageKind::kPoseZRz));
  EXPECT_EQ(out[1].frameSeq, 6u);
  EXPECT_EQ(describe(out[1].failure), "missing SYCLOP_PoseZRz");
  expectVerified(out[2], 7);
}

// Property: a lost Status leaves a group without a FrameSeq, ended by its Quality; a lost
// Quality leaves one ended by the next Status; both name what is missing.
TEST(GroupAssembler, LostStatusOrQualityEndsTheGroupWhereItCan) {
  std::vector<CanFrame> frames = stream(0, 4);
  frames.erase(frames.begin() + std::ptrdiff_t(at(2, MessageKind::kQuality)));
  frames.erase(frames.begin() + std::ptrdiff_t(at(1, MessageKind::kStatus)));
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 4u);
  expectVerified(out[0], 0);
  expectFailed(out[1], GroupFault::kIncomplete);
  EXPECT_EQ(out[1].failure.messages, messageBit(MessageKind::kStatus));
  EXPECT_FALSE(out[1].frameSeq.has_value());
  expectFailed(out[2], GroupFault::kIncomplete);
  EXPECT_EQ(out[2].failure.messages, messageBit(MessageKind::kQuality));
  EXPECT_EQ(out[2].frameSeq, 2u);
  expectVerified(out[3], 3);
}

// Property: a log that ends inside a group reports that group as incomplete at finish(), with
// every message it still lacked.
TEST(GroupAssembler, TheEndOfTheLogEndsTheOpenGroup) {
  std::vector<CanFrame> frames = stream(0, 2);
  frames.resize(at(1, MessageKind::kPoseTilt));
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 2u);
  expectVerified(out[0], 0);
  expectFailed(out[1], GroupFault::kIncomplete);
  EXPECT_EQ(out[1].failure.messages,
            kAllMessages & ~(messageBit(MessageKind::kStatus) | messageBit(MessageKind::kPoseXy) |
                             messageBit(MessageKind::kPoseZRz)));
  EXPECT_EQ(describe(out[1].failure),
            "missing SYCLOP_PoseTilt, SYCLOP_SigmaPos, SYCLOP_SigmaRot, SYCLOP_Quality");
}

// Property: a frame that is none of the seven is reported on its own and leaves the group it
// arrived in untouched.
TEST(GroupAssembler, UnknownIdBelongsToNoGroup) {
  std::vector<CanFrame> frames = stream(0, 1);
  CanFrame other;
  other.id = 0x687;
  other.len = 8;
  frames.insert(frames.begin() + 3, other);
  CanFrame extended = frames[1];
  extended.id |= kCanEffFlag;
  frames.insert(frames.begin() + 5, extended);
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 3u);
  expectFailed(out[0], GroupFault::kUnknownId);
  EXPECT_EQ(out[0].failure.id, 0x687u);
  EXPECT_EQ(describe(out[0].failure), "unknown id 0x687");
  expectFailed(out[1], GroupFault::kUnknownId);
  EXPECT_EQ(describe(out[1].failure), "unknown id 0x00000681 (extended)");
  expectVerified(out[2], 0);
}

// Property: intact frames that break the sender's contract fail: Valid 1 with a reason other
// than Ok (a sender that skipped GroupEncoder), and a valid group without a pose signal.
TEST(GroupAssembler, ContractBreachesFail) {
  std::vector<CanFrame> frames = stream(0, 2);
  StatusMsg status{true, Reason::kHighRms, 0, 10.0};
  frames[at(0, MessageKind::kStatus)] = encode(status, decodeHeader(frames[0]), kDefaultBaseId);
  PoseTiltMsg tilt{0.5, kNotAvailable};
  const std::size_t t = at(1, MessageKind::kPoseTilt);
  frames[t] = encode(tilt, decodeHeader(frames[t]), kDefaultBaseId);
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 2u);
  expectFailed(out[0], GroupFault::kInconsistent);
  EXPECT_EQ(describe(out[0].failure), "SYCLOP_Status: Valid and Reason disagree");
  expectFailed(out[1], GroupFault::kInconsistent);
  EXPECT_EQ(describe(out[1].failure), "SYCLOP_PoseTilt: pose not available in a valid group");
}

// Property: of several faults in one group the documented first is reported: length, CRC,
// completeness, FrameTag, counter, contract.
TEST(GroupAssembler, ReportsTheFirstFaultInTheDocumentedOrder) {
  std::vector<CanFrame> frames = stream(0, 2);
  frames[at(1, MessageKind::kQuality)].data[4] ^= 1;  // CRC
  frames[at(1, MessageKind::kSigmaPos)].len = 6;      // length, earlier on the bus
  frames.erase(frames.begin() + std::ptrdiff_t(at(1, MessageKind::kPoseTilt)));  // missing
  const std::vector<GroupResult> out = assemble(frames);
  ASSERT_EQ(out.size(), 2u);
  expectFailed(out[1], GroupFault::kWrongLength);
}

// Property: a short describe() buffer is cut and terminated, and the full length is returned.
TEST(GroupAssembler, DescribeFitsAnyBuffer) {
  const GroupFailure f{.fault = GroupFault::kIncomplete, .messages = kAllMessages};
  const std::string full = describe(f);
  char small[10];
  EXPECT_EQ(describe(f, small), full.size());
  EXPECT_STREQ(small, full.substr(0, 9).c_str());
}

// Property over random damage (fixed seed): frames dropped, repeated, swapped, bit-flipped or
// cut short; every group the assembler verifies is one the sender sent, value for value, and
// an undamaged stream loses no group.
TEST(GroupAssembler, NeverVerifiesADamagedGroup) {
  std::mt19937 rng(16);
  int verifiedTotal = 0;
  int failedTotal = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const std::uint32_t first = rng() % 1000;
    std::vector<CanFrame> frames = stream(first, 12);
    const int damages = int(rng() % 4);
    for (int d = 0; d < damages; ++d) {
      const std::size_t i = rng() % frames.size();
      switch (rng() % 5) {
        case 0:
          frames.erase(frames.begin() + std::ptrdiff_t(i));
          break;
        case 1:
          frames.insert(frames.begin() + std::ptrdiff_t(i), frames[i]);
          break;
        case 2:
          std::swap(frames[i], frames[(i + kMessageCount) % frames.size()]);
          break;
        case 3:
          frames[i].data[1 + rng() % 7] ^= std::uint8_t(1u << (rng() % 8));
          break;
        default:
          frames[i].len = std::uint8_t(rng() % 8);
          break;
      }
    }
    int verified = 0;
    for (const GroupResult& r : assemble(frames)) {
      if (!r.verified()) {
        ++failedTotal;
        continue;
      }
      ++verified;
      const PoseGroup sent = validGroup(r.group->status.frameSeq);
      ASSERT_GE(r.group->status.frameSeq, first);
      ASSERT_LT(r.group->status.frameSeq, first + 12);
      ASSERT_NEAR(r.group->xy.xMm, sent.xy.xMm, 0.05) << "trial " << trial;
      ASSERT_NEAR(r.group->xy.yMm, sent.xy.yMm, 0.05) << "trial " << trial;
      ASSERT_NEAR(r.group->zRz.rzDeg, std::fmod(sent.zRz.rzDeg, 360.0), 0.005) << "trial " << trial;
    }
    if (damages == 0) {
      ASSERT_EQ(verified, 12);
    }
    verifiedTotal += verified;
  }
  EXPECT_GT(verifiedTotal, 2000);
  EXPECT_GT(failedTotal, 100);
}

}  // namespace
}  // namespace syclop::test
