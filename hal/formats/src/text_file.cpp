// Whole-file reads and word lines for the start-up text formats.
#include "syclop/formats/text_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace syclop {

Result<std::string> readTextFile(const std::string& path, const char* what, std::size_t maxBytes) {
  // Non-blocking, so that a FIFO named by mistake is refused below rather than waited on.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return Error{path + ": cannot open " + what + " (" + std::strerror(errno) + ")"};
  struct stat st {};
  std::string bytes;
  std::string failure;
  if (::fstat(fd, &st) != 0) {
    failure = std::string("cannot stat it (") + std::strerror(errno) + ")";
  } else if (!S_ISREG(st.st_mode)) {
    failure = std::string("not a regular file (a ") + what + " must be one)";
  } else if (std::size_t(st.st_size) > maxBytes) {
    failure = std::to_string(st.st_size) + " bytes, more than the " + std::to_string(maxBytes) +
              " a " + what + " may have";
  } else {
    bytes.resize(std::size_t(st.st_size));
    std::size_t got = 0;
    while (got < bytes.size()) {
      const ssize_t n = ::read(fd, bytes.data() + got, bytes.size() - got);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        failure = n == 0 ? "read error (shorter than its size: changed while read)"
                         : std::string("read error (") + std::strerror(errno) + ")";
        break;
      }
      got += std::size_t(n);
    }
  }
  ::close(fd);
  if (!failure.empty()) return Error{path + ": " + failure};
  return bytes;
}

std::string joinWords(const std::vector<std::string_view>& words) {
  std::string s;
  for (size_t i = 0; i < words.size(); ++i) {
    if (i > 0) s += ' ';
    s += words[i];
  }
  return s;
}

}  // namespace syclop
