// Calibration pattern file reading (toml++), with errors that name file, line and key.
#include "syclop/formats/pattern_file.hpp"

#include <cstdint>
#include <set>

#include "syclop/formats/text_file.hpp"
#include "syclop/formats/text_parse.hpp"
#include "syclop/formats/toml_text.hpp"

namespace syclop {

namespace {

// Refuses keys of `tbl` outside `allowed`.
std::optional<Error> onlyKeys(const std::string& name, const std::string& section,
                              const toml::table& tbl, const std::set<std::string>& allowed) {
  for (const auto& [key, value] : tbl)
    if (!allowed.count(std::string(key.str())))
      return Error{tomlWhere(name, value) + ": unknown key '" + section + "." +
                   printable(key.str()) + "'"};
  return std::nullopt;
}

struct Reader {
  const std::string& name;
  const toml::table& tbl;
  std::string section;
  std::optional<Error> error;

  const toml::node* node(const char* key) {
    const toml::node* n = tbl.get(key);
    if (!n && !error)
      error = Error{tomlWhere(name, tbl) + ": missing key '" + section + "." + key + "'"};
    return n;
  }
  void fail(const toml::node& n, const char* key, const std::string& why) {
    if (!error) error = Error{tomlWhere(name, n) + ": key '" + section + "." + key + "': " + why};
  }
  double number(const char* key) {
    const toml::node* n = node(key);
    if (!n) return 0;
    if (!n->is_number()) {
      fail(*n, key, "must be a number");
      return 0;
    }
    const double v = tomlNumber(*n);
    if (!std::isfinite(v)) fail(*n, key, "must be finite");
    return v;
  }
  // An integer lo..hi, checked in 64 bits before it is narrowed to int.
  int integer(const char* key, int lo, int hi) {
    const toml::node* n = node(key);
    if (!n) return 0;
    if (!n->is_integer()) {
      fail(*n, key, "must be an integer");
      return 0;
    }
    const std::int64_t v = n->as_integer()->get();
    if (v < lo || v > hi) {
      fail(*n, key, "must be " + std::to_string(lo) + ".." + std::to_string(hi));
      return 0;
    }
    return int(v);
  }
  std::string text(const char* key) {
    const toml::node* n = node(key);
    if (!n) return {};
    if (!n->is_string()) {
      fail(*n, key, "must be a string");
      return {};
    }
    return n->as_string()->get();
  }
  Vec3<double> vec3(const char* key) {
    const toml::node* n = node(key);
    Vec3<double> v = Vec3<double>::Zero();
    if (!n) return v;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) {
      fail(*n, key, "must be an array of three numbers");
      return v;
    }
    for (size_t k = 0; k < 3; ++k) {
      const toml::node* e = a->get(k);
      if (!e->is_number() || !std::isfinite(tomlNumber(*e))) {
        fail(*n, key, "must be an array of three finite numbers");
        return v;
      }
      v[Eigen::Index(k)] = tomlNumber(*e);
    }
    return v;
  }
};

}  // namespace

Result<CalibrationPattern> parsePatternFile(const std::string& text, const std::string& name) {
  Result<toml::table> parsed = parseToml(text, name);
  if (!parsed) return parsed.error();
  toml::table& root = *parsed;
  for (const auto& [section, node] : root) {
    const std::string s(section.str());
    if (s != "pattern" && s != "face" && s != "reference")
      return Error{tomlWhere(name, node) + ": unknown section '" + printable(s) +
                   "' (expected [pattern], [[face]], [reference])"};
  }

  CalibrationPattern p;
  const toml::table* pat = root["pattern"].as_table();
  if (!pat) return Error{name + ": missing section [pattern]"};
  if (auto e = onlyKeys(name, "pattern", *pat, {"square", "columns", "rows", "black_parity"}))
    return *e;
  Reader r{name, *pat, "pattern", std::nullopt};
  p.square = r.number("square");
  p.columns = r.integer("columns", kMinPatternSquares, kMaxPatternSquares);
  p.rows = r.integer("rows", kMinPatternSquares, kMaxPatternSquares);
  p.blackParity = r.integer("black_parity", 0, 1);
  if (r.error) return *r.error;

  const toml::array* faces = root["face"].as_array();
  if (!faces || faces->empty()) return Error{name + ": missing [[face]] sections"};
  for (const toml::node& fn : *faces) {
    const toml::table* ft = fn.as_table();
    if (!ft) return Error{tomlWhere(name, fn) + ": [[face]] must be a table"};
    if (auto e = onlyKeys(name, "face", *ft,
                          {"name", "origin", "column_direction", "row_direction", "normal"}))
      return *e;
    Reader fr{name, *ft, "face", std::nullopt};
    PatternFace f;
    f.name = fr.text("name");
    f.origin = fr.vec3("origin");
    f.columnDirection = fr.vec3("column_direction");
    f.rowDirection = fr.vec3("row_direction");
    f.normal = fr.vec3("normal");
    if (fr.error) return *fr.error;
    p.faces.push_back(f);
  }

  const toml::table* ref = root["reference"].as_table();
  if (!ref) return Error{name + ": missing section [reference]"};
  if (auto e = onlyKeys(name, "reference", *ref,
                        {"face", "column", "row", "shape", "diameter", "colour"}))
    return *e;
  Reader rr{name, *ref, "reference", std::nullopt};
  const std::string face = rr.text("face");
  p.referenceColumn = rr.integer("column", 0, kMaxPatternSquares);
  p.referenceRow = rr.integer("row", 0, kMaxPatternSquares);
  const std::string shape = rr.text("shape");
  p.referenceDiameter = rr.number("diameter");
  const std::string colour = rr.text("colour");
  if (rr.error) return *rr.error;
  if (shape != "disc")
    return Error{tomlWhere(name, *ref->get("shape")) + ": key 'reference.shape' = '" +
                 printable(shape) + "': only \"disc\" is supported"};
  if (colour != "white")
    return Error{tomlWhere(name, *ref->get("colour")) + ": key 'reference.colour' = '" +
                 printable(colour) + "': only \"white\" is supported"};
  p.referenceFace = -1;
  for (size_t k = 0; k < p.faces.size(); ++k)
    if (p.faces[k].name == face) p.referenceFace = int(k);
  if (p.referenceFace < 0)
    return Error{tomlWhere(name, *ref->get("face")) + ": key 'reference.face' = '" +
                 printable(face) + "': no [[face]] has that name"};

  if (const auto bad = validatePattern(p)) return Error{name + ": " + *bad};
  return p;
}

Result<CalibrationPattern> loadPatternFile(const std::string& path) {
  auto text = readTextFile(path, "pattern file");
  if (!text) return text.error();
  return parsePatternFile(*text, path);
}

}  // namespace syclop
