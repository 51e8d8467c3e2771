// The luma of every pixel format the drivers accept, from hand-built buffers with known values,
// padded lines (odd strides) and short buffers.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "syclop/drivers/pixel_format.hpp"

namespace syclop {
namespace {

// The luma value every test frame has at (i, j): distinct per pixel within a small frame.
std::uint8_t lumaAt(int i, int j) {
  return std::uint8_t(16 + 7 * i + 31 * j);
}

// A frame of `format` whose luma is lumaAt(), chroma bytes 0x80 / 0x40 (never a luma value of a
// small frame: a conversion that takes a chroma byte is seen), padding bytes 0xEE.
std::vector<std::uint8_t> buildFrame(const PixelLayout& layout) {
  std::vector<std::uint8_t> buffer(frameBytes(layout), 0xEE);
  const std::size_t stride = std::size_t(layout.stride);
  if (layout.format == PixelFormat::kYuyv || layout.format == PixelFormat::kUyvy) {
    const int lumaOffset = layout.format == PixelFormat::kUyvy ? 1 : 0;
    for (int j = 0; j < layout.height; ++j)
      for (int i = 0; i < layout.width; ++i) {
        std::uint8_t* pair = buffer.data() + j * stride + std::size_t(2 * i);
        pair[lumaOffset] = lumaAt(i, j);
        pair[1 - lumaOffset] = i % 2 == 0 ? 0x80 : 0x40;  // U or V
      }
    return buffer;
  }
  for (int j = 0; j < layout.height; ++j)
    for (int i = 0; i < layout.width; ++i) buffer[j * stride + std::size_t(i)] = lumaAt(i, j);
  const std::size_t plane = stride * std::size_t(layout.height);
  for (std::size_t k = plane; k < buffer.size(); ++k) buffer[k] = k % 2 == 0 ? 0x80 : 0x40;
  return buffer;
}

void expectLuma(const ImageView& image, const PixelLayout& layout) {
  ASSERT_EQ(image.width, layout.width);
  ASSERT_EQ(image.height, layout.height);
  for (int j = 0; j < layout.height; ++j)
    for (int i = 0; i < layout.width; ++i)
      ASSERT_EQ(image.at(i, j), lumaAt(i, j))
          << pixelFormatName(layout.format) << " pixel (" << i << ", " << j << ")";
}

class EveryFormat : public testing::TestWithParam<PixelFormat> {};

// Each format at a width that is not a multiple of 4 and a stride padded by an odd number of
// bytes: the luma comes out exactly, padding and chroma never.
TEST_P(EveryFormat, LumaIsExactWithPaddedLines) {
  const PixelFormat format = GetParam();
  const int width = 6;
  const int height = 5;
  for (const int padding : {0, 3, 17}) {
    const PixelLayout layout{format, width, height, minimumStride(format, width) + padding};
    const std::vector<std::uint8_t> buffer = buildFrame(layout);
    std::vector<std::uint8_t> scratch(std::size_t(width * height), 0);
    ImageView image;
    ASSERT_TRUE(lumaOf(layout, buffer.data(), buffer.size(), scratch.data(), &image))
        << pixelFormatName(format) << " padding " << padding;
    expectLuma(image, layout);
  }
}

// A buffer one byte short of the luma it must hold is refused (a truncated frame), the view left
// as it was; a buffer ending right after the last line's pixels (no padding after them) is not.
TEST_P(EveryFormat, ShortBufferIsRefused) {
  const PixelFormat format = GetParam();
  const PixelLayout layout{format, 8, 4, minimumStride(format, 8) + 5};
  const std::vector<std::uint8_t> buffer = buildFrame(layout);
  std::vector<std::uint8_t> scratch(8 * 4, 0);
  ImageView image;
  EXPECT_FALSE(lumaOf(layout, buffer.data(), lumaBytes(layout) - 1, scratch.data(), &image));
  EXPECT_EQ(image.data, nullptr);
  EXPECT_TRUE(lumaOf(layout, buffer.data(), lumaBytes(layout), scratch.data(), &image));
  expectLuma(image, layout);
}

// A stride below the line's pixels is a driver answer that cannot be right.
TEST_P(EveryFormat, StrideBelowTheLineIsRefused) {
  const PixelFormat format = GetParam();
  const PixelLayout layout{format, 8, 4, minimumStride(format, 8) - 1};
  std::vector<std::uint8_t> buffer(256, 0);
  std::vector<std::uint8_t> scratch(8 * 4, 0);
  ImageView image;
  EXPECT_FALSE(lumaOf(layout, buffer.data(), buffer.size(), scratch.data(), &image));
}

// Every name round-trips, "R8" is libcamera's GREY, and an unknown name is refused.
TEST_P(EveryFormat, NameRoundTrips) {
  PixelFormat parsed = PixelFormat::kGrey;
  ASSERT_TRUE(pixelFormatFromName(pixelFormatName(GetParam()), &parsed));
  EXPECT_EQ(parsed, GetParam());
}

INSTANTIATE_TEST_SUITE_P(PixelFormats, EveryFormat,
                         testing::Values(PixelFormat::kGrey, PixelFormat::kYuyv, PixelFormat::kUyvy,
                                         PixelFormat::kNv12, PixelFormat::kNv21,
                                         PixelFormat::kYuv420, PixelFormat::kYvu420),
                         [](const testing::TestParamInfo<PixelFormat>& info) {
                           return std::string(pixelFormatName(info.param));
                         });

TEST(PixelFormat, NamesOutsideTheListAreRefused) {
  PixelFormat parsed = PixelFormat::kNv12;
  EXPECT_TRUE(pixelFormatFromName("R8", &parsed));
  EXPECT_EQ(parsed, PixelFormat::kGrey);
  EXPECT_FALSE(pixelFormatFromName("MJPG", &parsed));
  EXPECT_FALSE(pixelFormatFromName("grey", &parsed));
  EXPECT_FALSE(pixelFormatFromName("auto", &parsed));
}

// Planar formats are read in place (no copy: the view is the driver's buffer with its stride);
// packed ones land in the scratch image with stride = width.
TEST(PixelFormat, PlanarInPlacePackedIntoScratch) {
  const PixelLayout planar{PixelFormat::kNv12, 6, 4, 9};
  const std::vector<std::uint8_t> planarBuffer = buildFrame(planar);
  std::vector<std::uint8_t> scratch(6 * 4, 0);
  ImageView image;
  ASSERT_TRUE(lumaOf(planar, planarBuffer.data(), planarBuffer.size(), scratch.data(), &image));
  EXPECT_EQ(image.data, planarBuffer.data());
  EXPECT_EQ(image.stride, 9);

  const PixelLayout packed{PixelFormat::kYuyv, 6, 4, 15};
  const std::vector<std::uint8_t> packedBuffer = buildFrame(packed);
  ASSERT_TRUE(lumaOf(packed, packedBuffer.data(), packedBuffer.size(), scratch.data(), &image));
  EXPECT_EQ(image.data, scratch.data());
  EXPECT_EQ(image.stride, 6);
}

// The whole frame's bytes: 4:2:0 formats carry half a luma plane of chroma, 4:2:2 packed none
// beyond their doubled lines.
TEST(PixelFormat, FrameBytesFollowTheStride) {
  EXPECT_EQ(frameBytes({PixelFormat::kGrey, 768, 576, 800}), 800u * 576u);
  EXPECT_EQ(frameBytes({PixelFormat::kYuyv, 768, 576, 1536}), 1536u * 576u);
  EXPECT_EQ(frameBytes({PixelFormat::kNv12, 768, 576, 768}), 768u * 576u * 3u / 2u);
  EXPECT_EQ(frameBytes({PixelFormat::kYuv420, 768, 576, 832}), 832u * 576u * 3u / 2u);
  EXPECT_EQ(lumaBytes({PixelFormat::kGrey, 768, 576, 800}), 800u * 575u + 768u);
}

}  // namespace
}  // namespace syclop
