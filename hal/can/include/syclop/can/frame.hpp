// One classic CAN 2.0 frame as a plain value, shared by the protocol, the log format and drivers.
#pragma once

#include <cstdint>

namespace syclop {

// Flag bits carried in CanFrame::id. They are the bits of SocketCAN's can_id (linux/can.h), so a
// driver copies id and len to and from struct can_frame without translation.
inline constexpr std::uint32_t kCanEffFlag = 0x80000000u;  // 29-bit (extended) identifier
inline constexpr std::uint32_t kCanRtrFlag = 0x40000000u;  // remote transmission request
inline constexpr std::uint32_t kCanErrFlag = 0x20000000u;  // error frame from the controller
inline constexpr std::uint32_t kCanSffMask = 0x000007FFu;  // 11-bit identifier
inline constexpr std::uint32_t kCanEffMask = 0x1FFFFFFFu;  // 29-bit identifier
inline constexpr std::uint8_t kCanMaxLength = 8;

struct CanFrame {
  std::uint32_t id = 0;       // identifier, plus the flag bits above
  std::uint8_t len = 0;       // data bytes, 0..8; bytes past len are kept zero
  std::uint8_t data[8] = {};  // payload, byte 0 first on the wire

  friend bool operator==(const CanFrame&, const CanFrame&) = default;
};

}  // namespace syclop
