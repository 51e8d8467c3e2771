// Fuzz target: candump log parsing. Whatever the input, parsing must not crash, and what it
// accepts must survive format -> parse unchanged.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "syclop/can/candump_log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const syclop::Result<std::vector<syclop::CandumpRecord>> log =
      syclop::parseCandumpLog(text, "fuzz");
  if (!log) return 0;
  for (const syclop::CandumpRecord& r : *log) {
    const std::string line = syclop::formatCandumpLine(r);
    if (line.empty() || line.size() > syclop::kCandumpLineMax) std::abort();
    const syclop::Result<syclop::CandumpRecord> back = syclop::parseCandumpLine(line);
    if (!back || !(*back == r)) std::abort();
  }
  return 0;
}
