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

Status writeBaseFile(const std::string& path, std::uint64_t sensorDigest,
                     std::uint64_t landmarkDigest, const ImageBaseView& base) {
  const BaseGrid& g = base.grid;
  const BaseGrid& c = base.cells;
  if (base.entries.size() != g.positionCount() || base.slots.size() != g.positionCount() ||
      base.cellSlots.size() != c.positionCount())
    return Error{path + ": the base's arrays do not match its grids"};
  std::vector<unsigned char> header(kBaseHeaderSize, 0);
  std::memcpy(header.data(), kBaseMagic, 8);
  put<std::uint32_t>(header, 8, kBaseVersion);
  put<std::uint32_t>(header, 12, kBaseHeaderSize);
  put<std::uint64_t>(header, 16, sensorDigest);
  put<std::uint64_t>(header, 24, landmarkDigest);
  put<double>(header, 32, g.x0);
  put<double>(header, 40, g.y0);
  put<double>(header, 48, g.step);
  put<double>(header, 56, g.z);
  put<std::uint32_t>(header, 64, std::uint32_t(g.nx));
  put<std::uint32_t>(header, 68, std::uint32_t(g.ny));
  put<std::uint32_t>(header, 72, std::uint32_t(g.orientations));
  put<std::uint32_t>(header, 76, std::uint32_t(base.landmarkCount));
  put<std::uint64_t>(header, 80, g.positionCount());
  put<std::uint32_t>(header, 88, sizeof(BaseEntry16));
  put<std::uint32_t>(header, 92, kFixedBits);
  put<double>(header, 96, c.x0);
  put<double>(header, 104, c.y0);
  put<double>(header, 112, c.step);
  put<std::uint32_t>(header, 120, std::uint32_t(c.nx));
  put<std::uint32_t>(header, 124, std::uint32_t(c.ny));

  const auto bytesOf = [](auto span) {
    return std::string_view(reinterpret_cast<const char*>(span.data()), span.size_bytes());
  };
  std::array<std::string_view, 5> pieces{
      std::string_view(reinterpret_cast<const char*>(header.data()), header.size()),
      bytesOf(base.entries),
      bytesOf(base.slots),
      bytesOf(base.cellSlots),
      {}};
  uLong crc = crc32(0L, Z_NULL, 0);
  for (const std::string_view piece : pieces)
    for (std::size_t off = 0; off < piece.size();) {
      const uInt chunk = uInt(std::min<std::size_t>(piece.size() - off, 1u << 30));
      crc = crc32(crc, reinterpret_cast<const unsigned char*>(piece.data()) + off, chunk);
      off += chunk;
    }
  const std::uint32_t crcLe = std::uint32_t(crc);
  pieces[4] = std::string_view(reinterpret_cast<const char*>(&crcLe), sizeof crcLe);
  return writeFileAtomically(path, pieces);
}

namespace {

// Used slots first, increasing map indices below `landmarks`; an entry's point only in a used
// slot.
bool validSlots(const BaseSlots16& s, int landmarks, const BaseEntry16* entry) {
  const int n = s.count();
  for (int k = 0; k < kEntryPoints; ++k) {
    if (k >= n && s.id[k] != kNoLandmark) return false;
    if (k < n && (s.id[k] >= landmarks || (k > 0 && s.id[k] <= s.id[k - 1]))) return false;
    if (entry != nullptr && k >= n && isSeen(entry->p[k])) return false;
  }
  return true;
}

}  // namespace

