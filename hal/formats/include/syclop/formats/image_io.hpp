// 8-bit grey image files: binary PGM (P5, maxval 255) and PNG (libpng), read and written.
#pragma once

#include <string>

#include "syclop/algo/core/image.hpp"
#include "syclop/algo/core/result.hpp"

namespace syclop {

// Reads a PGM or PNG, told apart by their first bytes, not by the name. A colour or 16-bit PNG
// is converted to 8-bit grey; a PGM must be P5 with maxval 255. A truncated or malformed file is
// refused with one line naming it and what is wrong.
Result<Image> readImage(const std::string& path);

// Writes `image` as PGM or PNG according to the extension (.pgm or .png), through a temporary
// file renamed into place, so that a failed write never leaves a half file behind.
Status writeImage(const std::string& path, const Image& image);

// The PGM (P5) bytes of an image, and the image of PGM bytes; `name` stands for the file.
std::string encodePgm(const Image& image);
Result<Image> decodePgm(const std::string& bytes, const std::string& name);

}  // namespace syclop
