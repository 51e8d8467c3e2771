#include "syclop/formats/atomic_file.hpp"

#include <unistd.h>

namespace syclop {

Status writeFileAtomically(const std::string& path, const std::function<bool(std::FILE*)>& write,
                           const char* failure) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) return Error{tmp + ": cannot create file"};
  const bool ok = write(f) && std::fflush(f) == 0 && fsync(fileno(f)) == 0;
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    return Error{tmp + ": " + failure};
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return Error{path + ": cannot replace file"};
  }
  return Ok{};
}

Status writeFileAtomically(const std::string& path, const std::string& bytes) {
  return writeFileAtomically(path, [&](std::FILE* f) {
    return std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  });
}

}  // namespace syclop
