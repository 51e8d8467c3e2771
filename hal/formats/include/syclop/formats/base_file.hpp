// The image-base file flashed to the robot: versioned little-endian header, fixed-size entries,
// CRC-32; written atomically by the host tool and mapped read-only by the firmware.
#pragma once

#include <cstdint>
#include <string>

#include "syclop/algo/core/result.hpp"
#include "syclop/algo/matching/image_base.hpp"

namespace syclop {

// Layout, all little-endian:
//   0   char[8] magic "SYCLBASE"      8  u32 version (2)      12 u32 header size (128)
//   16  u64 sensor digest             24 u64 landmark digest
//   32  f64 x0   40 f64 y0   48 f64 step   56 f64 z (mm): the grid of positions
//   64  u32 nx   68 u32 ny   72 u32 orientations searched   76 u32 map landmarks (<= 4096)
//   80  u64 positions (nx ny)   88 u32 entry size (64)   92 u32 fixed bits (4)
//   96  f64 cell x0   104 f64 cell y0   112 f64 cell step   120 u32 cell nx   124 u32 cell ny
//   128 entries: positions x 64 bytes, each 16 (int16 u, int16 v) in Q12.4 pixels at rz = 0,
//       slot for slot with the position's landmarks, not-seen slots (-16384, -16384)
//       (hausdorff.hpp)
//   then the positions' landmarks: positions x 16 u16 map indices, used slots first in
//       increasing order, 0xFFFF for an unused one
//   then the cells' landmarks: cell nx x cell ny x 16 u16, the same way
//   end u32 CRC-32 (IEEE, as zlib computes it) of every byte before it
// Version 1 (every position at every orientation, at most 16 landmarks) is refused: rebuild.
inline constexpr char kBaseMagic[8] = {'S', 'Y', 'C', 'L', 'B', 'A', 'S', 'E'};
inline constexpr std::uint32_t kBaseVersion = 2;
inline constexpr std::size_t kBaseHeaderSize = 128;

struct BaseFileInfo {
  BaseGrid grid;
  BaseGrid cells;
  int landmarkCount = 0;
  std::uint64_t sensorDigest = 0;
  std::uint64_t landmarkDigest = 0;
};

// Writes header, entries and CRC to a temporary file and renames it over `path`: a reader never
// sees a partial base.
Status writeBaseFile(const std::string& path, std::uint64_t sensorDigest,
                     std::uint64_t landmarkDigest, const ImageBaseView& base);

// A base file mapped read-only and checked: size, magic, version, layout, CRC, every entry, and
// the digests of the sensor and landmarks it must belong to. Owns the mapping.
class MappedBase {
 public:
  static Result<MappedBase> open(const std::string& path, std::uint64_t sensorDigest,
                                 std::uint64_t landmarkDigest);
  MappedBase(MappedBase&& o) noexcept;
  MappedBase& operator=(MappedBase&& o) noexcept;
  MappedBase(const MappedBase&) = delete;
  MappedBase& operator=(const MappedBase&) = delete;
  ~MappedBase();

  const BaseFileInfo& info() const { return info_; }
  ImageBaseView view() const;

 private:
  MappedBase() = default;
  void* map_ = nullptr;
  std::size_t size_ = 0;
  BaseFileInfo info_;
};

// Checks a base held in memory the same way (used by open(), and by tests and fuzzing).
Result<BaseFileInfo> parseBaseHeader(const unsigned char* data, std::size_t size,
                                     const std::string& name);

}  // namespace syclop
