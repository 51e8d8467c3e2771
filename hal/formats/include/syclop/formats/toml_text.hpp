// TOML text as the tools and the firmware read it (toml++): the parse, and the two things every
// error message of a TOML file needs, where a value is and what the user wrote there.
#pragma once

#include <toml++/toml.h>

#include <string>

#include "syclop/algo/core/result.hpp"

namespace syclop {

// The root table of `text`; a syntax error comes back as "NAME:LINE: TOML syntax error: ...".
Result<toml::table> parseToml(const std::string& text, const std::string& name);

// "NAME:LINE" of a node, or NAME where toml++ knows no line.
std::string tomlWhere(const std::string& name, const toml::node& node);

// A value as written in `text` (so a message quotes the user's own text), or as toml++ prints
// it where the source position is not usable.
std::string tomlSource(const std::string& text, const toml::node& node);

}  // namespace syclop
