// board/can/syclop.dbc and can_protocol.hpp describe the same protocol: constants, and every
// signal encoded by one and decoded by the other, both ways.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <string>

#include "can_test_support.hpp"
#include "dbc_reader.hpp"
#include "syclop/can/protocol.hpp"

namespace syclop::test {
namespace {

using can::MessageKind;
using can::PoseGroup;

class CanDbc : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    loaded_ = new Result<Dbc>(loadDbc(std::string(SYCLOP_SOURCE_DIR) + "/board/can/syclop.dbc"));
  }
  static void TearDownTestSuite() {
    delete loaded_;
    loaded_ = nullptr;
  }
  void SetUp() override { ASSERT_TRUE(loaded_->ok()) << loaded_->error().message; }

  static const Dbc& dbc() { return loaded_->value(); }
  static const DbcMessage& message(MessageKind kind) {
    return *dbc().message(can::messageSpec(kind).name);
  }
  static std::uint16_t dataId(const DbcMessage& m) {
    return static_cast<std::uint16_t>(std::stoi(m.attributes.at("E2EDataId")));
  }
  static std::int64_t invalidRaw(const DbcSignal& s) {
    for (const auto& [raw, name] : s.values)
      if (name == "Invalid") return raw;
    return INT64_MIN;
  }
  static std::int64_t rawMin(const DbcSignal& s) {
    return std::llround((s.minimum - s.offset) / s.factor);
  }
  static std::int64_t rawMax(const DbcSignal& s) {
    return std::llround((s.maximum - s.offset) / s.factor);
  }

  // The CRC the DBC's documentation prescribes, from the DBC's own data ID.
  static std::uint8_t dbcCrc(const DbcMessage& m, const std::uint8_t (&data)[8]) {
    const std::uint16_t id = dataId(m);
    std::uint8_t bytes[9] = {static_cast<std::uint8_t>(id & 0xFF),
                             static_cast<std::uint8_t>(id >> 8)};
    for (int i = 1; i < 8; ++i) bytes[i + 1] = data[i];
    return referenceCrc8(bytes);
  }

  static Result<Dbc>* loaded_;
};
Result<Dbc>* CanDbc::loaded_ = nullptr;

// Network-level facts: nodes, bus type and bitrate.
TEST_F(CanDbc, NetworkAttributesMatchTheProtocolHeader) {
  EXPECT_EQ(dbc().nodes, (std::vector<std::string>{"SYCLOP", "DRIVE"}));
  EXPECT_EQ(dbc().attributes.at("BusType"), "CAN");
  EXPECT_EQ(std::stoul(dbc().attributes.at("Baudrate")), can::kDefaultBitrate);
  EXPECT_FALSE(dbc().comment.empty());
}

// Same messages, names, IDs at the default base, lengths, sender, cycle time and E2E data IDs;
// each message comment states its data ID.
TEST_F(CanDbc, MessagesMatchTheProtocolHeader) {
  ASSERT_EQ(dbc().messages.size(), can::kMessageCount);
  std::set<std::uint16_t> dataIds;
  for (const can::MessageSpec& spec : can::kMessages) {
    SCOPED_TRACE(spec.name);
    const DbcMessage* m = dbc().message(spec.name);
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->id, can::messageId(spec.kind, can::kDefaultBaseId));
    EXPECT_EQ(m->length, can::kFrameLength);
    EXPECT_EQ(m->sender, "SYCLOP");
    EXPECT_EQ(dataId(*m), spec.dataId);
    EXPECT_EQ(std::stoul(m->attributes.at("GenMsgCycleTime")), can::kNominalCycleMs);
    char text[32];
    std::snprintf(text, sizeof text, "E2E data ID 0x%04X", spec.dataId);
    EXPECT_NE(m->comment.find(text), std::string::npos) << m->comment;
    dataIds.insert(spec.dataId);
  }
  EXPECT_EQ(dataIds.size(), can::kMessageCount) << "data IDs must differ between messages";
}

