// Camera files and profiles (toml++): each key one render option, range-checked by the
// renderer's own validation so that the ranges are written once.
#include "syclop/formats/camera_file.hpp"

#include <cstdint>
#include <functional>

#include "syclop/formats/text_file.hpp"
#include "syclop/formats/text_parse.hpp"
#include "syclop/formats/toml_text.hpp"

namespace syclop {

namespace {

enum class Kind { kReal, kInteger, kBool };

struct Key {
  const char* name;  // the command-line option without "--", '_' for '-'
  Kind kind;
  std::function<void(RenderOptions&, double)> set;  // a bool comes as 0 or 1
};

const std::vector<Key>& cameraKeys() {
  using O = RenderOptions;
  static const std::vector<Key> keys = {
      {"blur", Kind::kReal, [](O& o, double v) { o.blurSigma = v; }},
      {"vignetting", Kind::kReal, [](O& o, double v) { o.vignetting = v; }},
      {"vignetting_rim", Kind::kReal, [](O& o, double v) { o.vignettingRim = v; }},
      {"gain", Kind::kReal, [](O& o, double v) { o.gain = v; }},
      {"shot_noise", Kind::kReal, [](O& o, double v) { o.shotNoise = v; }},
      {"noise", Kind::kReal, [](O& o, double v) { o.noiseSigma = v; }},
      {"black_level", Kind::kReal, [](O& o, double v) { o.blackLevel = v; }},
      {"white_level", Kind::kReal, [](O& o, double v) { o.whiteLevel = v; }},
      {"gamma", Kind::kReal, [](O& o, double v) { o.gamma = v; }},
      {"exposure", Kind::kReal, [](O& o, double v) { o.motion.exposureMs = v; }},
      {"subposes", Kind::kInteger, [](O& o, double v) { o.motion.subposes = int(v); }},
      {"interlaced", Kind::kBool, [](O& o, double v) { o.motion.interlaced = v != 0; }},
      {"field_period", Kind::kReal, [](O& o, double v) { o.motion.fieldPeriodMs = v; }},
  };
  return keys;
}

// The file key of a command-line option name ("--black-level" -> "black_level").
std::string keyOfOption(const char* option) {
  std::string key = std::string(option).substr(2);
  for (char& c : key)
    if (c == '-') c = '_';
  return key;
}

// The built-in profiles. Keep board/cameras/<name>.toml in step (tests/hal/sim checks it).
struct Profile {
  const char* name;
  void (*apply)(RenderOptions&);
};

const Profile kProfiles[] = {
    // A PAL CCD at a normal exposure, interlaced: two fields 20 ms apart, each exposed 20 ms.
    {"pal-ccd",
     [](RenderOptions& o) {
       o.blurSigma = 0.7;
       o.vignettingRim = 0.7;
       o.gain = 1;
       o.shotNoise = 20;
       o.noiseSigma = 1.5;
       o.blackLevel = 8;
       o.gamma = 1 / 2.2;
       o.motion.exposureMs = 20;
       o.motion.interlaced = true;
       o.motion.fieldPeriodMs = 20;
     }},
    // Issue 12's dim frame: 60-100 grey levels between the targets' black and white.
    {"pal-ccd-dim",
     [](RenderOptions& o) {
       o.blurSigma = 0.7;
       o.vignettingRim = 0.45;
       o.gain = 0.45;
       o.shotNoise = 20;
       o.noiseSigma = 2.5;
       o.blackLevel = 12;
       o.gamma = 1 / 2.2;
       o.motion.exposureMs = 20;
       o.motion.interlaced = false;
     }},
};

}  // namespace

Result<RenderOptions> parseCameraFile(const std::string& text, const std::string& name,
                                      const RenderOptions& base) {
  Result<toml::table> parsed = parseToml(text, name);
  if (!parsed) return parsed.error();
  const toml::table& root = *parsed;

  RenderOptions o = base;
  for (const auto& [keyName, node] : root) {
    const Key* key = nullptr;
    for (const Key& k : cameraKeys())
      if (keyName.str() == k.name) key = &k;
    const std::string where = tomlWhere(name, node) + ": key '" + printable(keyName.str()) + "'";
    if (key == nullptr) {
      std::string known;
      for (const Key& k : cameraKeys()) known += std::string(known.empty() ? "" : ", ") + k.name;
      return Error{where + ": unknown key (expected one of " + known + ")"};
    }
    const std::string written = " = " + tomlSource(text, node);
    double v = 0;
    if (key->kind == Kind::kBool) {
      if (!node.is_boolean()) return Error{where + written + ": must be true or false"};
      v = node.as_boolean()->get() ? 1 : 0;
    } else if (key->kind == Kind::kInteger) {
      if (!node.is_integer()) return Error{where + written + ": must be an integer"};
      const std::int64_t i = node.as_integer()->get();
      v = i < -1000000 || i > 1000000 ? -1 : double(i);  // far out of range either way
    } else {
      if (!node.is_number()) return Error{where + written + ": must be a number"};
      v = tomlNumber(node);
    }
    key->set(o, v);
    // Checked one key at a time, so that the message names the key that broke the range.
    if (const auto bad = validateRenderOptions(o); bad && keyOfOption(bad->option) == key->name)
      return Error{where + written + ": " + bad->reason};
  }
  if (const auto bad = validateRenderOptions(o)) {
    const toml::node* node = root.get(keyOfOption(bad->option));
    const std::string where = node != nullptr ? tomlWhere(name, *node) : name;
    return Error{where + ": key '" + keyOfOption(bad->option) + "': " + bad->reason};
  }
  return o;
}

Result<RenderOptions> loadCameraFile(const std::string& path, const RenderOptions& base) {
  constexpr std::size_t kMaxBytes = 1 << 16;  // a few lines of TOML
  Result<std::string> text = readTextFile(path, "camera file", kMaxBytes);
  if (!text) return text.error();
  return parseCameraFile(*text, path, base);
}

std::vector<std::string> cameraProfileNames() {
  std::vector<std::string> names;
  for (const Profile& p : kProfiles) names.emplace_back(p.name);
  return names;
}

Result<RenderOptions> loadCamera(const std::string& fileOrProfile, const RenderOptions& base) {
  const std::string& arg = fileOrProfile;
  const bool isFile = arg.find('/') != std::string::npos ||
                      (arg.size() >= 5 && arg.compare(arg.size() - 5, 5, ".toml") == 0);
  if (isFile) return loadCameraFile(arg, base);
  std::string names;
  for (const Profile& p : kProfiles) {
    if (arg == p.name) {
      RenderOptions o = base;
      p.apply(o);
      return o;
    }
    names += std::string(names.empty() ? "" : ", ") + p.name;
  }
  return Error{"--camera: no built-in profile '" + arg + "' (profiles: " + names +
               "; a camera file is named by a path with '/' or ending in .toml)"};
}

}  // namespace syclop
