// A small reader of cairo's PDF output: the page tree, the content streams (zlib) and the
// path, colour, clip and transform operators of the content.
#include "pdf_pages.hpp"

#include <zlib.h>

#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <regex>

namespace syclop::test {

namespace {

// x' = a x + c y + e, y' = b x + d y + f (PDF's [a b c d e f]).
struct Affine {
  std::array<double, 6> m{1, 0, 0, 1, 0, 0};
  std::array<double, 2> apply(double x, double y) const {
    return {m[0] * x + m[2] * y + m[4], m[1] * x + m[3] * y + m[5]};
  }
  // `cm`: the new matrix applies first, then this one.
  Affine then(const std::array<double, 6>& n) const {
    Affine r;
    r.m = {n[0] * m[0] + n[1] * m[2],        n[0] * m[1] + n[1] * m[3],
           n[2] * m[0] + n[3] * m[2],        n[2] * m[1] + n[3] * m[3],
           n[4] * m[0] + n[5] * m[2] + m[4], n[4] * m[1] + n[5] * m[3] + m[5]};
    return r;
  }
};

struct GraphicsState {
  Affine ctm;
  std::optional<PdfRect> clip;
  bool blackFill = true;  // PDF's initial fill colour is black
};

using Subpath = std::vector<std::array<double, 2>>;

std::string inflate(const std::string& data) {
  z_stream z{};
  if (inflateInit(&z) != Z_OK) return "";
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = uInt(data.size());
  std::string out;
  char chunk[16384];
  int rc = Z_OK;
  while (rc == Z_OK) {
    z.next_out = reinterpret_cast<Bytef*>(chunk);
    z.avail_out = sizeof chunk;
    rc = ::inflate(&z, Z_NO_FLUSH);
    out.append(chunk, sizeof chunk - z.avail_out);
  }
  inflateEnd(&z);
  return rc == Z_STREAM_END ? out : "";
}

// The bounding box of a subpath that is an axis-aligned rectangle (4 corners, or 5 with the
// first repeated).
std::optional<PdfRect> asRectangle(Subpath s) {
  if (s.size() == 5 && s.front() == s.back()) s.pop_back();
  if (s.size() != 4) return std::nullopt;
  PdfRect r{s[0][0], s[0][1], s[0][0], s[0][1]};
  for (const auto& p : s) {
    r.x0 = std::min(r.x0, p[0]);
    r.y0 = std::min(r.y0, p[1]);
    r.x1 = std::max(r.x1, p[0]);
    r.y1 = std::max(r.y1, p[1]);
  }
  for (const auto& p : s) {
    const bool onX = std::abs(p[0] - r.x0) < 1e-6 || std::abs(p[0] - r.x1) < 1e-6;
    const bool onY = std::abs(p[1] - r.y0) < 1e-6 || std::abs(p[1] - r.y1) < 1e-6;
    if (!onX || !onY) return std::nullopt;
  }
  return r;
}

PdfRect intersect(const PdfRect& a, const PdfRect& b) {
  return {std::max(a.x0, b.x0), std::max(a.y0, b.y0), std::min(a.x1, b.x1), std::min(a.y1, b.y1)};
}

// The next token of a content stream: a number, a name, an operator; strings, arrays and
// dictionaries come back as their delimiters (their content is skipped or tokenized).
std::string nextToken(const std::string& s, size_t* at) {
  size_t& i = *at;
  while (i < s.size() && (std::isspace(static_cast<unsigned char>(s[i])) || s[i] == '%')) {
    if (s[i] == '%')
      while (i < s.size() && s[i] != '\n') ++i;
    else
      ++i;
  }
  if (i >= s.size()) return "";
  const size_t start = i;
  if (s[i] == '(') {
    for (int depth = 0; i < s.size(); ++i) {
      if (s[i] == '\\')
        ++i;
      else if (s[i] == '(')
        ++depth;
      else if (s[i] == ')' && --depth == 0)
        break;
    }
    ++i;
    return "()";
  }
  if (s.compare(i, 2, "<<") == 0 || s.compare(i, 2, ">>") == 0) {
    i += 2;
    return s.substr(start, 2);
  }
  if (s[i] == '<') {
    i = s.find('>', i) + 1;
    return "<>";
  }
  if (s[i] == '[' || s[i] == ']' || s[i] == '{' || s[i] == '}') return std::string(1, s[i++]);
  ++i;
  while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i])) &&
         std::string("()<>[]{}/%").find(s[i]) == std::string::npos)
    ++i;
  return s.substr(start, i - start);
}

