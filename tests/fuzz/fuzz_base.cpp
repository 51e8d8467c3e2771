// Fuzz target: the image-base file's checks (parseBaseHeader, what MappedBase::open runs on the
// mapping). The first input byte is a switch: when odd, the last 4 bytes of the rest are
// replaced by its right CRC-32, so that the fuzzer gets past the CRC to the entry checks. A
// refusal is one line naming the file; an accepted base has a grid in range whose entries fill
// the file exactly, and every entry point is seen within the Q12.4 square or not seen.
#include <zlib.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "fuzz_contract.hpp"
#include "syclop/formats/base_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using syclop::fuzz::require;
  if (size == 0) return 0;
  std::vector<unsigned char> file(data + 1, data + size);
  const bool fixCrc = (data[0] & 1) != 0;
  if (fixCrc && file.size() >= 4) {
    const std::size_t body = file.size() - 4;
    const std::uint32_t crc = std::uint32_t(crc32(crc32(0L, Z_NULL, 0), file.data(), uInt(body)));
    std::memcpy(file.data() + body, &crc, 4);
  }
  const syclop::Result<syclop::BaseFileInfo> info =
      syclop::parseBaseHeader(file.data(), file.size(), "fuzz");
  if (!info) {
    syclop::fuzz::requireOneLineError(info.error(), "fuzz");
    return 0;
  }
  const syclop::BaseGrid& grid = info->grid;
  require(grid.nx >= 1 && grid.ny >= 1 && grid.orientations >= 1);
  require(std::isfinite(grid.x0) && std::isfinite(grid.y0) && std::isfinite(grid.z));
  require(grid.step > 0 && std::isfinite(grid.step));
  require(info->landmarkCount >= 1 && info->landmarkCount <= syclop::kEntryPoints);
  const std::size_t entries = grid.entryCount();
  require(file.size() == syclop::kBaseHeaderSize + entries * sizeof(syclop::BaseEntry16) + 4);
  const auto* entry =
      reinterpret_cast<const syclop::BaseEntry16*>(file.data() + syclop::kBaseHeaderSize);
  for (std::size_t e = 0; e < entries; ++e) {
    for (const syclop::Point16 q : entry[e].p) {
      const bool notSeen = q.x == syclop::kNotSeenCoord && q.y == syclop::kNotSeenCoord;
      const bool inSquare =
          q.x >= 0 && q.x <= syclop::kCoordMax && q.y >= 0 && q.y <= syclop::kCoordMax;
      require(notSeen || inSquare);
    }
  }
  return 0;
}
