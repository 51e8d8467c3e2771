// The small text files read at start-up (maps, sensors, patterns): the whole file, and its lines
// as words for the line-oriented formats (OBJ, MTL, floor plans).
#pragma once

#include <cstddef>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "syclop/algo/core/result.hpp"
#include "syclop/formats/text_parse.hpp"

namespace syclop {

// Larger start-up files than this are refused (a map's OBJ scene is the largest: 2 MB for
// paper-lab).
inline constexpr std::size_t kMaxTextFileBytes = std::size_t(256) << 20;

// The file's bytes; `what` names it in the error ("PATH: cannot open WHAT (errno text)",
// "PATH: read error (...)"). A path that is not a regular file (a folder, a device such as
// /dev/zero, a FIFO) or is larger than maxBytes is refused, before anything is read.
Result<std::string> readTextFile(const std::string& path, const char* what,
                                 std::size_t maxBytes = kMaxTextFileBytes);

// The words of a line joined by single blanks, for messages that quote the line.
std::string joinWords(const std::vector<std::string_view>& words);

// Calls f(lineNumber, words) for every line of `text` that has words once a comment (from '#'
// on) is dropped; line numbers count from 1. Stops at the first error f returns and returns it.
template <typename F>
std::optional<Error> forEachWordLine(const std::string& text, F&& f) {
  std::istringstream in(text);
  int n = 0;
  for (std::string line; std::getline(in, line);) {
    ++n;
    std::string_view content(line);
    content = content.substr(0, content.find('#'));
    const std::vector<std::string_view> words = splitFields(content, ' ');
    if (words.empty()) continue;
    if (std::optional<Error> e = f(n, words)) return e;
  }
  return std::nullopt;
}

}  // namespace syclop
