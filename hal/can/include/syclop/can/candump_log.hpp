// The can-utils log format ("candump -l", replayed by canplayer): one frame per line,
// "(1700000000.123456) can0 681#0102030405060708". Formatting and parsing have no side effects.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "syclop/algo/core/result.hpp"
#include "syclop/can/frame.hpp"

namespace syclop {

struct CandumpRecord {
  std::uint64_t timeUs = 0;  // reception time, microseconds since the Unix epoch
  std::string interface;     // e.g. "can0"
  CanFrame frame;

  friend bool operator==(const CandumpRecord&, const CandumpRecord&) = default;
};

// A bound on the lines formatCandumpLine writes, without newline: 14-digit seconds (the most a
// 64-bit microsecond count holds), a 15-character interface name (Linux's limit), an extended ID
// and 8 data bytes make 65 characters.
inline constexpr std::size_t kCandumpLineMax = 72;

// Writes one log line, without newline or terminator, into `out` and returns its length; returns 0
// (and writes nothing useful) when `out` is too short or the record cannot be written faithfully:
// empty interface, one longer than 15 characters or holding a blank or '#', len > 8, a standard
// ID above 0x7FF. No heap: a firmware log sink can call it with a stack buffer.
// Written as candump does: seconds zero-padded to 10 digits, 6 digits of microseconds, standard
// IDs as 3 and extended / error IDs as 8 upper-case hex digits, data in upper-case hex, remote
// frames as "R" (or "R<len>" when len is not 0).
std::size_t formatCandumpLine(std::uint64_t timeUs, std::string_view interface,
                              const CanFrame& frame, std::span<char> out);

// The same into a string; empty when the record cannot be written.
std::string formatCandumpLine(const CandumpRecord& record);

// Parses one line (no newline). Accepts what candump -l writes: blanks between the three fields
// (candump pads interface names to equal width), an optional trailing direction field "R" or "T",
// upper- or lower-case hex, remote and error frames. Refuses CAN FD frames ("##"), a data length
// above 8, and anything else; the error says what is wrong (no location: see parseCandumpLog).
Result<CandumpRecord> parseCandumpLine(std::string_view line);

// Parses a whole log. Empty lines and lines starting with '#' are skipped; "\r\n" endings are
// accepted. The first bad line fails the whole log, as "<name>:<line>: <what is wrong>".
Result<std::vector<CandumpRecord>> parseCandumpLog(std::string_view text, std::string_view name);

// Reads and parses a log file; `path` names it in errors.
Result<std::vector<CandumpRecord>> loadCandumpLog(const std::string& path);

}  // namespace syclop
