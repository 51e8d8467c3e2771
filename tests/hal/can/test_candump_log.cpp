// The can-utils log format: lines as candump -l writes them, exact round trips, strict errors,
// and a pose stream that survives a log.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <string>

#include "syclop/can/candump_log.hpp"
#include "syclop/can/protocol.hpp"

namespace syclop {
namespace {

CanFrame frame(std::uint32_t id, std::initializer_list<int> data) {
  CanFrame f;
  f.id = id;
  for (int b : data) f.data[f.len++] = static_cast<std::uint8_t>(b);
  return f;
}

std::string line(std::uint64_t us, const char* ifname, const CanFrame& f) {
  return formatCandumpLine(CandumpRecord{us, ifname, f});
}

// Byte for byte what candump -l writes for each kind of classic frame.
TEST(CandumpFormat, WritesWhatCandumpWrites) {
  EXPECT_EQ(line(1700000000123456, "can0", frame(0x181, {1, 2, 3, 4, 5, 6, 7, 8})),
            "(1700000000.123456) can0 181#0102030405060708");
  EXPECT_EQ(line(1000001, "vcan0", frame(0x7FF, {0xAB, 0xCD})),
            "(0000000001.000001) vcan0 7FF#ABCD");
  EXPECT_EQ(line(0, "can1", frame(0x001, {})), "(0000000000.000000) can1 001#");
  EXPECT_EQ(line(5, "can0", frame(0x12345678 | kCanEffFlag, {0xFF})),
            "(0000000000.000005) can0 12345678#FF");
  CanFrame rtr = frame(0x123 | kCanRtrFlag, {});
  EXPECT_EQ(line(0, "can0", rtr), "(0000000000.000000) can0 123#R");
  rtr.len = 3;
  EXPECT_EQ(line(0, "can0", rtr), "(0000000000.000000) can0 123#R3");
  EXPECT_EQ(line(0, "can0", frame(kCanErrFlag | 0x4, {0, 8, 0, 0, 0, 0, 0, 0})),
            "(0000000000.000000) can0 20000004#0008000000000000");
  // Seconds beyond 10 digits are written in full, not cut.
  EXPECT_EQ(line(18446744073709551615u, "can0", frame(0x1, {})),
            "(18446744073709.551615) can0 001#");
}

// What cannot be written faithfully is refused, and a short buffer is never overrun.
TEST(CandumpFormat, RefusesWhatItCannotWrite) {
  const CanFrame ok = frame(0x181, {1});
  EXPECT_EQ(line(0, "", ok), "");
  EXPECT_EQ(line(0, "can 0", ok), "");
  EXPECT_EQ(line(0, "can#0", ok), "");
  EXPECT_EQ(line(0, "abcdefghijklmnop", ok), "") << "16 characters, Linux allows 15";
  EXPECT_NE(line(0, "abcdefghijklmno", ok), "");
  CanFrame nine = ok;
  nine.len = 9;
  EXPECT_EQ(line(0, "can0", nine), "");
  EXPECT_EQ(line(0, "can0", frame(0x800, {})), "") << "11 bits cannot hold 0x800";

  const std::string full = line(1700000000123456, "can0", frame(0x181, {1, 2, 3}));
  char buf[80];
  std::memset(buf, '!', sizeof buf);
  EXPECT_EQ(formatCandumpLine(1700000000123456, "can0", frame(0x181, {1, 2, 3}),
                              std::span<char>(buf, full.size() - 1)),
            0u);
  EXPECT_EQ(buf[full.size() - 1], '!') << "wrote past the end of the buffer";
  EXPECT_EQ(formatCandumpLine(1700000000123456, "can0", frame(0x181, {1, 2, 3}),
                              std::span<char>(buf, full.size())),
            full.size());
  EXPECT_EQ(std::string(buf, full.size()), full);

  // The longest line there is fits kCandumpLineMax.
  const std::string longest = line(UINT64_MAX, "abcdefghijklmno",
                                   frame(0x1FFFFFFF | kCanEffFlag, {1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(longest.size(), 65u);
  EXPECT_LE(longest.size(), kCandumpLineMax);
}

// parse(format(r)) == r for random frames of every kind (fixed seed).
TEST(CandumpParse, RoundTripsRandomFrames) {
  std::mt19937_64 rng(42);
  const char* names[] = {"can0", "vcan12", "slcan0", "x"};
  for (int i = 0; i < 5000; ++i) {
    CandumpRecord r;
    r.timeUs = rng() >> (rng() % 40);
    r.interface = names[rng() % 4];
    const int kind = static_cast<int>(rng() % 4);
    if (kind == 0) r.frame.id = static_cast<std::uint32_t>(rng() & kCanSffMask);
    if (kind == 1) r.frame.id = static_cast<std::uint32_t>(rng() & kCanEffMask) | kCanEffFlag;
    if (kind == 2) r.frame.id = static_cast<std::uint32_t>(rng() & kCanSffMask) | kCanRtrFlag;
    if (kind == 3) r.frame.id = static_cast<std::uint32_t>(rng() & kCanEffMask) | kCanErrFlag;
    r.frame.len = static_cast<std::uint8_t>(rng() % 9);
    if (kind != 2)
      for (int b = 0; b < r.frame.len; ++b) r.frame.data[b] = static_cast<std::uint8_t>(rng());
    const std::string text = formatCandumpLine(r);
    ASSERT_FALSE(text.empty());
    const Result<CandumpRecord> back = parseCandumpLine(text);
    ASSERT_TRUE(back.ok()) << text << ": " << back.error().message;
    ASSERT_EQ(*back, r) << text;
  }
}

// Variants real logs contain: lower-case hex, interface names padded by candump, a direction
// field, tabs.
TEST(CandumpParse, AcceptsWhatCandumpWrites) {
  Result<CandumpRecord> r = parseCandumpLine("(1436509052.249713)   can0 1ab#deadBEEF");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->timeUs, 1436509052249713u);
  EXPECT_EQ(r->interface, "can0");
  EXPECT_EQ(r->frame, frame(0x1AB, {0xDE, 0xAD, 0xBE, 0xEF}));
  r = parseCandumpLine("(1436509052.249713) can0 1ab#01 T");
  ASSERT_TRUE(r.ok()) << r.error().message;
  r = parseCandumpLine("(1436509052.249713)\tcan0\t0000ABCD#r");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->frame.id, 0xABCDu | kCanEffFlag | kCanRtrFlag);
  EXPECT_EQ(r->frame.len, 0);
}

// Each malformed line fails with a message that says what is wrong.
TEST(CandumpParse, RejectsMalformedLinesSayingWhy) {
  struct Case {
    const char* line;
    const char* error;
  };
  const Case cases[] = {
      {"", "expected '(<seconds>.<microseconds>) <interface> <id>#<data>', got 0 fields"},
      {"(1.000000) can0", "got 2 fields"},
      {"1.000000 can0 123#00", "expected '(' opening the timestamp"},
      {" (1.000000) can0 123#00", "blank before the timestamp"},
      {"(.000000) can0 123#00", "expected the seconds of the timestamp after '('"},
      {"(1,000000) can0 123#00", "expected '.' after the timestamp seconds"},
      {"(1.00000) can0 123#00", "expected 6 digits of microseconds in the timestamp"},
      {"(1.0000000) can0 123#00", "expected 6 digits of microseconds in the timestamp"},
      {"(1.000000 can0 123#00", "expected ')' closing the timestamp"},
      {"(1.000000)x can0 123#00", "expected a blank after the timestamp"},
      {"(99999999999999999999.000000) can0 123#00", "timestamp seconds out of range"},
      {"(1.000000) abcdefghijklmnop 123#00",
       "interface name 'abcdefghijklmnop' is not 1..15 printable characters"},
      {"(1.000000) can0 12300", "expected '#' between CAN ID and data"},
      {"(1.000000) can0 1234#00",
       "CAN ID must have 3 (standard) or 8 (extended) hex digits, got 4"},
      {"(1.000000) can0 #00", "CAN ID must have 3 (standard) or 8 (extended) hex digits, got 0"},
      {"(1.000000) can0 12G#00", "'G' is not a hex digit in the CAN ID"},
      {"(1.000000) can0 800#00", "standard CAN ID 0x800 above 0x7FF"},
      {"(1.000000) can0 80000000#00", "extended CAN ID 0x80000000 above 0x1FFFFFFF"},
      {"(1.000000) can0 60000001#00", "error frame ID 0x60000001 has flag bits set"},
      {"(1.000000) can0 123##1001122", "CAN FD frames (\"##\") are not supported"},
      {"(1.000000) can0 123#R9", "remote frame length must be one digit 0..8, got '9'"},
      {"(1.000000) can0 123#R12", "remote frame length must be one digit 0..8, got '12'"},
      {"(1.000000) can0 20000001#R", "an error frame cannot be a remote frame"},
      {"(1.000000) can0 123#001", "odd number of hex digits in the data"},
      {"(1.000000) can0 123#000102030405060708", "9 data bytes, classic CAN carries at most 8"},
      {"(1.000000) can0 123#0.11", "'.' is not a hex digit in the data"},
      {"(1.000000) can0 123#0x", "'x' is not a hex digit in the data"},
      {"(1.000000) can0 123#0\x01", "byte 0x01 is not a hex digit in the data"},
      {"(1.000000) can0 123#00 X", "unexpected text after the frame: 'X'"},
      {"(1.000000) can0 123#00 R T", "unexpected text after the frame: 'T'"},
  };
  for (const Case& c : cases) {
    const Result<CandumpRecord> r = parseCandumpLine(c.line);
    ASSERT_FALSE(r.ok()) << "accepted: " << c.line;
    EXPECT_NE(r.error().message.find(c.error), std::string::npos)
        << c.line << "\n  got: " << r.error().message << "\n  want: " << c.error;
  }
}

// A whole log: comments and empty lines skipped, CRLF accepted, and the first bad line named by
// file and line number.
TEST(CandumpParse, ReadsLogsAndNamesTheBadLine) {
  const std::string text =
      "# syclopd, base 0x680\n"
      "(1700000000.000001) can0 680#00\r\n"
      "\n"
      "(1700000000.000002) can0 681#0102\n";
  Result<std::vector<CandumpRecord>> log = parseCandumpLog(text, "pose.log");
  ASSERT_TRUE(log.ok()) << log.error().message;
  ASSERT_EQ(log->size(), 2u);
  EXPECT_EQ((*log)[1].frame, frame(0x681, {1, 2}));
  EXPECT_EQ((*log)[0].timeUs, 1700000000000001u);

  log = parseCandumpLog(text + "(1700000000.000003) can0 682#0\n", "pose.log");
  ASSERT_FALSE(log.ok());
  EXPECT_EQ(log.error().message, "pose.log:5: odd number of hex digits in the data");

  const Result<std::vector<CandumpRecord>> missing = loadCandumpLog("/nonexistent/x.log");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().message,
            "/nonexistent/x.log: cannot open CAN log (No such file or directory)");
  // Regular files only: a folder or a device is refused before anything is read.
  for (const char* path : {"/tmp", "/dev/zero"}) {
    const Result<std::vector<CandumpRecord>> special = loadCandumpLog(path);
    ASSERT_FALSE(special.ok()) << path;
    EXPECT_EQ(special.error().message,
              std::string(path) + ": not a regular file (a CAN log must be one)");
  }
}

// Groups from the firmware's encoder, written as a log and read back, pass the E2E check in
// order and decode to the values sent (to the wire resolution).
TEST(CandumpParse, PoseStreamSurvivesALog) {
  can::GroupEncoder enc;
  std::string text;
  std::vector<can::PoseGroup> sent;
  std::uint64_t t = 1700000000000000;
  for (std::uint32_t seq = 0; seq < 40; ++seq) {
    can::PoseGroup g;
    g.status = {true, can::Reason::kOk, seq, 20.0 + seq};
    g.xy = {953.51 + 47.7 * seq, 901.37 + 15.1 * seq};
    g.zRz = {513.9 - 0.2 * seq, 106.0};
    g.tilt = {0.1, -0.2};
    g.sigmaPos = {2.0, 2.5, 1.0};
    g.sigmaRot = {0.05, 0.05, 0.1};
    g.quality = {0.35, 12, 0};
    sent.push_back(g);
    for (const CanFrame& f : enc.encode(g)) text += formatCandumpLine({t += 150, "can0", f}) + "\n";
    t += 40000;
  }
  const Result<std::vector<CandumpRecord>> log = parseCandumpLog(text, "stream");
  ASSERT_TRUE(log.ok()) << log.error().message;
  ASSERT_EQ(log->size(), sent.size() * can::kMessageCount);
  can::E2eChecker checker;
  for (std::size_t i = 0; i < log->size(); ++i) {
    const CanFrame& f = (*log)[i].frame;
    const can::E2eResult r = checker.check(f);
    ASSERT_EQ(r.status, i < can::kMessageCount ? can::E2eStatus::kInitial : can::E2eStatus::kOk);
    const can::PoseGroup& g = sent[i / can::kMessageCount];
    EXPECT_EQ(r.header.frameTag, g.status.frameSeq % 16);
    if (r.kind == can::MessageKind::kPoseXy) {
      EXPECT_NEAR(can::decodePoseXy(f).xMm, g.xy.xMm, 0.05 + 1e-9);
      EXPECT_NEAR(can::decodePoseXy(f).yMm, g.xy.yMm, 0.05 + 1e-9);
    }
    if (r.kind == can::MessageKind::kStatus) {
      EXPECT_EQ(can::decodeStatus(f).frameSeq, g.status.frameSeq);
      EXPECT_TRUE(can::decodeStatus(f).valid);
    }
  }
}

}  // namespace
}  // namespace syclop
