// PGM (P5) by hand and PNG through libpng's simplified API, which reports errors as text
// instead of longjmp-ing through C++ frames.
#include "syclop/formats/image_io.hpp"

#include <png.h>

#include <cctype>
#include <cstdio>
#include <cstring>
#include <optional>

#include "syclop/formats/atomic_file.hpp"
#include "syclop/formats/text_file.hpp"

namespace syclop {

namespace {

constexpr int kMaxSide = 16384;
// The largest image file read: a PGM of the largest size and a generous header.
constexpr std::size_t kMaxImageFileBytes = std::size_t(kMaxSide) * kMaxSide + 4096;
// Deflate cannot compress better than about 1032:1 (RFC 1951: a 258-byte match costs at least
// 2 bits), so a PNG whose header claims more pixel rows than its bytes can hold is refused
// before any pixel buffer is allocated.
constexpr double kMaxDeflateRatio = 1032;
constexpr unsigned char kPngSignature[8] = {137, 80, 78, 71, 13, 10, 26, 10};

bool isSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

// Why an image of width x height (from its header) is not the one the caller expects, if so.
std::optional<std::string> sizeMismatch(long width, long height, ImageSize expected) {
  if (expected.width <= 0 || (width == expected.width && height == expected.height))
    return std::nullopt;
  return std::to_string(width) + "x" + std::to_string(height) + ", expected " +
         std::to_string(expected.width) + "x" + std::to_string(expected.height);
}

bool endsWith(const std::string& s, const char* suffix) {
  const size_t n = std::strlen(suffix);
  if (s.size() < n) return false;
  for (size_t i = 0; i < n; ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - n + i])) != suffix[i]) return false;
  return true;
}

Result<Image> decodePng(const std::string& bytes, const std::string& name, ImageSize expected) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&png, bytes.data(), bytes.size()))
    return Error{name + ": bad PNG: " + png.message};
  if (png.width < 1 || png.height < 1 || png.width > kMaxSide || png.height > kMaxSide) {
    const std::string size = std::to_string(png.width) + "x" + std::to_string(png.height);
    png_image_free(&png);
    return Error{name + ": PNG size " + size + " out of range (1.." + std::to_string(kMaxSide) +
                 ")"};
  }
  if (const auto mismatch = sizeMismatch(png.width, png.height, expected)) {
    png_image_free(&png);
    return Error{name + ": PNG is " + *mismatch};
  }
  // The smallest the inflated rows can be: one bit per pixel and a filter byte per row.
  const double leastRowBytes = double(png.width) / 8 + 1;
  const double leastImageBytes = leastRowBytes * double(png.height);
  if (leastImageBytes > kMaxDeflateRatio * double(bytes.size())) {
    const std::string size = std::to_string(png.width) + "x" + std::to_string(png.height);
    png_image_free(&png);
    return Error{name + ": PNG header says " + size + " but its " + std::to_string(bytes.size()) +
                 " bytes cannot hold that many pixels (truncated or forged file)"};
  }
  png.format = PNG_FORMAT_GRAY;
  Image img(int(png.width), int(png.height));
  if (!png_image_finish_read(&png, nullptr, img.data(), png_int_32(png.width), nullptr))
    return Error{name + ": bad PNG: " + png.message};
  return img;
}

}  // namespace

std::string encodePgm(const Image& image) {
  std::string out =
      "P5\n" + std::to_string(image.width()) + " " + std::to_string(image.height()) + "\n255\n";
  out.append(reinterpret_cast<const char*>(image.data()),
             size_t(image.width()) * size_t(image.height()));
  return out;
}

Result<Image> decodePgm(const std::string& bytes, const std::string& name, ImageSize expected) {
  if (bytes.size() < 2 || bytes[0] != 'P' || bytes[1] != '5')
    return Error{name + ": not a binary PGM (P5)"};
  // Header: three decimal fields separated by blanks and '#' comments, then one blank.
  size_t pos = 2;
  long fields[3];
  for (long& f : fields) {
    for (;;) {
      while (pos < bytes.size() && isSpace(bytes[pos])) ++pos;
      if (pos < bytes.size() && bytes[pos] == '#') {
        while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
        continue;
      }
      break;
    }
    const size_t start = pos;
    f = 0;
    while (pos < bytes.size() && bytes[pos] >= '0' && bytes[pos] <= '9' && pos - start < 9)
      f = f * 10 + (bytes[pos++] - '0');
    if (pos == start || pos >= bytes.size() || !isSpace(bytes[pos]))
      return Error{name + ": bad PGM header (expected width, height and maxval)"};
  }
  ++pos;  // the single blank after maxval
  const long w = fields[0];
  const long h = fields[1];
  const long maxval = fields[2];
  if (w < 1 || h < 1 || w > kMaxSide || h > kMaxSide)
    return Error{name + ": PGM size " + std::to_string(w) + "x" + std::to_string(h) +
                 " out of range (1.." + std::to_string(kMaxSide) + ")"};
  if (const auto mismatch = sizeMismatch(w, h, expected))
    return Error{name + ": PGM is " + *mismatch};
  if (maxval != 255)
    return Error{name + ": PGM maxval " + std::to_string(maxval) +
                 " not supported (8-bit images only, maxval 255)"};
  const size_t need = size_t(w) * size_t(h);
  const size_t have = bytes.size() - pos;
  if (have < need)
    return Error{name + ": truncated PGM (" + std::to_string(have) + " of " + std::to_string(need) +
                 " pixel bytes)"};
  Image img{int(w), int(h)};
  std::memcpy(img.data(), bytes.data() + pos, need);
  return img;
}

Result<Image> decodeImage(const std::string& bytes, const std::string& name, ImageSize expected) {
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), kPngSignature, 8) == 0)
    return decodePng(bytes, name, expected);
  if (bytes.size() >= 2 && bytes[0] == 'P' && bytes[1] == '5')
    return decodePgm(bytes, name, expected);
  return Error{name + ": not a PGM (P5) or PNG image"};
}

Result<Image> readImage(const std::string& path, ImageSize expected) {
  Result<std::string> bytes = readTextFile(path, "image file", kMaxImageFileBytes);
  if (!bytes) return bytes.error();
  return decodeImage(*bytes, path, expected);
}

Result<std::string> encodePng(const std::uint8_t* pixels, int width, int height, int channels,
                              const std::string& name) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = png_uint_32(width);
  png.height = png_uint_32(height);
  png.format = channels == 3 ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
  const png_int_32 rowBytes = png_int_32(width) * channels;
  // The first call gives the size, the second writes into a buffer of that size.
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, pixels, rowBytes, nullptr))
    return Error{name + ": cannot encode PNG: " + png.message};
  std::string bytes(size, '\0');
  if (!png_image_write_to_memory(&png, bytes.data(), &size, 0, pixels, rowBytes, nullptr))
    return Error{name + ": cannot encode PNG: " + png.message};
  bytes.resize(size);
  return bytes;
}

Status writeImage(const std::string& path, const Image& image) {
  if (endsWith(path, ".pgm")) return writeFileAtomically(path, encodePgm(image));
  if (!endsWith(path, ".png"))
    return Error{path + ": unknown image format (the name must end in .pgm or .png)"};
  auto bytes = encodePng(image.data(), image.width(), image.height(), 1, path);
  if (!bytes) return bytes.error();
  return writeFileAtomically(path, *bytes);
}

}  // namespace syclop
