// Atomic replacement of an output file: a unique temporary beside it, written, fsynced, renamed.
#include "syclop/formats/atomic_file.hpp"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <optional>

namespace syclop {

namespace {

std::string errnoText(int error) {
  return std::string(" (") + std::strerror(error) + ")";
}

// What a file that may not be replaced is, for the message; nullptr for a regular file.
const char* kindOfNonRegular(mode_t mode) {
  if (S_ISREG(mode)) return nullptr;
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISLNK(mode)) return "a symbolic link";
  return "a special file";
}

// The folder that holds `path` ("." for a bare name), where the temporary must live for the
// rename to be atomic (same file system).
std::string folderOf(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string nameOf(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// 16 hex digits from the kernel's random source; with O_EXCL the name need not be secret, only
// hard to guess so that a planted name costs a retry at most.
std::string randomSuffix() {
  std::uint64_t value = 0;
  if (getrandom(&value, sizeof value, GRND_NONBLOCK) != ssize_t(sizeof value)) {
    static std::uint64_t counter = 0;
    value = (std::uint64_t(getpid()) << 32) ^ std::uint64_t(std::time(nullptr)) ^ ++counter;
  }
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(value));
  return text;
}

// An open temporary: its name and descriptor.
struct Temporary {
  std::string path;
  int fd = -1;
};

// Creates a new temporary beside `target`; `error` gets the errno of the last attempt.
std::optional<Temporary> createTemporary(const std::string& target, mode_t mode, int* error) {
  const std::string folder = folderOf(target);
  const std::string prefix = (folder == "/" ? "/" : folder + "/") + "." + nameOf(target) + ".";
  // A name taken (EEXIST: by chance or by a planted file or link) only means drawing another.
  constexpr int kAttempts = 16;
  for (int attempt = 0; attempt < kAttempts; ++attempt) {
    Temporary t;
    t.path = prefix + randomSuffix() + ".tmp";
    t.fd = ::open(t.path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, mode);
    if (t.fd >= 0) return t;
    *error = errno;
    if (errno != EEXIST) return std::nullopt;
  }
  return std::nullopt;
}

// Writes every piece in full; returns 0 or the errno of the failure.
int writeAll(int fd, std::span<const std::string_view> pieces) {
  for (const std::string_view piece : pieces) {
    std::size_t done = 0;
    while (done < piece.size()) {
      const ssize_t n = ::write(fd, piece.data() + done, piece.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) return errno;
      done += std::size_t(n);
    }
  }
  return 0;
}

// Makes the rename durable; a file system that cannot sync a folder (EINVAL) is not an error.
int syncFolder(const std::string& folder) {
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return errno;
  const int synced = ::fsync(fd) == 0 || errno == EINVAL ? 0 : errno;
  ::close(fd);
  return synced;
}

}  // namespace

Status writeFileAtomically(const std::string& path, std::span<const std::string_view> pieces) {
  if (path.empty()) return Error{"an output file name is empty"};
  // lstat, not stat: a link is refused rather than followed or silently replaced.
  struct stat existing {};
  bool replacing = false;
  mode_t mode = 0666;
  if (::lstat(path.c_str(), &existing) == 0) {
    if (const char* kind = kindOfNonRegular(existing.st_mode))
      return Error{path + ": " + kind + ", not a regular file; refusing to replace it"};
    replacing = true;
    // The permission bits only: a set-user-ID bit is not carried over to new content.
    mode = existing.st_mode & 0777;
  } else if (errno != ENOENT) {
    return Error{path + ": cannot write here" + errnoText(errno)};
  }

  int error = 0;
  std::optional<Temporary> temporary = createTemporary(path, mode, &error);
  if (!temporary)
    return Error{path + ": cannot create a file in " + folderOf(path) + errnoText(error)};
  // open() applied the umask; a replaced file gets its old bits back exactly.
  if (replacing && ::fchmod(temporary->fd, mode) != 0) error = errno;
  if (error == 0) error = writeAll(temporary->fd, pieces);
  if (error == 0 && ::fsync(temporary->fd) != 0) error = errno;
  // close() can report a deferred write error (NFS, quota).
  if (::close(temporary->fd) != 0 && error == 0) error = errno;
  if (error != 0) {
    ::unlink(temporary->path.c_str());
    return Error{path + ": write error" + errnoText(error) + "; the file is unchanged"};
  }
  if (::rename(temporary->path.c_str(), path.c_str()) != 0) {
    error = errno;
    ::unlink(temporary->path.c_str());
    return Error{path + ": cannot replace it" + errnoText(error) + "; the file is unchanged"};
  }
  if (const int synced = syncFolder(folderOf(path)); synced != 0)
    return Error{path + ": written, but its folder could not be synced to the disk" +
                 errnoText(synced)};
  return Ok{};
}

Status writeFileAtomically(const std::string& path, std::string_view bytes) {
  const std::array<std::string_view, 1> pieces{bytes};
  return writeFileAtomically(path, pieces);
}

}  // namespace syclop