// Every signal of the DBC is in the layout table with the same start bit, length, byte order,
// sign, factor, offset, range, unit and invalid value, and the other way round.
TEST_F(CanDbc, SignalsMatchTheLayoutTable) {
  for (const can::MessageSpec& spec : can::kMessages) {
    SCOPED_TRACE(spec.name);
    const DbcMessage& m = message(spec.kind);
    std::vector<can::SignalSpec> expected(can::kE2eSignals.begin(), can::kE2eSignals.end());
    for (const can::SignalSpec& s : can::kDataSignals)
      if (s.message == spec.kind) expected.push_back(s);
    ASSERT_EQ(m.signals.size(), expected.size());
    for (const can::SignalSpec& s : expected) {
      SCOPED_TRACE(s.name);
      const DbcSignal* d = m.signal(s.name);
      ASSERT_NE(d, nullptr);
      EXPECT_EQ(d->startBit, s.startBit);
      EXPECT_EQ(d->length, s.length);
      EXPECT_TRUE(d->littleEndian) << "the protocol is Intel byte order throughout";
      EXPECT_EQ(d->isSigned, s.isSigned);
      EXPECT_DOUBLE_EQ(d->factor, s.factor);
      EXPECT_DOUBLE_EQ(d->offset, s.offset);
      EXPECT_EQ(rawMin(*d), s.rawMin);
      EXPECT_EQ(rawMax(*d), s.rawMax);
      EXPECT_EQ(d->unit, s.unit);
      EXPECT_EQ(d->receivers, std::vector<std::string>{"DRIVE"});
      EXPECT_FALSE(d->comment.empty());
      if (s.invalidRaw)
        EXPECT_EQ(invalidRaw(*d), *s.invalidRaw);
      else
        EXPECT_EQ(invalidRaw(*d), INT64_MIN) << "DBC marks an invalid value the code lacks";
    }
  }
}

// Signals of a message do not share bits and stay inside the 8 bytes; the invalid raw value
// lies outside the meaningful range yet fits the field.
TEST_F(CanDbc, SignalsFitAndDoNotOverlap) {
  for (const DbcMessage& m : dbc().messages) {
    SCOPED_TRACE(m.name);
    std::uint64_t used = 0;
    for (const DbcSignal& s : m.signals) {
      SCOPED_TRACE(s.name);
      ASSERT_GE(s.startBit, 0);
      ASSERT_LE(s.startBit + s.length, 64);
      const std::uint64_t bits = (s.length == 64 ? ~0ull : ((1ull << s.length) - 1)) << s.startBit;
      EXPECT_EQ(used & bits, 0u);
      used |= bits;
      const std::int64_t lo = s.isSigned ? -(1ll << (s.length - 1)) : 0;
      const std::int64_t hi = s.isSigned ? (1ll << (s.length - 1)) - 1 : (1ll << s.length) - 1;
      EXPECT_GE(rawMin(s), lo);
      EXPECT_LE(rawMax(s), hi);
      const std::int64_t inv = invalidRaw(s);
      if (inv != INT64_MIN) {
        EXPECT_TRUE(inv >= lo && inv <= hi);
        EXPECT_TRUE(inv < rawMin(s) || inv > rawMax(s));
      }
    }
  }
}

// The reason codes of the header are the DBC's value table, name for name.
TEST_F(CanDbc, ReasonCodesMatchTheValueTable) {
  const DbcSignal* reason = message(MessageKind::kStatus).signal("Reason");
  ASSERT_NE(reason, nullptr);
  ASSERT_EQ(reason->values.size(), can::kReasonNames.size());
  for (const can::ReasonName& r : can::kReasonNames) {
    const auto it = reason->values.find(static_cast<std::int64_t>(r.reason));
    ASSERT_NE(it, reason->values.end()) << r.name;
    EXPECT_EQ(it->second, r.name);
    EXPECT_STREQ(can::reasonName(r.reason), r.name);
  }
}

// The test's field map covers each data signal exactly once.
TEST_F(CanDbc, FieldMapCoversEveryDataSignal) {
  std::size_t dataSignals = 0;
  for (const DbcMessage& m : dbc().messages) dataSignals += m.signals.size() - 3;
  EXPECT_EQ(fields().size(), dataSignals);
  for (const Field& f : fields())
    EXPECT_NE(message(f.message).signal(f.signal), nullptr) << f.signal;
}

