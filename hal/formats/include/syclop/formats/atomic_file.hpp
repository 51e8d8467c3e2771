// The one way the programs write an output file: the whole content or nothing, never through a
// link planted beside the target, never over something that is not a regular file.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "syclop/algo/core/result.hpp"

namespace syclop {

// Replaces the file `path` with `pieces` written one after the other:
// - refused before anything is created when `path` exists and is not a regular file (a folder,
//   a device node such as /dev/null, a FIFO, a socket, a symbolic link);
// - the content goes to a new hidden temporary ".NAME.XXXXXXXXXXXXXXXX.tmp" in the target's
//   folder, opened with O_CREAT|O_EXCL|O_NOFOLLOW (a file or link already there is never
//   opened: another name is drawn), written, fsynced, renamed over `path`, and the folder is
//   fsynced so that the rename survives a power cut;
// - on any failure the temporary is removed and `path` keeps what it held; the error names
//   `path` (not the temporary) and gives the system's reason, e.g.
//   "out/table4.csv: write error (No space left on device); the file is unchanged".
// A replaced file keeps its permission bits; a new one gets 0666 less the umask.
Status writeFileAtomically(const std::string& path, std::span<const std::string_view> pieces);
Status writeFileAtomically(const std::string& path, std::string_view bytes);

}  // namespace syclop