Result<BaseFileInfo> parseBaseHeader(const unsigned char* d, std::size_t size,
                                     const std::string& name) {
  const auto bad = [&](const std::string& what) { return Error{name + ": " + what}; };
  if (size < kBaseHeaderSize + 4)
    return bad("too short for an image base (" + std::to_string(size) + " bytes)");
  if (std::memcmp(d, kBaseMagic, 8) != 0) return bad("not an image base (wrong magic)");
  const auto version = get<std::uint32_t>(d, 8);
  if (version != kBaseVersion)
    return bad("base format version " + std::to_string(version) + ", this build reads version " +
               std::to_string(kBaseVersion) + ": rebuild it with `syclop base build`");
  if (get<std::uint32_t>(d, 12) != kBaseHeaderSize) return bad("unexpected header size");
  if (get<std::uint32_t>(d, 88) != sizeof(BaseEntry16)) return bad("unexpected entry size");
  if (get<std::uint32_t>(d, 92) != kFixedBits) return bad("unexpected fixed-point format");
  BaseFileInfo info;
  info.sensorDigest = get<std::uint64_t>(d, 16);
  info.landmarkDigest = get<std::uint64_t>(d, 24);
  BaseGrid& g = info.grid;
  BaseGrid& c = info.cells;
  g.x0 = get<double>(d, 32);
  g.y0 = get<double>(d, 40);
  g.step = get<double>(d, 48);
  g.z = get<double>(d, 56);
  c.x0 = get<double>(d, 96);
  c.y0 = get<double>(d, 104);
  c.step = get<double>(d, 112);
  c.z = g.z;
  c.orientations = 1;
  const auto nx = get<std::uint32_t>(d, 64);
  const auto ny = get<std::uint32_t>(d, 68);
  const auto no = get<std::uint32_t>(d, 72);
  const auto nl = get<std::uint32_t>(d, 76);
  const auto count = get<std::uint64_t>(d, 80);
  const auto cnx = get<std::uint32_t>(d, 120);
  const auto cny = get<std::uint32_t>(d, 124);
  for (const BaseGrid* grid : {&g, &c})
    if (!std::isfinite(grid->x0) || !std::isfinite(grid->y0) || !std::isfinite(grid->z) ||
        !(grid->step > 0 && grid->step < 1e6))
      return bad("grid origin, step or height not finite/positive");
  if (nx == 0 || ny == 0 || no == 0 || nx > 100000 || ny > 100000 || no > 100000 || cnx == 0 ||
      cny == 0 || cnx > 100000 || cny > 100000)
    return bad("grid sizes out of range");
  if (nl == 0 || nl > kMaxMapLandmarks) return bad("landmark count out of range");
  if (count != std::uint64_t(nx) * ny) return bad("position count does not match the grid");
  const std::uint64_t cellCount = std::uint64_t(cnx) * cny;
  const std::uint64_t body =
      count * (sizeof(BaseEntry16) + sizeof(BaseSlots16)) + cellCount * sizeof(BaseSlots16);
  if (size != kBaseHeaderSize + body + 4)
    return bad("size " + std::to_string(size) + " bytes does not match " + std::to_string(count) +
               " positions and " + std::to_string(cellCount) + " cells (truncated or padded file)");
  g.nx = int(nx);
  g.ny = int(ny);
  g.orientations = int(no);
  c.nx = int(cnx);
  c.ny = int(cny);
  info.landmarkCount = int(nl);
  const std::uint32_t stored = get<std::uint32_t>(d, size - 4);
  if (crc32Of(d, size - 4) != stored) return bad("CRC mismatch (corrupt file)");
  const auto* entries = reinterpret_cast<const BaseEntry16*>(d + kBaseHeaderSize);
  const auto* slots = reinterpret_cast<const BaseSlots16*>(entries + count);
  const auto* cellSlots = slots + count;
  for (std::uint64_t e = 0; e < count; ++e)
    if (!isValid(entries[e]) || !validSlots(slots[e], int(nl), &entries[e]))
      return bad("position " + std::to_string(e) + " holds invalid points or landmarks");
  for (std::uint64_t e = 0; e < cellCount; ++e)
    if (!validSlots(cellSlots[e], int(nl), nullptr))
      return bad("cell " + std::to_string(e) + " holds invalid landmarks");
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
  const std::size_t n = info_.grid.positionCount();
  const auto* slots = reinterpret_cast<const BaseSlots16*>(entries + n);
  return {info_.grid,   info_.cells, info_.landmarkCount,
          {entries, n}, {slots, n},  {slots + n, info_.cells.positionCount()}};
}

}  // namespace syclop
