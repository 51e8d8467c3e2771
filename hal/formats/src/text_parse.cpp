// Number parsing for command-line arguments and stdin lines.
#include "syclop/formats/text_parse.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <vector>

namespace syclop {

std::optional<double> parseFinite(std::string_view text) {
  if (text.empty()) return std::nullopt;
  if (text.front() == '+') text.remove_prefix(1);  // from_chars refuses a leading '+'
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v))
    return std::nullopt;
  return v;
}

std::optional<long> parseInteger(std::string_view text) {
  long v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return v;
}

namespace {

bool isBlank(char c) {
  return c == ' ' || c == '\t' || c == '\r';
}

}  // namespace

std::vector<std::string_view> splitFields(std::string_view text, char sep) {
  std::vector<std::string_view> fields;
  if (sep == ' ') {
    size_t i = 0;
    while (i < text.size()) {
      while (i < text.size() && isBlank(text[i])) ++i;
      size_t j = i;
      while (j < text.size() && !isBlank(text[j])) ++j;
      if (j > i) fields.push_back(text.substr(i, j - i));
      i = j;
    }
    return fields;
  }
  size_t start = 0;
  for (;;) {
    const size_t pos = text.find(sep, start);
    std::string_view f = text.substr(start, pos == std::string_view::npos ? pos : pos - start);
    while (!f.empty() && isBlank(f.front())) f.remove_prefix(1);
    while (!f.empty() && isBlank(f.back())) f.remove_suffix(1);
    fields.push_back(f);
    if (pos == std::string_view::npos) return fields;
    start = pos + 1;
  }
}

bool parseNumberList(std::string_view text, char sep, std::span<double> out, std::string* reason) {
  const std::vector<std::string_view> fields = splitFields(text, sep);
  if (fields.size() != out.size()) {
    *reason =
        "expected " + std::to_string(out.size()) + " numbers, got " + std::to_string(fields.size());
    return false;
  }
  for (size_t i = 0; i < fields.size(); ++i) {
    const std::optional<double> v = parseFinite(fields[i]);
    if (!v) {
      *reason = "'" + std::string(fields[i]) + "' is not a finite number";
      return false;
    }
    out[i] = *v;
  }
  return true;
}

std::string printable(std::string_view text, std::size_t maxChars) {
  std::string out;
  for (const char c : text.substr(0, maxChars)) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte != 0x7f) {
      out += c;
      continue;
    }
    char escaped[8];
    std::snprintf(escaped, sizeof escaped, "\\x%02x", byte);
    out += escaped;
  }
  if (text.size() > maxChars) out += "...";
  return out;
}

std::string formatNumber(double v) {
  char buf[32];
  // Whole numbers in plain digits (to_chars' shortest form of 100000 is 1e+05).
  if (std::abs(v) < 1e15 && v == std::trunc(v)) return std::to_string(static_cast<long long>(v));
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, end) : std::string("?");
}

}  // namespace syclop
