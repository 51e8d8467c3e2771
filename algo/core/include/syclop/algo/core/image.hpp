// 8-bit grey images (pixel (i, j) centred at (u, v) = (i, j), SPEC §2) and views on them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace syclop {

// A borrowed, row-major 8-bit image; `stride` is in bytes (>= width).
struct ImageView {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int stride = 0;

  std::uint8_t at(int i, int j) const { return data[j * stride + i]; }
  const std::uint8_t* row(int j) const { return data + j * stride; }
};

// An owned 8-bit image, allocated once (at start-up on the firmware's side).
class Image {
 public:
  Image() = default;
  Image(int width, int height, std::uint8_t fill = 0)
      : width_(width), height_(height), pixels_(std::size_t(width) * std::size_t(height), fill) {}

  int width() const { return width_; }
  int height() const { return height_; }
  std::uint8_t* data() { return pixels_.data(); }
  const std::uint8_t* data() const { return pixels_.data(); }
  std::uint8_t& at(int i, int j) { return pixels_[std::size_t(j) * width_ + i]; }
  std::uint8_t at(int i, int j) const { return pixels_[std::size_t(j) * width_ + i]; }
  ImageView view() const { return {pixels_.data(), width_, height_, width_}; }

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<std::uint8_t> pixels_;
};

}  // namespace syclop
