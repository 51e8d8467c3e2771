// Tokenizer and statement parser for the DBC subset of board/can/syclop.dbc.
#include "dbc_reader.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fstream>
#include <sstream>

namespace syclop::test {

namespace {

enum class Tok { kIdent, kNumber, kString, kPunct, kEnd };

struct Token {
  Tok kind = Tok::kEnd;
  std::string text;
  int line = 0;
};

// Numbers take a sign only when a digit follows, so "@1+" and "@1-" stay a digit and a sign
// character while "[-180|...]" reads as a negative number.
Result<std::vector<Token>> tokenize(std::string_view s) {
  std::vector<Token> out;
  int line = 1;
  std::size_t i = 0;
  auto isIdentStart = [](char c) {
    return std::isalpha(static_cast<unsigned char>(c)) || c == '_';
  };
  auto isIdent = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  auto isDigit = [](char c) { return c >= '0' && c <= '9'; };
  while (i < s.size()) {
    const char c = s[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (c == ' ' || c == '\t' || c == '\r') {
      ++i;
    } else if (c == '"') {
      const int startLine = line;
      std::string text;
      ++i;
      while (i < s.size() && s[i] != '"') {
        if (s[i] == '\\' && i + 1 < s.size()) ++i;
        if (s[i] == '\n') ++line;
        text += s[i++];
      }
      if (i >= s.size())
        return Error{"line " + std::to_string(startLine) + ": unterminated string"};
      ++i;
      out.push_back({Tok::kString, text, startLine});
    } else if (isIdentStart(c)) {
      std::size_t j = i;
      while (j < s.size() && isIdent(s[j])) ++j;
      out.push_back({Tok::kIdent, std::string(s.substr(i, j - i)), line});
      i = j;
    } else if (isDigit(c) || ((c == '-' || c == '+') && i + 1 < s.size() && isDigit(s[i + 1]) &&
                              !(out.size() > 0 && out.back().text == "@"))) {
      std::size_t j = i + 1;
      while (j < s.size() &&
             (isDigit(s[j]) || s[j] == '.' || s[j] == 'e' || s[j] == 'E' ||
              ((s[j] == '-' || s[j] == '+') && (s[j - 1] == 'e' || s[j - 1] == 'E'))))
        ++j;
      out.push_back({Tok::kNumber, std::string(s.substr(i, j - i)), line});
      i = j;
    } else if (std::string_view(":|@()[],;+-").find(c) != std::string_view::npos) {
      out.push_back({Tok::kPunct, std::string(1, c), line});
      ++i;
    } else {
      return Error{"line " + std::to_string(line) + ": unexpected character '" + c + "'"};
    }
  }
  out.push_back({Tok::kEnd, "", line});
  return out;
}

class Parser {
 public:
  explicit Parser(std::vector<Token> toks) : t_(std::move(toks)) {}

  Result<Dbc> run() {
    Dbc dbc;
    while (peek().kind != Tok::kEnd) {
      const Token& k = peek();
      if (k.kind != Tok::kIdent) return fail("expected a keyword, got '" + k.text + "'");
      Status st = statement(dbc);
      if (!st) return st.error();
    }
    return dbc;
  }

 private:
  const Token& peek(std::size_t ahead = 0) const { return t_[std::min(p_ + ahead, t_.size() - 1)]; }
  const Token& next() {
    const Token& t = t_[p_];
    if (p_ + 1 < t_.size()) ++p_;
    return t;
  }
  Error fail(const std::string& what) const {
    return Error{"line " + std::to_string(peek().line) + ": " + what};
  }
  bool accept(std::string_view text) {
    if (peek().kind == Tok::kEnd || peek().text != text || peek().kind == Tok::kString)
      return false;
    next();
    return true;
  }
  Status expect(std::string_view text) {
    if (!accept(text))
      return fail("expected '" + std::string(text) + "', got '" + peek().text + "'");
    return Ok{};
  }
  Result<std::string> ident() {
    if (peek().kind != Tok::kIdent) return fail("expected a name, got '" + peek().text + "'");
    return next().text;
  }
  Result<std::string> string() {
    if (peek().kind != Tok::kString) return fail("expected a string, got '" + peek().text + "'");
    return next().text;
  }
  Result<double> number() {
    if (peek().kind != Tok::kNumber) return fail("expected a number, got '" + peek().text + "'");
    const std::string text = next().text;
    double v = 0;
    const char* b = text.data() + (text[0] == '+' ? 1 : 0);
    const auto [end, ec] = std::from_chars(b, text.data() + text.size(), v);
    if (ec != std::errc() || end != text.data() + text.size())
      return Error{"line " + std::to_string(t_[p_ - 1].line) + ": bad number '" + text + "'"};
    return v;
  }
  Result<std::int64_t> integer() {
    Result<double> v = number();
    if (!v) return v.error();
    if (*v != static_cast<double>(static_cast<std::int64_t>(*v)))
      return fail("expected an integer, got " + std::to_string(*v));
    return static_cast<std::int64_t>(*v);
  }
  Status skipTo(std::string_view end) {
    while (peek().kind != Tok::kEnd && !(peek().kind == Tok::kPunct && peek().text == end)) next();
    return expect(end);
  }
  DbcMessage* messageById(Dbc& dbc, std::int64_t id) {
    for (DbcMessage& m : dbc.messages)
      if (m.id == id) return &m;
    return nullptr;
  }
  Result<DbcSignal*> signalRef(Dbc& dbc) {
    Result<std::int64_t> id = integer();
    if (!id) return id.error();
    Result<std::string> name = ident();
    if (!name) return name.error();
    DbcMessage* m = messageById(dbc, *id);
    if (m == nullptr) return fail("no message with ID " + std::to_string(*id));
    for (DbcSignal& s : m->signals)
      if (s.name == *name) return &s;
    return fail("message " + m->name + " has no signal " + *name);
  }

  Status statement(Dbc& dbc) {
    const Token kw = next();
    const std::string& k = kw.text;
    if (k == "VERSION") {
      Result<std::string> v = string();
      if (!v) return v.error();
      dbc.version = *v;
      return Ok{};
    }
    if (k == "NS_") {
      // The list of new symbols names keywords itself; it ends where BS_ begins.
      Status st = expect(":");
      if (!st) return st;
      while (peek().kind == Tok::kIdent && peek().text != "BS_") next();
      return Ok{};
    }
    if (k == "BS_") {
      Status st = expect(":");
      if (!st) return st;
      if (peek().kind == Tok::kNumber) return fail("bit timing in BS_ is not supported");
      return Ok{};
    }
    if (k == "BU_") {
      Status st = expect(":");
      if (!st) return st;
      while (peek().kind == Tok::kIdent && peek().line == kw.line) dbc.nodes.push_back(next().text);
      return Ok{};
    }
    if (k == "BO_") return message(dbc);
    if (k == "SG_") {
      if (dbc.messages.empty()) return fail("SG_ outside a message");
      return signal(dbc.messages.back());
    }
    if (k == "CM_") return comment(dbc);
    if (k == "BA_DEF_" || k == "BA_DEF_DEF_") return skipTo(";");
    if (k == "BA_") return attribute(dbc);
    if (k == "VAL_") return valueTable(dbc);
    return Error{"line " + std::to_string(kw.line) + ": unsupported statement '" + k + "'"};
  }

  Status message(Dbc& dbc) {
    DbcMessage m;
    Result<std::int64_t> id = integer();
    if (!id) return id.error();
    m.id = static_cast<std::uint32_t>(*id);
    Result<std::string> name = ident();
    if (!name) return name.error();
    m.name = *name;
    Status st = expect(":");
    if (!st) return st;
    Result<std::int64_t> len = integer();
    if (!len) return len.error();
    m.length = static_cast<int>(*len);
    Result<std::string> sender = ident();
    if (!sender) return sender.error();
    m.sender = *sender;
    dbc.messages.push_back(std::move(m));
    return Ok{};
  }

  // SG_ <name> [<mux>] : <start>|<len>@<order><sign> (<factor>,<offset>) [<min>|<max>] "<unit>"
  //     <receiver>{,<receiver>}
  Status signal(DbcMessage& m) {
    DbcSignal s;
    const int line = peek().line;
    Result<std::string> name = ident();
    if (!name) return name.error();
    s.name = *name;
    if (peek().kind == Tok::kIdent) return fail("multiplexed signals are not supported");
    Status st = expect(":");
    if (!st) return st;
    Result<std::int64_t> start = integer();
    if (!start) return start.error();
    if (!(st = expect("|"))) return st;
    Result<std::int64_t> len = integer();
    if (!len) return len.error();
    if (!(st = expect("@"))) return st;
    Result<std::int64_t> order = integer();
    if (!order) return order.error();
    if (*order != 0 && *order != 1) return fail("byte order must be 0 or 1");
    if (accept("-"))
      s.isSigned = true;
    else if (!(st = expect("+")))
      return st;
    if (!(st = expect("("))) return st;
    Result<double> factor = number();
    if (!factor) return factor.error();
    if (!(st = expect(","))) return st;
    Result<double> offset = number();
    if (!offset) return offset.error();
    if (!(st = expect(")")) || !(st = expect("["))) return st;
    Result<double> mn = number();
    if (!mn) return mn.error();
    if (!(st = expect("|"))) return st;
    Result<double> mx = number();
    if (!mx) return mx.error();
    if (!(st = expect("]"))) return st;
    Result<std::string> unit = string();
    if (!unit) return unit.error();
    do {
      Result<std::string> r = ident();
      if (!r) return r.error();
      s.receivers.push_back(*r);
    } while (peek().line == line && accept(","));
    s.startBit = static_cast<int>(*start);
    s.length = static_cast<int>(*len);
    s.littleEndian = *order == 1;
    s.factor = *factor;
    s.offset = *offset;
    s.minimum = *mn;
    s.maximum = *mx;
    s.unit = *unit;
    m.signals.push_back(std::move(s));
    return Ok{};
  }

  Status comment(Dbc& dbc) {
    std::string* target = &dbc.comment;
    std::string unused;
    if (accept("BU_") || accept("EV_")) {
      Result<std::string> n = ident();
      if (!n) return n.error();
      target = &unused;
    } else if (accept("BO_")) {
      Result<std::int64_t> id = integer();
      if (!id) return id.error();
      DbcMessage* m = messageById(dbc, *id);
      if (m == nullptr) return fail("CM_ for unknown message " + std::to_string(*id));
      target = &m->comment;
    } else if (accept("SG_")) {
      Result<DbcSignal*> s = signalRef(dbc);
      if (!s) return s.error();
      target = &(*s)->comment;
    }
    Result<std::string> text = string();
    if (!text) return text.error();
    *target = *text;
    return expect(";");
  }

  Status attribute(Dbc& dbc) {
    Result<std::string> name = string();
    if (!name) return name.error();
    std::map<std::string, std::string>* target = &dbc.attributes;
    if (accept("BO_")) {
      Result<std::int64_t> id = integer();
      if (!id) return id.error();
      DbcMessage* m = messageById(dbc, *id);
      if (m == nullptr) return fail("BA_ for unknown message " + std::to_string(*id));
      target = &m->attributes;
    } else if (peek().text == "SG_" || peek().text == "BU_") {
      return fail("BA_ on signals or nodes is not supported");
    }
    std::string value;
    if (peek().kind == Tok::kString || peek().kind == Tok::kNumber)
      value = next().text;
    else
      return fail("expected an attribute value");
    (*target)[*name] = value;
    return expect(";");
  }

  Status valueTable(Dbc& dbc) {
    Result<DbcSignal*> s = signalRef(dbc);
    if (!s) return s.error();
    while (peek().kind == Tok::kNumber) {
      Result<std::int64_t> v = integer();
      if (!v) return v.error();
      Result<std::string> n = string();
      if (!n) return n.error();
      if (!(*s)->values.emplace(*v, *n).second)
        return fail("value " + std::to_string(*v) + " listed twice");
    }
    return expect(";");
  }

  std::vector<Token> t_;
  std::size_t p_ = 0;
};

std::uint64_t lowMask(int length) {
  return length >= 64 ? ~0ull : (1ull << length) - 1;
}

}  // namespace

const DbcSignal* DbcMessage::signal(std::string_view n) const {
  for (const DbcSignal& s : signals)
    if (s.name == n) return &s;
  return nullptr;
}

const DbcMessage* Dbc::message(std::string_view n) const {
  for (const DbcMessage& m : messages)
    if (m.name == n) return &m;
  return nullptr;
}

Result<Dbc> parseDbc(std::string_view text) {
  Result<std::vector<Token>> toks = tokenize(text);
  if (!toks) return toks.error();
  return Parser(std::move(*toks)).run();
}

Result<Dbc> loadDbc(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open"};
  std::ostringstream s;
  s << in.rdbuf();
  Result<Dbc> dbc = parseDbc(s.str());
  if (!dbc) return Error{path + ": " + dbc.error().message};
  return dbc;
}

// The 8 bytes read as one little-endian 64-bit word: an Intel signal is then a plain shift and
// mask.
std::int64_t dbcExtract(const std::uint8_t (&data)[8], const DbcSignal& s) {
  std::uint64_t word = 0;
  for (int i = 7; i >= 0; --i) word = (word << 8) | data[i];
  std::uint64_t raw = (word >> s.startBit) & lowMask(s.length);
  if (s.isSigned && s.length < 64 && (raw >> (s.length - 1)) != 0) raw |= ~lowMask(s.length);
  return static_cast<std::int64_t>(raw);
}

void dbcInsert(std::uint8_t (&data)[8], const DbcSignal& s, std::int64_t raw) {
  std::uint64_t word = 0;
  for (int i = 7; i >= 0; --i) word = (word << 8) | data[i];
  const std::uint64_t mask = lowMask(s.length) << s.startBit;
  word = (word & ~mask) | ((static_cast<std::uint64_t>(raw) << s.startBit) & mask);
  for (int i = 0; i < 8; ++i) data[i] = static_cast<std::uint8_t>(word >> (8 * i));
}

}  // namespace syclop::test
