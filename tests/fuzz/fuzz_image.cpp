// Fuzz target: image decoding (binary PGM and PNG, told apart by their first bytes). A refusal
// is one line naming the file; an accepted image has a size within 1..16384 on each side whose
// pixels its bytes could really hold (a forged PNG header must not make the decoder allocate
// what the file cannot fill), and its PGM encoding decodes back to the same pixels.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "fuzz_contract.hpp"
#include "syclop/formats/image_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using syclop::fuzz::require;
  const auto decode = [](const std::string& bytes, const std::string& name) {
    return syclop::decodeImage(bytes, name);
  };
  const auto image = syclop::fuzz::acceptedOrRefused(data, size, "fuzz", decode);
  if (!image) return 0;
  const int width = image->width();
  const int height = image->height();
  require(width >= 1 && width <= 16384 && height >= 1 && height <= 16384);
  // Deflate's best ratio (about 1032:1) over one bit a pixel bounds what a PNG can hold.
  const double pixels = double(width) * double(height);
  require(pixels <= 8 * 1032 * double(size));
  const syclop::Result<syclop::Image> again = syclop::decodePgm(syclop::encodePgm(*image), "again");
  require(again.ok() && again->width() == width && again->height() == height);
  require(std::memcmp(again->data(), image->data(), std::size_t(width) * std::size_t(height)) == 0);
  return 0;
}
