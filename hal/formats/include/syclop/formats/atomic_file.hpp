// Writing a file so that a failure never leaves half a file behind: the content goes to
// PATH.tmp, which is flushed to the disk and renamed over PATH; on any failure the temporary is
// removed and PATH keeps what it held.
#pragma once

#include <cstdio>
#include <functional>
#include <string>

#include "syclop/algo/core/result.hpp"

namespace syclop {

// `write` puts the content into the open stream and returns false when it could not;
// `failure` is what the error then says after the temporary's name.
Status writeFileAtomically(const std::string& path, const std::function<bool(std::FILE*)>& write,
                           const char* failure = "write error");
Status writeFileAtomically(const std::string& path, const std::string& bytes);

}  // namespace syclop
