// Writing and reading can-utils log lines (candump -l / canplayer), strictly.
#include "syclop/can/candump_log.hpp"

#include "syclop/formats/text_file.hpp"

namespace syclop {

namespace {

constexpr std::size_t kMaxInterfaceName = 15;  // IFNAMSIZ - 1
constexpr char kHexDigits[] = "0123456789ABCDEF";

// Appends to a fixed buffer; remembers overflow instead of checking at every call.
class LineWriter {
 public:
  explicit LineWriter(std::span<char> out) : out_(out) {}

  void put(char c) {
    if (n_ < out_.size())
      out_[n_] = c;
    else
      overflow_ = true;
    ++n_;
  }
  void put(std::string_view s) {
    for (char c : s) put(c);
  }
  // `digits` hex digits of v, most significant first.
  void hex(std::uint64_t v, int digits) {
    for (int i = digits - 1; i >= 0; --i) put(kHexDigits[(v >> (4 * i)) & 0xF]);
  }
  // Decimal, zero-padded to at least `width` digits.
  void decimal(std::uint64_t v, int width) {
    char tmp[20];
    int len = 0;
    do {
      tmp[len++] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v != 0);
    for (int i = len; i < width; ++i) put('0');
    while (len > 0) put(tmp[--len]);
  }
  std::size_t finish() const { return overflow_ ? 0 : n_; }

 private:
  std::span<char> out_;
  std::size_t n_ = 0;
  bool overflow_ = false;
};

bool isBlank(char c) {
  return c == ' ' || c == '\t';
}

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool isDigit(char c) {
  return c >= '0' && c <= '9';
}

// A character as the error message shows it: printable ones quoted, others as a hex code.
std::string show(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (u >= 0x20 && u < 0x7F) return std::string("'") + c + "'";
  std::string s = "byte 0x";
  s += kHexDigits[u >> 4];
  s += kHexDigits[u & 0xF];
  return s;
}

bool interfaceNameOk(std::string_view name) {
  if (name.empty() || name.size() > kMaxInterfaceName) return false;
  for (char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u >= 0x7F || c == '#') return false;
  }
  return true;
}

// "(<sec>.<usec>)": candump always writes 6 digits of microseconds.
Result<std::uint64_t> parseTimestamp(std::string_view t) {
  if (t.empty() || t.front() != '(') return Error{"expected '(' opening the timestamp"};
  std::size_t i = 1;
  std::uint64_t sec = 0;
  constexpr std::uint64_t kMaxSec = UINT64_MAX / 1000000;
  const std::size_t secStart = i;
  while (i < t.size() && isDigit(t[i])) {
    const std::uint64_t d = static_cast<std::uint64_t>(t[i] - '0');
    if (sec > (kMaxSec - d) / 10) return Error{"timestamp seconds out of range"};
    sec = sec * 10 + d;
    ++i;
  }
  if (i == secStart) return Error{"expected the seconds of the timestamp after '('"};
  if (i >= t.size() || t[i] != '.') return Error{"expected '.' after the timestamp seconds"};
  ++i;
  std::uint64_t usec = 0;
  const std::size_t usecStart = i;
  while (i < t.size() && isDigit(t[i])) usec = usec * 10 + static_cast<std::uint64_t>(t[i++] - '0');
  if (i - usecStart != 6) return Error{"expected 6 digits of microseconds in the timestamp"};
  if (i >= t.size() || t[i] != ')') return Error{"expected ')' closing the timestamp"};
  if (sec * 1000000 > UINT64_MAX - usec) return Error{"timestamp seconds out of range"};
  if (i + 1 != t.size()) return Error{"expected a blank after the timestamp"};
  return sec * 1000000 + usec;
}

// "<id>#<data>" or "<id>#R[<len>]" as can-utils writes it.
Result<CanFrame> parseFrame(std::string_view s) {
  CanFrame f;
  const std::size_t hash = s.find('#');
  if (hash == std::string_view::npos) return Error{"expected '#' between CAN ID and data"};
  const std::string_view idText = s.substr(0, hash);
  if (idText.size() != 3 && idText.size() != 8)
    return Error{"CAN ID must have 3 (standard) or 8 (extended) hex digits, got " +
                 std::to_string(idText.size())};
  std::uint64_t id = 0;
  for (char c : idText) {
    const int v = hexValue(c);
    if (v < 0) return Error{show(c) + " is not a hex digit in the CAN ID"};
    id = id * 16 + static_cast<std::uint64_t>(v);
  }
  if (idText.size() == 3) {
    if (id > kCanSffMask) return Error{"standard CAN ID 0x" + std::string(idText) + " above 0x7FF"};
    f.id = static_cast<std::uint32_t>(id);
  } else if (id & kCanErrFlag) {
    // can-utils writes error frames as 8 digits with the error flag in the ID.
    if (id & (kCanEffFlag | kCanRtrFlag))
      return Error{"error frame ID 0x" + std::string(idText) + " has flag bits set"};
    f.id = static_cast<std::uint32_t>(id);
  } else {
    if (id > kCanEffMask)
      return Error{"extended CAN ID 0x" + std::string(idText) + " above 0x1FFFFFFF"};
    f.id = static_cast<std::uint32_t>(id) | kCanEffFlag;
  }

  std::string_view data = s.substr(hash + 1);
  if (!data.empty() && data.front() == '#')
    return Error{"CAN FD frames (\"##\") are not supported"};
  if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) {
    if (f.id & kCanErrFlag) return Error{"an error frame cannot be a remote frame"};
    f.id |= kCanRtrFlag;
    data.remove_prefix(1);
    if (data.size() > 1 || (data.size() == 1 && (data[0] < '0' || data[0] > '8')))
      return Error{"remote frame length must be one digit 0..8, got '" + std::string(data) + "'"};
    if (data.size() == 1) f.len = static_cast<std::uint8_t>(data[0] - '0');
    return f;
  }
  if (data.size() % 2 != 0) return Error{"odd number of hex digits in the data"};
  if (data.size() > 2 * kCanMaxLength)
    return Error{std::to_string(data.size() / 2) + " data bytes, classic CAN carries at most 8"};
  for (std::size_t i = 0; i < data.size(); i += 2) {
    const int hi = hexValue(data[i]);
    const int lo = hexValue(data[i + 1]);
    if (hi < 0) return Error{show(data[i]) + " is not a hex digit in the data"};
    if (lo < 0) return Error{show(data[i + 1]) + " is not a hex digit in the data"};
    f.data[i / 2] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  f.len = static_cast<std::uint8_t>(data.size() / 2);
  return f;
}

// Splits on runs of blanks.
std::vector<std::string_view> fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && isBlank(line[i])) ++i;
    std::size_t j = i;
    while (j < line.size() && !isBlank(line[j])) ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

}  // namespace

