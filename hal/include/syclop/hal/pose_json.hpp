// The UDP stream's message: one PoseReport as one line of strict JSON (no NaN or Infinity: null
// instead), formatted into the caller's buffer without heap, since the loop sends one per frame.
// The fields and their units are documented in board/README.md ("UDP pose stream").
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "syclop/hal/pose_output.hpp"

namespace syclop {

// The longest line formatPoseJson() writes (newline included), whatever the report holds
// (tests/app/syclopd/test_outputs.cpp bounds it): a datagram of this size is never fragmented on
// Ethernet (1500 bytes less the IPv6 and UDP headers). A valid pose's line is about 760 bytes.
inline constexpr std::size_t kPoseJsonMax = 1452;

// Writes the line for `report`, the `reportSeq`-th report since start-up (0-based; a gap tells
// the receiver a datagram was lost), ending in '\n'. Returns its length, or 0 when `out` is too
// small for it (then nothing in `out` is to be sent). Never allocates.
std::size_t formatPoseJson(const PoseReport& report, std::uint64_t reportSeq, std::span<char> out);

}  // namespace syclop
