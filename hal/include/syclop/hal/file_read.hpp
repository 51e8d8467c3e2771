// Reading a whole file that a program was given: a regular file of bounded size, so that a
// device, a FIFO or /dev/zero named by mistake is refused instead of read for ever.
#pragma once

#include <cstddef>
#include <string>

#include "syclop/hal/result.hpp"

namespace syclop {

// The bytes of `path`; refused with one line naming it when it is not a regular file, is larger
// than maxBytes, or cannot be read. `what` says what the file is for ("scene file", ...).
Result<std::string> readWholeFile(const std::string& path, const char* what, std::size_t maxBytes);

}  // namespace syclop
