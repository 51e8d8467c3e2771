// Fuzz target: the image-base file's checks (parseBaseHeader, what MappedBase::open runs on the
// mapping). The first input byte is a switch: when odd, the last 4 bytes of the rest are
// replaced by its right CRC-32, so that the fuzzer gets past the CRC to the entry checks. A
// refusal is one line naming the file; an accepted base has grids in range whose positions and
// cells fill the file exactly, every entry point is seen within the Q12.4 square (in a used
// slot) or not seen, and every slot names a landmark of the map, in increasing order.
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
  const syclop::BaseGrid& cells = info->cells;
  for (const syclop::BaseGrid* g : {&grid, &cells}) {
    require(g->nx >= 1 && g->ny >= 1 && g->orientations >= 1);
    require(std::isfinite(g->x0) && std::isfinite(g->y0) && std::isfinite(g->z));
    require(g->step > 0 && std::isfinite(g->step));
  }
  require(info->landmarkCount >= 1 && std::size_t(info->landmarkCount) <= syclop::kMaxMapLandmarks);
  const std::size_t positions = grid.positionCount();
  const std::size_t cellCount = cells.positionCount();
  require(file.size() ==
          syclop::kBaseHeaderSize +
              positions * (sizeof(syclop::BaseEntry16) + sizeof(syclop::BaseSlots16)) +
              cellCount * sizeof(syclop::BaseSlots16) + 4);
  const auto* entry =
      reinterpret_cast<const syclop::BaseEntry16*>(file.data() + syclop::kBaseHeaderSize);
  const auto* slots = reinterpret_cast<const syclop::BaseSlots16*>(entry + positions);
  for (std::size_t e = 0; e < positions; ++e) {
    const int used = slots[e].count();
    for (int k = 0; k < syclop::kEntryPoints; ++k) {
      const syclop::Point16 q = entry[e].p[std::size_t(k)];
      const bool notSeen = q.x == syclop::kNotSeenCoord && q.y == syclop::kNotSeenCoord;
      const bool inSquare =
          q.x >= 0 && q.x <= syclop::kCoordMax && q.y >= 0 && q.y <= syclop::kCoordMax;
      require(notSeen || (inSquare && k < used));
    }
  }
  for (std::size_t e = 0; e < positions + cellCount; ++e) {
    const syclop::BaseSlots16& s = slots[e];
    for (int k = 0; k < s.count(); ++k)
      require(s.id[std::size_t(k)] < info->landmarkCount &&
              (k == 0 || s.id[std::size_t(k)] > s.id[std::size_t(k - 1)]));
  }
  return 0;
}
