// TOML text as the tools and the firmware read it (toml++): the parse, and the two things every
// error message of a TOML file needs, where a value is and what the user wrote there.
#pragma once

#include <toml++/toml.h>

#include <string>

#include "syclop/algo/core/result.hpp"

namespace syclop {

// The root table of `text`; a syntax error comes back as "NAME:LINE: TOML syntax error: ...".
Result<toml::table> parseToml(const std::string& text, const std::string& name);

// The value of a number node (is_number(): an integer or a float) as a double. toml++'s own
// value<double>() gives nothing for an integer beyond 2^53, which no double holds exactly; here
// it rounds to the nearest double, and the range checks that follow refuse it.
double tomlNumber(const toml::node& node);

// "NAME:LINE" of a node, or NAME where toml++ knows no line.
std::string tomlWhere(const std::string& name, const toml::node& node);

// A value as written in `text` (so a message quotes the user's own text), or as toml++ prints
// it where the source position is not usable.
std::string tomlSource(const std::string& text, const toml::node& node);

}  // namespace syclop
