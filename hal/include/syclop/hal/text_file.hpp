// The small text files read at start-up (maps, sensors, patterns): the whole file, and its lines
// as words for the line-oriented formats (OBJ, MTL, floor plans).
#pragma once

#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "syclop/hal/result.hpp"
#include "syclop/hal/text_parse.hpp"

namespace syclop {

// The file's bytes; `what` names it in the error ("PATH: cannot open WHAT", "PATH: read error").
Result<std::string> readTextFile(const std::string& path, const char* what);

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
