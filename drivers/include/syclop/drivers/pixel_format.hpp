// The pixel formats the camera drivers accept and their 8-bit luma: one place for the layouts
// (V4L2 and libcamera both use it), free of system headers so it is tested on any machine.
#pragma once

#include <cstddef>
#include <cstdint>

#include "syclop/algo/core/image.hpp"

namespace syclop {

enum class PixelFormat : std::uint8_t {
  kGrey,    // 8-bit luma (V4L2 GREY, libcamera R8)
  kYuyv,    // packed 4:2:2, Y0 U Y1 V
  kUyvy,    // packed 4:2:2, U Y0 V Y1
  kNv12,    // Y plane, then interleaved U V at half resolution
  kNv21,    // Y plane, then interleaved V U
  kYuv420,  // Y plane, U plane, V plane (V4L2 YU12, libcamera YUV420)
  kYvu420,  // Y plane, V plane, U plane (V4L2 YV12)
};
inline constexpr int kPixelFormats = 7;

// "GREY", "YUYV", "UYVY", "NV12", "NV21", "YUV420", "YVU420".
const char* pixelFormatName(PixelFormat format);
// The format of a name as the configuration writes it (the names above, and "R8" for GREY);
// false when there is none.
bool pixelFormatFromName(const char* name, PixelFormat* format);

// A frame's layout as the driver reports it. `stride` is the bytes per line of the luma plane
// (packed formats: of the whole line), the driver's bytesperline / StreamConfiguration::stride,
// which may exceed the minimum (padding).
struct PixelLayout {
  PixelFormat format = PixelFormat::kGrey;
  int width = 0;
  int height = 0;
  int stride = 0;
};

// Bytes per line a layout needs at least: width for the planar ones, 2 x width for the packed.
int minimumStride(PixelFormat format, int width);
// Bytes of a whole frame in one buffer (chroma planes at half the luma stride, V4L2's
// single-planar layout), and of the part that holds the luma (what lumaOf() reads).
std::size_t frameBytes(const PixelLayout& layout);
std::size_t lumaBytes(const PixelLayout& layout);

// The 8-bit grey image of one frame, without allocating. Planar formats (GREY, the Y plane of
// NV12/NV21/YUV420/YVU420): a view into `data` with the driver's stride, no copy. Packed
// formats (YUYV, UYVY): the luma bytes copied into `scratch` (width x height bytes, allocated
// once by the driver), a view with stride = width. False, *out untouched, when the layout is
// inconsistent (stride below the minimum, a size below 1) or `bytes` is less than lumaBytes().
bool lumaOf(const PixelLayout& layout, const std::uint8_t* data, std::size_t bytes,
            std::uint8_t* scratch, ImageView* out);

}  // namespace syclop
