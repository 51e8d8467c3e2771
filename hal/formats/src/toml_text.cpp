// TOML parse errors and value positions for the messages of every TOML file reader.
#include "syclop/formats/toml_text.hpp"

#include <sstream>

#include "syclop/formats/text_parse.hpp"

namespace syclop {

Result<toml::table> parseToml(const std::string& text, const std::string& name) {
  try {
    return toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    return Error{name + ":" + std::to_string(e.source().begin.line) +
                 ": TOML syntax error: " + printable(e.description(), 200)};
  }
}

double tomlNumber(const toml::node& node) {
  if (const toml::value<std::int64_t>* integer = node.as_integer())
    return static_cast<double>(integer->get());
  return node.as_floating_point()->get();
}

std::string tomlWhere(const std::string& name, const toml::node& node) {
  const auto line = node.source().begin.line;
  return line > 0 ? name + ":" + std::to_string(line) : name;
}

std::string tomlSource(const std::string& text, const toml::node& node) {
  const toml::source_region& src = node.source();
  if (src.begin.line > 0 && src.begin.line == src.end.line && src.end.column > src.begin.column) {
    std::size_t pos = 0;  // start of the value's line
    for (toml::source_index line = 1; line < src.begin.line && pos != std::string::npos; ++line) {
      pos = text.find('\n', pos);
      if (pos != std::string::npos) ++pos;
    }
    if (pos != std::string::npos && pos + src.end.column - 1 <= text.size())
      return text.substr(pos + src.begin.column - 1, src.end.column - src.begin.column);
  }
  std::ostringstream s;
  node.visit([&s](const auto& v) { s << v; });
  return s.str();
}

}  // namespace syclop