void interpret(const std::string& content, PdfPage* page) {
  std::vector<GraphicsState> stack(1);
  std::vector<double> operands;
  std::vector<Subpath> path;
  bool pendingClip = false;
  size_t at = 0;
  for (std::string t = nextToken(content, &at); !t.empty(); t = nextToken(content, &at)) {
    GraphicsState& gs = stack.back();
    char* end = nullptr;
    const double value = std::strtod(t.c_str(), &end);
    if (end == t.c_str() + t.size() && (std::isdigit(static_cast<unsigned char>(t[0])) ||
                                        t[0] == '-' || t[0] == '+' || t[0] == '.')) {
      operands.push_back(value);
      continue;
    }
    if (t[0] == '/' || t == "[" || t == "]" || t == "()" || t == "<>" || t == "<<" || t == ">>")
      continue;
    const auto point = [&](size_t k) { return gs.ctm.apply(operands[k], operands[k + 1]); };
    if (t == "q") {
      stack.push_back(gs);
    } else if (t == "Q" && stack.size() > 1) {
      stack.pop_back();
    } else if (t == "cm" && operands.size() >= 6) {
      const size_t k = operands.size() - 6;
      gs.ctm = gs.ctm.then({operands[k], operands[k + 1], operands[k + 2], operands[k + 3],
                            operands[k + 4], operands[k + 5]});
    } else if (t == "rg" && operands.size() >= 3) {
      gs.blackFill = operands[0] == 0 && operands[1] == 0 && operands[2] == 0;
    } else if (t == "g" && !operands.empty()) {
      gs.blackFill = operands[0] == 0;
    } else if (t == "re" && operands.size() >= 4) {
      const double x = operands[0];
      const double y = operands[1];
      const double w = operands[2];
      const double h = operands[3];
      path.push_back({gs.ctm.apply(x, y), gs.ctm.apply(x + w, y), gs.ctm.apply(x + w, y + h),
                      gs.ctm.apply(x, y + h)});
    } else if (t == "m" && operands.size() >= 2) {
      path.push_back({point(0)});
    } else if ((t == "l" && operands.size() >= 2) || (t == "c" && operands.size() >= 6)) {
      if (!path.empty()) path.back().push_back(point(operands.size() - 2));
      if (t == "c" && !path.empty()) path.back().push_back({NAN, NAN});  // never a rectangle
    } else if (t == "W" || t == "W*") {
      pendingClip = true;
    } else if (t == "f" || t == "f*" || t == "F" || t == "n" || t == "S" || t == "s" || t == "B" ||
               t == "B*" || t == "b" || t == "b*") {
      const bool fill = t[0] == 'f' || t[0] == 'F' || t[0] == 'B' || t[0] == 'b';
      for (const Subpath& s : path) {
        const auto r = asRectangle(s);
        if (fill && gs.blackFill && r) page->blackRectangles.push_back({*r, gs.clip});
        if (pendingClip && r) gs.clip = gs.clip ? intersect(*gs.clip, *r) : *r;
      }
      pendingClip = false;
      path.clear();
    }
    operands.clear();
  }
}

}  // namespace

std::vector<PdfPage> readPdfPages(const std::string& pdf) {
  std::map<int, size_t> objects;
  const std::regex objectStart(R"((\d+) 0 obj)");
  for (auto it = std::sregex_iterator(pdf.begin(), pdf.end(), objectStart);
       it != std::sregex_iterator(); ++it)
    objects[std::stoi((*it)[1])] = size_t(it->position());
  const auto objectText = [&](int id) {
    const auto found = objects.find(id);
    if (found == objects.end()) return std::string();
    const size_t end = pdf.find("endobj", found->second);
    return pdf.substr(found->second, end - found->second);
  };
  std::smatch m;
  const std::regex kids(R"(/Type /Pages[^]*?/Kids \[([^\]]*)\])");
  if (!std::regex_search(pdf, m, kids)) return {};
  const std::string kidList = m[1];
  const std::regex ref(R"((\d+) 0 R)");
  std::vector<PdfPage> pages;
  for (auto it = std::sregex_iterator(kidList.begin(), kidList.end(), ref);
       it != std::sregex_iterator(); ++it) {
    const std::string page = objectText(std::stoi((*it)[1]));
    std::smatch box, contents;
    if (!std::regex_search(page, box, std::regex(R"(/MediaBox \[ *(\S+) (\S+) (\S+) (\S+) *\])")) ||
        !std::regex_search(page, contents, std::regex(R"(/Contents (\d+) 0 R)")))
      return {};
    PdfPage p;
    p.width = std::stod(box[3]) - std::stod(box[1]);
    p.height = std::stod(box[4]) - std::stod(box[2]);
    const std::string stream = objectText(std::stoi(contents[1]));
    size_t data = stream.find("stream");
    if (data == std::string::npos) return {};
    data = stream.find('\n', data) + 1;
    interpret(inflate(stream.substr(data)), &p);
    pages.push_back(p);
  }
  return pages;
}

}  // namespace syclop::test