// A physical value drawn to exercise a signal: mostly in range, some beyond it, some NaN or
// infinite, and some at the exact limits.
double drawValue(std::mt19937_64& rng, const DbcSignal& s, Expect e) {
  std::uniform_real_distribution<double> u(0, 1);
  const double pick = u(rng);
  const double lo = s.minimum;
  const double hi = s.maximum;
  const double span = hi - lo;
  switch (e) {
    case Expect::kFlag:
      return pick < 0.5 ? 0 : 1;
    case Expect::kCount:
    case Expect::kModulo:
      // Beyond the field too: saturation (counts) or wrap (sequence).
      return std::floor(u(rng) * (e == Expect::kModulo ? 4294967295.0 : 2.5 * (hi + 1)));
    default:
      break;
  }
  if (pick < 0.05) return std::nan("");
  if (pick < 0.08) return pick < 0.065 ? INFINITY : -INFINITY;
  if (pick < 0.12) return pick < 0.10 ? lo : hi;
  if (pick < 0.30) return lo - span + u(rng) * 3 * span;     // up to one span beyond each limit
  if (pick < 0.55) return (u(rng) - 0.5) * 1000 * s.factor;  // near zero, where poses live
  return lo + u(rng) * span;
}

double wrapInto(double v, double lo, double span) {
  double d = std::fmod(v - lo, span);
  if (d < 0) d += span;
  return lo + d;
}

// Production encoder -> bits read back with the DBC's start bit, length, order, sign, factor and
// offset -> the value the README promises (rounded to the factor, saturated, wrapped, invalid).
TEST_F(CanDbc, ProductionEncodingDecodesThroughTheDbc) {
  std::mt19937_64 rng(20240611);
  for (int trial = 0; trial < 3000; ++trial) {
    PoseGroup g;
    for (const Field& f : fields())
      f.set(g, drawValue(rng, *message(f.message).signal(f.signal), f.expect));
    const can::E2eHeader h{static_cast<std::uint8_t>(rng() & 15),
                           static_cast<std::uint8_t>(rng() & 15)};
    for (const can::MessageSpec& spec : can::kMessages) {
      const DbcMessage& m = message(spec.kind);
      const CanFrame frame = encodeKind(spec.kind, g, h, can::kDefaultBaseId);
      ASSERT_EQ(frame.id, m.id);
      ASSERT_EQ(frame.len, m.length);
      EXPECT_EQ(dbcExtract(frame.data, *m.signal("Counter")), h.counter);
      EXPECT_EQ(dbcExtract(frame.data, *m.signal("FrameTag")), h.frameTag);
      EXPECT_EQ(dbcExtract(frame.data, *m.signal("CRC")), dbcCrc(m, frame.data)) << m.name;
      for (const Field& f : fields()) {
        if (f.message != spec.kind) continue;
        const DbcSignal& s = *m.signal(f.signal);
        const double v = f.get(g);
        const std::int64_t raw = dbcExtract(frame.data, s);
        const double phys = dbcPhysical(s, raw);
        const bool invalid = raw == invalidRaw(s);
        const double tol = s.factor / 2 + 1e-9 * std::max(1.0, std::fabs(phys));
        SCOPED_TRACE(std::string(m.name) + "." + s.name + " = " + std::to_string(v) + " trial " +
                     std::to_string(trial));
        switch (f.expect) {
          case Expect::kFlag:
          case Expect::kCount:
            EXPECT_EQ(phys, std::clamp(v, s.minimum, s.maximum));
            break;
          case Expect::kModulo:
            EXPECT_EQ(phys, std::fmod(v, std::ldexp(1.0, s.length)));
            break;
          case Expect::kClamp:
            if (std::isnan(v)) {
              EXPECT_TRUE(invalid);
            } else {
              EXPECT_FALSE(invalid);
              EXPECT_NEAR(phys, std::clamp(v, s.minimum, s.maximum), tol);
            }
            break;
          case Expect::kMagnitude:
            if (std::isnan(v) || v < -s.factor / 2) {
              EXPECT_TRUE(invalid);
            } else {
              EXPECT_FALSE(invalid);
              EXPECT_NEAR(phys, std::clamp(std::max(v, 0.0), s.minimum, s.maximum), tol);
            }
            break;
          case Expect::kWrap: {
            if (!std::isfinite(v)) {
              EXPECT_TRUE(invalid);
              break;
            }
            ASSERT_FALSE(invalid);
            const double span = s.maximum - s.minimum + s.factor;  // 360 degrees
            EXPECT_GE(phys, s.minimum - 1e-9);
            EXPECT_LE(phys, s.maximum + 1e-9);
            // Distance around the circle, so 359.996 sent as 0 counts as 0.004 off.
            const double d = wrapInto(phys - v, -span / 2, span);
            EXPECT_LE(std::fabs(d), tol);
            break;
          }
        }
      }
    }
  }
}

