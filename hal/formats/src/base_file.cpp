// Image-base file: atomic writer, validating read-only mapping.
#include "syclop/formats/base_file.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "syclop/formats/atomic_file.hpp"

namespace syclop {

static_assert(std::endian::native == std::endian::little, "the base file is little-endian");

namespace {

template <typename T>
void put(std::vector<unsigned char>& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}
template <typename T>
T get(const unsigned char* p, std::size_t at) {
  T v;
  std::memcpy(&v, p + at, sizeof v);
  return v;
}

std::uint32_t crc32Of(const unsigned char* data, std::size_t n) {
  uLong crc = crc32(0L, Z_NULL, 0);
  while (n > 0) {  // zlib takes uInt lengths
    const uInt chunk = uInt(std::min<std::size_t>(n, 1u << 30));
    crc = crc32(crc, data, chunk);
    data += chunk;
    n -= chunk;
  }
  return std::uint32_t(crc);
}

}  // namespace

Status writeBaseFile(const std::string& path, const BaseFileInfo& info,
                     std::span<const BaseEntry16> entries) {
  if (entries.size() != info.grid.entryCount())
    return Error{path + ": " + std::to_string(entries.size()) + " entries for a grid of " +
                 std::to_string(info.grid.entryCount())};
  std::vector<unsigned char> header(kBaseHeaderSize, 0);
  std::memcpy(header.data(), kBaseMagic, 8);
  put<std::uint32_t>(header, 8, kBaseVersion);
  put<std::uint32_t>(header, 12, kBaseHeaderSize);
  put<std::uint64_t>(header, 16, info.sensorDigest);
  put<std::uint64_t>(header, 24, info.landmarkDigest);
  put<double>(header, 32, info.grid.x0);
  put<double>(header, 40, info.grid.y0);
  put<double>(header, 48, info.grid.step);
  put<double>(header, 56, info.grid.z);
  put<std::uint32_t>(header, 64, std::uint32_t(info.grid.nx));
  put<std::uint32_t>(header, 68, std::uint32_t(info.grid.ny));
  put<std::uint32_t>(header, 72, std::uint32_t(info.grid.orientations));
  put<std::uint32_t>(header, 76, std::uint32_t(info.landmarkCount));
  put<std::uint64_t>(header, 80, entries.size());
  put<std::uint32_t>(header, 88, sizeof(BaseEntry16));
  put<std::uint32_t>(header, 92, kFixedBits);

  const auto* body = reinterpret_cast<const unsigned char*>(entries.data());
  const std::size_t bodySize = entries.size_bytes();
  uLong crc = crc32(0L, Z_NULL, 0);
  crc = crc32(crc, header.data(), uInt(header.size()));
  for (std::size_t off = 0; off < bodySize;) {
    const uInt chunk = uInt(std::min<std::size_t>(bodySize - off, 1u << 30));
    crc = crc32(crc, body + off, chunk);
    off += chunk;
  }
  const std::uint32_t crcLe = std::uint32_t(crc);

  const std::array<std::string_view, 3> pieces{
      std::string_view(reinterpret_cast<const char*>(header.data()), header.size()),
      std::string_view(reinterpret_cast<const char*>(body), bodySize),
      std::string_view(reinterpret_cast<const char*>(&crcLe), sizeof crcLe)};
  return writeFileAtomically(path, pieces);
}

Result<BaseFileInfo> parseBaseHeader(const unsigned char* d, std::size_t size,
                                     const std::string& name) {
  const auto bad = [&](const std::string& what) { return Error{name + ": " + what}; };
  if (size < kBaseHeaderSize + 4)
    return bad("too short for an image base (" + std::to_string(size) + " bytes)");
  if (std::memcmp(d, kBaseMagic, 8) != 0) return bad("not an image base (wrong magic)");
  const auto version = get<std::uint32_t>(d, 8);
  if (version != kBaseVersion)
    return bad("base format version " + std::to_string(version) + ", this build reads " +
               std::to_string(kBaseVersion));
  if (get<std::uint32_t>(d, 12) != kBaseHeaderSize) return bad("unexpected header size");
  if (get<std::uint32_t>(d, 88) != sizeof(BaseEntry16)) return bad("unexpected entry size");
  if (get<std::uint32_t>(d, 92) != kFixedBits) return bad("unexpected fixed-point format");
  BaseFileInfo info;
  info.sensorDigest = get<std::uint64_t>(d, 16);
  info.landmarkDigest = get<std::uint64_t>(d, 24);
  BaseGrid& g = info.grid;
  g.x0 = get<double>(d, 32);
  g.y0 = get<double>(d, 40);
  g.step = get<double>(d, 48);
  g.z = get<double>(d, 56);
  const auto nx = get<std::uint32_t>(d, 64);
  const auto ny = get<std::uint32_t>(d, 68);
  const auto no = get<std::uint32_t>(d, 72);
  const auto nl = get<std::uint32_t>(d, 76);
  const auto count = get<std::uint64_t>(d, 80);
  if (!std::isfinite(g.x0) || !std::isfinite(g.y0) || !std::isfinite(g.z) ||
      !(g.step > 0 && g.step < 1e6))
    return bad("grid origin, step or height not finite/positive");
  if (nx == 0 || ny == 0 || no == 0 || nx > 100000 || ny > 100000 || no > 100000)
    return bad("grid sizes out of range");
  if (nl == 0 || nl > std::uint32_t(kEntryPoints)) return bad("landmark count out of range");
  if (count != std::uint64_t(nx) * ny * no) return bad("entry count does not match the grid");
  if (count > (size - kBaseHeaderSize - 4) / sizeof(BaseEntry16) ||
      size != kBaseHeaderSize + count * sizeof(BaseEntry16) + 4)
    return bad("size " + std::to_string(size) + " bytes does not match " + std::to_string(count) +
               " entries (truncated or padded file)");
  g.nx = int(nx);
  g.ny = int(ny);
  g.orientations = int(no);
  info.landmarkCount = int(nl);
  const std::uint32_t stored = get<std::uint32_t>(d, size - 4);
  if (crc32Of(d, size - 4) != stored) return bad("CRC mismatch (corrupt file)");
  const auto* entries = reinterpret_cast<const BaseEntry16*>(d + kBaseHeaderSize);
  for (std::uint64_t e = 0; e < count; ++e)
    if (!isValid(entries[e])) return bad("entry " + std::to_string(e) + " holds invalid points");
  return info;
}

Result<MappedBase> MappedBase::open(const std::string& path, std::uint64_t sensorDigest,
                                    std::uint64_t landmarkDigest) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Error{path + ": cannot open image base"};
  struct stat st {};
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return Error{path + ": not a regular file"};
  }
  MappedBase b;
  b.size_ = std::size_t(st.st_size);
  if (b.size_ > 0) {
    b.map_ = mmap(nullptr, b.size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (b.map_ == MAP_FAILED) {
      b.map_ = nullptr;
      ::close(fd);
      return Error{path + ": cannot map image base"};
    }
  }
  ::close(fd);
  auto info = parseBaseHeader(static_cast<const unsigned char*>(b.map_), b.size_, path);
  if (!info) return info.error();
  if (info->sensorDigest != sensorDigest)
    return Error{path +
                 ": built for another sensor (digest mismatch): rebuild it with "
                 "`syclop base build` for this sensor file"};
  if (info->landmarkDigest != landmarkDigest)
    return Error{path + ": built for another map (landmark digest mismatch)"};
  b.info_ = *info;
  return b;
}

MappedBase::MappedBase(MappedBase&& o) noexcept : map_(o.map_), size_(o.size_), info_(o.info_) {
  o.map_ = nullptr;
  o.size_ = 0;
}

MappedBase& MappedBase::operator=(MappedBase&& o) noexcept {
  if (this != &o) {
    if (map_ != nullptr) munmap(map_, size_);
    map_ = o.map_;
    size_ = o.size_;
    info_ = o.info_;
    o.map_ = nullptr;
    o.size_ = 0;
  }
  return *this;
}

MappedBase::~MappedBase() {
  if (map_ != nullptr) munmap(map_, size_);
}

ImageBaseView MappedBase::view() const {
  const auto* entries = reinterpret_cast<const BaseEntry16*>(
      static_cast<const unsigned char*>(map_) + kBaseHeaderSize);
  return {info_.grid, info_.landmarkCount, {entries, info_.grid.entryCount()}};
}

}  // namespace syclop
