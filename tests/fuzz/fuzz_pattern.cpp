// Fuzz target: the calibration pattern file (TOML). A refusal is one line naming the file; an
// accepted pattern passes the pattern's own validation again, has columns and rows within the
// documented range (so no count or corner index of it can overflow int), and a reference
// square on one of its faces.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_contract.hpp"
#include "syclop/formats/pattern_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using syclop::fuzz::require;
  const auto pattern =
      syclop::fuzz::acceptedOrRefused(data, size, "fuzz", syclop::parsePatternFile);
  if (!pattern) return 0;
  require(!syclop::validatePattern(*pattern));
  require(pattern->columns >= syclop::kMinPatternSquares);
  require(pattern->columns <= syclop::kMaxPatternSquares);
  require(pattern->rows >= syclop::kMinPatternSquares);
  require(pattern->rows <= syclop::kMaxPatternSquares);
  require(pattern->referenceFace >= 0 &&
          std::size_t(pattern->referenceFace) < pattern->faces.size());
  return 0;
}
