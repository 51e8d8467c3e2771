// Side-effect-free parsing of numbers from text lines and arguments, shared by the host tools.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace syclop {

// One finite decimal number making up the whole of `text` (no blanks, no nan/inf).
std::optional<double> parseFinite(std::string_view text);

// The fields of `text` split on `sep`, each trimmed of blanks (empty fields kept); with
// sep == ' ' the words between runs of blanks, tabs and CRs (no empty ones).
std::vector<std::string_view> splitFields(std::string_view text, char sep);

// One decimal integer making up the whole of `text` (an optional '-', no blanks).
std::optional<long> parseInteger(std::string_view text);

// Splits `text` on `sep` (on runs of blanks and tabs when sep == ' ') into exactly out.size()
// finite numbers. On failure returns false and sets `reason` (e.g. "expected 3 numbers, got 2",
// "'abc' is not a finite number").
bool parseNumberList(std::string_view text, char sep, std::span<double> out, std::string* reason);

// `text` as a message may quote it: on one line (control characters as \xNN) and at most
// maxChars long (then ending in "..."), however the user's file spelt it.
std::string printable(std::string_view text, std::size_t maxChars = 80);

// The shortest decimal text that reads back as `v`, whole numbers below 1e15 in plain digits
// ("130", "100000", "0.5", "1e+300"), for messages that quote a number.
std::string formatNumber(double v);

}  // namespace syclop
