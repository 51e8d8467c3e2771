// 8-bit grey image files: binary PGM (P5, maxval 255) and PNG (libpng), read and written.
#pragma once

#include <cstdint>
#include <string>

#include "syclop/algo/core/image.hpp"
#include "syclop/algo/core/result.hpp"

namespace syclop {

// The size a reader expects of an image (pixels); 0 x 0 takes any size up to 16384 x 16384.
struct ImageSize {
  int width = 0;
  int height = 0;
};

// Reads a PGM or PNG, told apart by their first bytes, not by the name. A colour or 16-bit PNG
// is converted to 8-bit grey; a PGM must be P5 with maxval 255. A truncated or malformed file is
// refused with one line naming it and what is wrong, and so is a path that is not a regular
// file or is larger than the largest PGM (16384x16384), before anything is read. With an
// `expected` size, an image of another size is refused from its header, before its pixels are
// decoded.
Result<Image> readImage(const std::string& path, ImageSize expected = {});

// The image of PGM or PNG bytes, checked as readImage does; `name` stands for the file. A PNG
// whose header claims more pixels than its bytes could inflate to is refused before decoding.
Result<Image> decodeImage(const std::string& bytes, const std::string& name,
                          ImageSize expected = {});

// Writes `image` as PGM or PNG according to the extension (.pgm or .png), through
// writeFileAtomically (atomic_file.hpp): all of it or nothing, never over a non-regular file.
Status writeImage(const std::string& path, const Image& image);

// The PNG bytes of 8-bit pixels, row-major without padding: `channels` 1 (grey) or 3 (RGB);
// `name` stands for the file in the error.
Result<std::string> encodePng(const std::uint8_t* pixels, int width, int height, int channels,
                              const std::string& name);

// The PGM (P5) bytes of an image, and the image of PGM bytes; `name` stands for the file.
std::string encodePgm(const Image& image);
Result<Image> decodePgm(const std::string& bytes, const std::string& name, ImageSize expected = {});

}  // namespace syclop
