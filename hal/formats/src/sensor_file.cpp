// Sensor file reading and writing (toml++), with errors that name file, line, key and value.
#include "syclop/formats/sensor_file.hpp"

#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include "syclop/formats/atomic_file.hpp"
#include "syclop/formats/text_file.hpp"
#include "syclop/formats/text_parse.hpp"
#include "syclop/formats/toml_text.hpp"

namespace syclop {

namespace {

enum class Kind { kReal, kInteger, kAngle };

struct Key {
  const char* section;
  const char* name;
  Kind kind;
  // The largest magnitude a real sensor can have (px, 1/px^2 or mm; unused for integers and
  // angles, whose ranges the model checks): beyond it a value is a typo, and the projections
  // computed from it would overflow to infinities instead of failing here.
  double maxMagnitude;
  std::function<void(SensorParams<double>&, double)> set;
};

constexpr double kMaxPx = 1e6;        // focal lengths and image centre
constexpr double kMaxDistortion = 1;  // 1/px^2
constexpr double kMaxLengthMm = 10000;

const std::vector<Key>& sensorKeys() {
  using P = SensorParams<double>;
  static const std::vector<Key> keys = {
      {"camera", "au", Kind::kReal, kMaxPx, [](P& p, double v) { p.au = v; }},
      {"camera", "av", Kind::kReal, kMaxPx, [](P& p, double v) { p.av = v; }},
      {"camera", "u0", Kind::kReal, kMaxPx, [](P& p, double v) { p.u0 = v; }},
      {"camera", "v0", Kind::kReal, kMaxPx, [](P& p, double v) { p.v0 = v; }},
      {"camera", "k1", Kind::kReal, kMaxDistortion, [](P& p, double v) { p.k1 = v; }},
      {"camera", "width", Kind::kInteger, 0, [](P& p, double v) { p.width = int(v); }},
      {"camera", "height", Kind::kInteger, 0, [](P& p, double v) { p.height = int(v); }},
      {"extrinsics", "rx", Kind::kAngle, 0, [](P& p, double v) { p.crx = v; }},
      {"extrinsics", "ry", Kind::kAngle, 0, [](P& p, double v) { p.cry = v; }},
      {"extrinsics", "tx", Kind::kReal, kMaxLengthMm, [](P& p, double v) { p.ct.x() = v; }},
      {"extrinsics", "ty", Kind::kReal, kMaxLengthMm, [](P& p, double v) { p.ct.y() = v; }},
      {"extrinsics", "tz", Kind::kReal, kMaxLengthMm, [](P& p, double v) { p.ct.z() = v; }},
      {"mirror", "R", Kind::kReal, kMaxLengthMm, [](P& p, double v) { p.mirrorRadius = v; }},
      {"mirror", "H", Kind::kReal, kMaxLengthMm, [](P& p, double v) { p.mirrorHeight = v; }},
  };
  return keys;
}

}  // namespace

Result<SensorParams<double>> parseSensorFile(const std::string& text, const std::string& name) {
  Result<toml::table> parsed = parseToml(text, name);
  if (!parsed) return parsed.error();
  const toml::table& root = *parsed;

  // Unknown sections and keys are refused: a misspelt key must not silently keep a default.
  for (const auto& [section, node] : root) {
    const toml::table* tbl = node.as_table();
    bool known = false;
    for (const Key& k : sensorKeys()) known |= section.str() == k.section;
    if (!known || tbl == nullptr)
      return Error{tomlWhere(name, node) + ": unknown section '" + printable(section.str()) +
                   "' (expected [camera], [extrinsics], [mirror])"};
    for (const auto& [key, value] : *tbl) {
      bool found = false;
      for (const Key& k : sensorKeys()) found |= section.str() == k.section && key.str() == k.name;
      if (!found)
        return Error{tomlWhere(name, value) + ": unknown key '" + printable(section.str()) + "." +
                     printable(key.str()) + "'"};
    }
  }

  SensorParams<double> p;
  for (const Key& k : sensorKeys()) {
    const std::string dotted = std::string(k.section) + "." + k.name;
    const toml::node* node = root.at_path(dotted).node();
    if (node == nullptr) return Error{name + ": missing key '" + dotted + "'"};
    double v = 0;
    if (k.kind == Kind::kInteger) {
      if (!node->is_integer())
        return Error{tomlWhere(name, *node) + ": key '" + dotted +
                     "' = " + tomlSource(text, *node) + ": must be an integer"};
      v = double(node->as_integer()->get());
      if (v < 16 || v > 16384)
        return Error{tomlWhere(name, *node) + ": key '" + dotted +
                     "' = " + tomlSource(text, *node) + ": must be 16..16384"};
    } else {
      if (!node->is_number())
        return Error{tomlWhere(name, *node) + ": key '" + dotted +
                     "' = " + tomlSource(text, *node) + ": must be a number"};
      v = tomlNumber(*node);
      if (!std::isfinite(v))
        return Error{tomlWhere(name, *node) + ": key '" + dotted +
                     "' = " + tomlSource(text, *node) + ": must be finite"};
      if (k.kind == Kind::kReal && std::abs(v) > k.maxMagnitude)
        return Error{tomlWhere(name, *node) + ": key '" + dotted +
                     "' = " + tomlSource(text, *node) + ": must be within +-" +
                     formatNumber(k.maxMagnitude)};
      if (k.kind == Kind::kAngle) v = degToRad(v);
    }
    k.set(p, v);
  }

  if (const auto bad = validateSensorParams(p)) {
    const toml::node* node = root.at_path(bad->key).node();
    return Error{tomlWhere(name, *node) + ": key '" + bad->key + "' = " + tomlSource(text, *node) +
                 ": " + bad->reason};
  }
  return p;
}

Result<SensorParams<double>> loadSensorFile(const std::string& path) {
  auto text = readTextFile(path, "sensor file");
  if (!text) return text.error();
  return parseSensorFile(*text, path);
}

std::string formatSensorFile(const SensorParams<double>& p, const std::string& comment) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "[camera]\nau = %.17g\nav = %.17g\nu0 = %.17g\nv0 = %.17g\nk1 = %.17g\n"
                "width = %d\nheight = %d\n\n"
                "[extrinsics]  # camera-cone rotation (degrees, rz fixed to 0), apex in camera "
                "frame (mm)\nrx = %.17g\nry = %.17g\ntx = %.17g\nty = %.17g\ntz = %.17g\n\n"
                "[mirror]  # base radius and height, mm\nR = %.17g\nH = %.17g\n",
                p.au, p.av, p.u0, p.v0, p.k1, p.width, p.height, radToDeg(p.crx), radToDeg(p.cry),
                p.ct.x(), p.ct.y(), p.ct.z(), p.mirrorRadius, p.mirrorHeight);
  std::string out;
  if (!comment.empty()) {
    std::istringstream lines(comment);
    for (std::string line; std::getline(lines, line);) out += "# " + line + "\n";
    out += "\n";
  }
  return out + buf;
}

Status writeSensorFile(const std::string& path, const SensorParams<double>& p,
                       const std::string& comment) {
  return writeFileAtomically(path, formatSensorFile(p, comment));
}

}  // namespace syclop