// Bits built from the DBC alone (random raw values in range, the Invalid value, random reserved
// bits, the documented CRC) -> production E2E check and decoder -> raw * factor + offset.
TEST_F(CanDbc, DbcEncodingDecodesThroughProduction) {
  std::mt19937_64 rng(77);
  for (int trial = 0; trial < 3000; ++trial) {
    for (const can::MessageSpec& spec : can::kMessages) {
      const DbcMessage& m = message(spec.kind);
      CanFrame frame;
      frame.id = m.id;
      frame.len = static_cast<std::uint8_t>(m.length);
      for (auto& b : frame.data) b = static_cast<std::uint8_t>(rng());  // reserved bits random
      std::map<std::string, std::int64_t> raws;
      for (const DbcSignal& s : m.signals) {
        std::int64_t raw = std::uniform_int_distribution<std::int64_t>(rawMin(s), rawMax(s))(rng);
        if (invalidRaw(s) != INT64_MIN && rng() % 10 == 0) raw = invalidRaw(s);
        dbcInsert(frame.data, s, raw);
        raws[s.name] = raw;
      }
      frame.data[0] = dbcCrc(m, frame.data);
      raws["CRC"] = frame.data[0];

      can::E2eChecker checker;
      const can::E2eResult r = checker.check(frame);
      ASSERT_EQ(r.status, can::E2eStatus::kInitial) << m.name;
      ASSERT_EQ(r.kind, spec.kind);
      EXPECT_EQ(r.header.counter, raws["Counter"]);
      EXPECT_EQ(r.header.frameTag, raws["FrameTag"]);

      PoseGroup g;
      decodeKind(spec.kind, frame, g);
      for (const Field& f : fields()) {
        if (f.message != spec.kind) continue;
        const DbcSignal& s = *m.signal(f.signal);
        const std::int64_t raw = raws[s.name];
        SCOPED_TRACE(std::string(m.name) + "." + s.name + " raw " + std::to_string(raw));
        if (raw == invalidRaw(s))
          EXPECT_TRUE(std::isnan(f.get(g)));
        else
          EXPECT_NEAR(f.get(g), dbcPhysical(s, raw), 1e-9 * std::max(1.0, std::fabs(f.get(g))));
      }
    }
  }
}

// Moving the base ID moves every message by the same amount and nothing else; the data IDs stay,
// so the CRC of a message is the same at any base.
TEST_F(CanDbc, BaseIdShiftsEveryMessage) {
  PoseGroup g;
  g.status.valid = true;
  g.status.reason = can::Reason::kOk;
  g.xy = {1000.0, 900.0};
  for (std::uint32_t base : {0x100u, 0x680u, 0x7F9u}) {
    ASSERT_TRUE(can::isValidBaseId(base));
    for (const can::MessageSpec& spec : can::kMessages) {
      const CanFrame at = encodeKind(spec.kind, g, {3, 4}, base);
      const CanFrame ref = encodeKind(spec.kind, g, {3, 4}, can::kDefaultBaseId);
      EXPECT_EQ(at.id - base, message(spec.kind).id - can::kDefaultBaseId);
      EXPECT_TRUE(std::equal(at.data, at.data + 8, ref.data));
    }
  }
  EXPECT_FALSE(can::isValidBaseId(0x7FA));
}

}  // namespace
}  // namespace syclop::test
