// A reader for the part of the DBC language board/can/syclop.dbc uses, written apart from the
// production codec so the tests compare two independent readings of the protocol.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "syclop/algo/core/result.hpp"

namespace syclop::test {

struct DbcSignal {
  std::string name;
  int startBit = 0;
  int length = 0;
  bool littleEndian = true;  // "@1" (Intel); "@0" is Motorola
  bool isSigned = false;     // "-"
  double factor = 1;
  double offset = 0;
  double minimum = 0;
  double maximum = 0;
  std::string unit;
  std::vector<std::string> receivers;
  std::string comment;
  std::map<std::int64_t, std::string> values;  // VAL_ table: raw value -> name
};

struct DbcMessage {
  std::uint32_t id = 0;
  std::string name;
  int length = 0;
  std::string sender;
  std::vector<DbcSignal> signals;
  std::string comment;
  std::map<std::string, std::string> attributes;  // BA_ ... BO_ <id>: name -> value as written

  const DbcSignal* signal(std::string_view name) const;
};

struct Dbc {
  std::string version;
  std::vector<std::string> nodes;
  std::vector<DbcMessage> messages;
  std::string comment;
  std::map<std::string, std::string> attributes;  // network attributes, strings unquoted

  const DbcMessage* message(std::string_view name) const;
};

// Parses DBC text. Errors are "line <n>: <what>"; statements the reader does not know fail
// instead of being skipped, so a construct the checks would miss cannot slip into the file.
Result<Dbc> parseDbc(std::string_view text);
Result<Dbc> loadDbc(const std::string& path);

// Raw value of a signal as the DBC defines it: the bits from the start bit up (Intel), two's
// complement when signed. Only Intel signals are supported (the tests assert that).
std::int64_t dbcExtract(const std::uint8_t (&data)[8], const DbcSignal& s);
void dbcInsert(std::uint8_t (&data)[8], const DbcSignal& s, std::int64_t raw);
inline double dbcPhysical(const DbcSignal& s, std::int64_t raw) {
  return static_cast<double>(raw) * s.factor + s.offset;
}

}  // namespace syclop::test