std::size_t formatCandumpLine(std::uint64_t timeUs, std::string_view interface,
                              const CanFrame& frame, std::span<char> out) {
  if (!interfaceNameOk(interface) || frame.len > kCanMaxLength) return 0;
  LineWriter w(out);
  w.put('(');
  w.decimal(timeUs / 1000000, 10);
  w.put('.');
  w.decimal(timeUs % 1000000, 6);
  w.put(") ");
  w.put(interface);
  w.put(' ');
  if (frame.id & kCanErrFlag) {
    w.hex(frame.id & (kCanErrFlag | kCanEffMask), 8);
  } else if (frame.id & kCanEffFlag) {
    w.hex(frame.id & kCanEffMask, 8);
  } else {
    // Bits above 0x7FF in a standard frame would be dropped by the log; refuse instead.
    if ((frame.id & ~(kCanRtrFlag)) > kCanSffMask) return 0;
    w.hex(frame.id & kCanSffMask, 3);
  }
  w.put('#');
  if ((frame.id & kCanRtrFlag) && !(frame.id & kCanErrFlag)) {
    w.put('R');
    if (frame.len != 0) w.put(static_cast<char>('0' + frame.len));
  } else {
    for (int i = 0; i < frame.len; ++i) w.hex(frame.data[i], 2);
  }
  return w.finish();
}

std::string formatCandumpLine(const CandumpRecord& record) {
  char buf[kCandumpLineMax];
  const std::size_t n = formatCandumpLine(record.timeUs, record.interface, record.frame, buf);
  return std::string(buf, n);
}

Result<CandumpRecord> parseCandumpLine(std::string_view line) {
  const std::vector<std::string_view> f = fields(line);
  if (f.size() < 3)
    return Error{"expected '(<seconds>.<microseconds>) <interface> <id>#<data>', got " +
                 std::to_string(f.size()) + " field" + (f.size() == 1 ? "" : "s")};
  if (f.size() >= 4) {
    // One optional direction field ("R" received, "T" transmitted), then nothing.
    const bool direction = f[3] == "R" || f[3] == "T";
    if (!direction || f.size() > 4)
      return Error{"unexpected text after the frame: '" + std::string(f[direction ? 4 : 3]) + "'"};
  }
  if (f[0].data() != line.data()) return Error{"blank before the timestamp"};

  CandumpRecord r;
  Result<std::uint64_t> t = parseTimestamp(f[0]);
  if (!t) return t.error();
  r.timeUs = *t;
  if (!interfaceNameOk(f[1]))
    return Error{"interface name '" + std::string(f[1]) + "' is not 1..15 printable characters"};
  r.interface = std::string(f[1]);
  Result<CanFrame> frame = parseFrame(f[2]);
  if (!frame) return frame.error();
  r.frame = *frame;
  return r;
}

Result<std::vector<CandumpRecord>> parseCandumpLog(std::string_view text, std::string_view name) {
  std::vector<CandumpRecord> out;
  std::size_t lineNo = 0;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty() || line.front() == '#') continue;
    Result<CandumpRecord> r = parseCandumpLine(line);
    if (!r)
      return Error{std::string(name) + ":" + std::to_string(lineNo) + ": " + r.error().message};
    out.push_back(std::move(*r));
  }
  return out;
}

Result<std::vector<CandumpRecord>> loadCandumpLog(const std::string& path) {
  // Regular files only, bounded: a folder, /dev/zero or a FIFO named by mistake is refused
  // rather than read forever.
  Result<std::string> text = readTextFile(path, "CAN log");
  if (!text) return text.error();
  return parseCandumpLog(*text, path);
}

}  // namespace syclop
