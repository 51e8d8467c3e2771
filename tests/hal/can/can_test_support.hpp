// Shared by the CAN tests: the map from DBC signals to PoseGroup fields, per-kind encode/decode,
// and a CRC written apart from the production one.
#pragma once

#include <cstdint>
#include <span>

#include "syclop/can/protocol.hpp"

namespace syclop::test {

// What the sender does to a physical value, as the DBC and README describe it.
enum class Expect {
  kFlag,       // 0 or 1
  kCount,      // integer, saturates at the DBC range
  kModulo,     // integer, low bits
  kClamp,      // NaN -> Invalid, saturates at the DBC range
  kMagnitude,  // NaN or negative -> Invalid, saturates at the DBC maximum
  kWrap,       // degrees wrapped into the DBC range; NaN and infinities -> Invalid
};

// One DBC data signal and the PoseGroup field it carries, written out by hand in the test so a
// signal wired to the wrong field in the production code shows up.
struct Field {
  can::MessageKind message;
  const char* signal;
  Expect expect;
  double (*get)(const can::PoseGroup&);
  void (*set)(can::PoseGroup&, double);
};

std::span<const Field> fields();

// The production codec for one message of a group.
CanFrame encodeKind(can::MessageKind kind, const can::PoseGroup& g, can::E2eHeader h,
                    std::uint32_t baseId);
void decodeKind(can::MessageKind kind, const CanFrame& f, can::PoseGroup& g);

// CRC-8 SAE J1850 by bit-serial polynomial division: the same function as crc8J1850, computed
// another way.
std::uint8_t referenceCrc8(std::span<const std::uint8_t> bytes);

}  // namespace syclop::test
