// Pixel format names, sizes and the luma of each format.
#include "syclop/drivers/pixel_format.hpp"

#include <cstring>

namespace syclop {

namespace {

bool isPacked(PixelFormat format) {
  return format == PixelFormat::kYuyv || format == PixelFormat::kUyvy;
}

// Byte of the first luma sample in a packed 4:2:2 pair (Y0 U Y1 V or U Y0 V Y1).
int packedLumaOffset(PixelFormat format) {
  return format == PixelFormat::kUyvy ? 1 : 0;
}

}  // namespace

const char* pixelFormatName(PixelFormat format) {
  switch (format) {
    case PixelFormat::kGrey:
      return "GREY";
    case PixelFormat::kYuyv:
      return "YUYV";
    case PixelFormat::kUyvy:
      return "UYVY";
    case PixelFormat::kNv12:
      return "NV12";
    case PixelFormat::kNv21:
      return "NV21";
    case PixelFormat::kYuv420:
      return "YUV420";
    case PixelFormat::kYvu420:
      return "YVU420";
  }
  return "?";
}

bool pixelFormatFromName(const char* name, PixelFormat* format) {
  if (std::strcmp(name, "R8") == 0) {
    *format = PixelFormat::kGrey;
    return true;
  }
  for (int i = 0; i < kPixelFormats; ++i) {
    const PixelFormat candidate = PixelFormat(i);
    if (std::strcmp(name, pixelFormatName(candidate)) == 0) {
      *format = candidate;
      return true;
    }
  }
  return false;
}

int minimumStride(PixelFormat format, int width) {
  return isPacked(format) ? 2 * width : width;
}

std::size_t lumaBytes(const PixelLayout& layout) {
  if (layout.width < 1 || layout.height < 1) return 0;
  // The last line needs only its pixels, not its padding: a driver may end the buffer there.
  const std::size_t lastLine = std::size_t(minimumStride(layout.format, layout.width));
  return std::size_t(layout.stride) * std::size_t(layout.height - 1) + lastLine;
}

std::size_t frameBytes(const PixelLayout& layout) {
  const std::size_t plane = std::size_t(layout.stride) * std::size_t(layout.height);
  switch (layout.format) {
    case PixelFormat::kGrey:
    case PixelFormat::kYuyv:
    case PixelFormat::kUyvy:
      return plane;
    case PixelFormat::kNv12:
    case PixelFormat::kNv21:
    case PixelFormat::kYuv420:
    case PixelFormat::kYvu420:
      // Chroma at half resolution both ways: one interleaved plane of stride x height / 2, or
      // two of stride / 2 x height / 2; either way half the luma plane.
      return plane + plane / 2;
  }
  return plane;
}

bool lumaOf(const PixelLayout& layout, const std::uint8_t* data, std::size_t bytes,
            std::uint8_t* scratch, ImageView* out) {
  if (layout.width < 1 || layout.height < 1 ||
      layout.stride < minimumStride(layout.format, layout.width))
    return false;
  if (data == nullptr || bytes < lumaBytes(layout)) return false;
  if (!isPacked(layout.format)) {
    *out = ImageView{data, layout.width, layout.height, layout.stride};
    return true;
  }
  if (scratch == nullptr) return false;
  const int offset = packedLumaOffset(layout.format);
  for (int j = 0; j < layout.height; ++j) {
    const std::uint8_t* source = data + std::size_t(j) * std::size_t(layout.stride) + offset;
    std::uint8_t* target = scratch + std::size_t(j) * std::size_t(layout.width);
    for (int i = 0; i < layout.width; ++i) target[i] = source[2 * i];
  }
  *out = ImageView{scratch, layout.width, layout.height, layout.width};
  return true;
}

}  // namespace syclop
