// syclopd configuration parsing (toml++): a table of known keys, typed readers that name the
// key, line and value in every error, and a final pass that refuses unknown keys.
#include "daemon_config.hpp"

#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <set>
#include <sstream>

#include "syclop/drivers/ip_address.hpp"
#include "syclop/formats/text_file.hpp"
#include "syclop/formats/text_parse.hpp"
#include "syclop/formats/toml_text.hpp"

namespace syclop {

namespace {

class Reader {
 public:
  Reader(const toml::table& root, const std::string& text, const std::string& name)
      : root_(root), text_(text), name_(name) {
    dir_ = std::filesystem::path(name).parent_path();
  }

  bool failed() const { return failed_; }
  const Error& error() const { return error_; }

  void str(const char* key, std::string* out, bool required = false) {
    const toml::node* n = find(key, required);
    if (n == nullptr) return;
    if (!n->is_string()) return fail(*n, key, "must be a string");
    *out = n->as_string()->get();
  }

  void path(const char* key, std::string* out, bool required = false) {
    str(key, out, required);
    if (!failed_ && !out->empty() && std::filesystem::path(*out).is_relative())
      *out = (dir_ / *out).lexically_normal().string();
  }

  // A string out of `choices`; returns its index in *index.
  void choice(const char* key, std::initializer_list<const char*> choices, int* index,
              bool required = false) {
    const toml::node* n = find(key, required);
    if (n == nullptr) return;
    std::string list;
    int i = 0;
    for (const char* c : choices) {
      if (n->is_string() && n->as_string()->get() == c) {
        *index = i;
        return;
      }
      list += (i++ ? ", " : "") + std::string(c);
    }
    fail(*n, key, "must be one of " + list);
  }

  void number(const char* key, double* out, double lo, double hi, bool required = false) {
    const toml::node* n = find(key, required);
    if (n == nullptr) return;
    if (!n->is_number()) return fail(*n, key, "must be a number");
    const double v = tomlNumber(*n);
    if (!std::isfinite(v) || v < lo || v > hi)
      return fail(*n, key, "must be " + fmt(lo) + " .. " + fmt(hi));
    *out = v;
  }

  void integer(const char* key, std::int64_t* out, std::int64_t lo, std::int64_t hi,
               bool required = false) {
    const toml::node* n = find(key, required);
    if (n == nullptr) return;
    if (!n->is_integer()) return fail(*n, key, "must be an integer");
    const std::int64_t v = n->as_integer()->get();
    if (v < lo || v > hi)
      return fail(*n, key, "must be " + std::to_string(lo) + " .. " + std::to_string(hi));
    *out = v;
  }
  void integer(const char* key, int* out, int lo, int hi, bool required = false) {
    std::int64_t v = *out;
    integer(key, &v, lo, hi, required);
    *out = int(v);
  }

  void boolean(const char* key, bool* out) {
    const toml::node* n = find(key, false);
    if (n == nullptr) return;
    if (!n->is_boolean()) return fail(*n, key, "must be true or false");
    *out = n->as_boolean()->get();
  }

  void intList(const char* key, std::vector<int>* out, int lo, int hi) {
    const toml::node* n = find(key, false);
    if (n == nullptr) return;
    const toml::array* a = n->as_array();
    if (a == nullptr) return fail(*n, key, "must be a list of integers");
    out->clear();
    for (const toml::node& e : *a) {
      if (!e.is_integer() || e.as_integer()->get() < lo || e.as_integer()->get() > hi)
        return fail(
            *n, key,
            "must be a list of integers " + std::to_string(lo) + " .. " + std::to_string(hi));
      out->push_back(int(e.as_integer()->get()));
    }
  }

  // An error about a key that is there but inconsistent with another.
  void require(bool ok, const char* key, const std::string& what) {
    if (failed_ || ok) return;
    const toml::node* n = root_.at_path(key).node();
    if (n != nullptr) return fail(*n, key, what);
    failed_ = true;
    error_ = Error{name_ + ": key '" + key + "' " + what};
  }

  // Every key in the file must have been asked for.
  void refuseUnknown() {
    if (failed_) return;
    for (const auto& [section, node] : root_) {
      const toml::table* t = node.as_table();
      if (t == nullptr || !tables_.count(std::string(section.str()))) {
        failed_ = true;
        error_ = Error{where(node) + ": unknown section '" + printable(section.str()) + "'"};
        return;
      }
      refuseUnknownIn(*t, std::string(section.str()));
      if (failed_) return;
    }
  }

 private:
  // The keys of table `name` ("output.udp"); a sub-table is known when a key was asked for in it.
  void refuseUnknownIn(const toml::table& table, const std::string& name) {
    for (const auto& [key, value] : table) {
      const std::string dotted = name + "." + std::string(key.str());
      const toml::table* sub = value.as_table();
      if (sub != nullptr && tables_.count(dotted)) {
        refuseUnknownIn(*sub, dotted);
      } else if (sub != nullptr || !known_.count(dotted)) {
        failed_ = true;
        error_ = Error{where(value) + ": unknown " + (sub ? "section '" : "key '") +
                       printable(dotted) + "'"};
      }
      if (failed_) return;
    }
  }

  const toml::node* find(const char* key, bool required) {
    const std::string k = key;
    known_.insert(k);
    for (std::size_t dot = k.find('.'); dot != std::string::npos; dot = k.find('.', dot + 1))
      tables_.insert(k.substr(0, dot));
    if (failed_) return nullptr;
    const toml::node* n = root_.at_path(key).node();
    if (n == nullptr && required) {
      failed_ = true;
      error_ = Error{name_ + ": missing key '" + k + "'"};
    }
    return n;
  }

  void fail(const toml::node& n, const char* key, const std::string& what) {
    failed_ = true;
    error_ = Error{where(n) + ": key '" + key + "' = " + show(n) + ": " + what};
  }

  std::string where(const toml::node& n) const { return tomlWhere(name_, n); }
  std::string show(const toml::node& n) const { return tomlSource(text_, n); }

  static std::string fmt(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }

  const toml::table& root_;
  const std::string& text_;
  std::string name_;
  std::filesystem::path dir_;
  std::set<std::string> known_;   // dotted keys asked for
  std::set<std::string> tables_;  // the tables that hold them ("camera", "output", "output.udp")
  bool failed_ = false;
  Error error_;
};

}  // namespace

Result<DaemonConfig> parseDaemonConfig(const std::string& text, const std::string& path) {
  Result<toml::table> parsed = parseToml(text, path);
  if (!parsed) return parsed.error();
  const toml::table& root = *parsed;
  DaemonConfig c;
  c.path = path;
  Reader r(root, text, path);

  r.path("sensor.file", &c.sensorFile, true);
  r.path("map.dir", &c.mapDir);
  r.path("map.base", &c.baseFile);

  int camera = 0;
  r.choice("camera.source", {"replay", "v4l2", "libcamera"}, &camera, true);
  c.camera = CameraKind(camera);
  r.str("camera.device", &c.device);
  r.str("camera.card", &c.card);
  r.str("camera.id", &c.cameraId);
  r.str("camera.format", &c.pixelFormat);
  r.integer("camera.buffers", &c.buffers, 2, 32);
  r.number("camera.rate_hz", &c.rateHz, 0, 1000);
  r.path("camera.replay_dir", &c.replayDir);
  r.boolean("camera.replay_loop", &c.replayLoop);
  r.integer("camera.replay_frames", &c.replayFrames, 1, 1000000000);

  int trigger = 0;
  r.choice("trigger.mode", {"free-running", "timer", "gpio"}, &trigger, true);
  c.trigger = TriggerKind(trigger);
  r.number("trigger.period_ms", &c.triggerPeriodMs, 1, 60000);
  r.str("trigger.chip", &c.gpioChip);
  r.integer("trigger.offset", &c.gpioOffset, 0, 4095);
  r.str("trigger.line", &c.gpioLine);
  int edge = 0;
  r.choice("trigger.edge", {"rising", "falling", "both"}, &edge);
  c.edge = TriggerEdge(edge);
  r.integer("trigger.debounce_us", &c.debounceUs, 0, 1000000);
  r.number("trigger.frame_timeout_ms", &c.triggerFrameTimeoutMs, 1, 10000);

  int sink = 0;
  r.choice("can.sink", {"socketcan", "candump"}, &sink, true);
  c.sink = SinkKind(sink);
  r.str("can.interface", &c.interface);
  std::int64_t base = c.baseId;
  r.integer("can.base_id", &base, 0, 0x7F9);
  c.baseId = std::uint32_t(base);
  r.path("can.log", &c.logFile);

  c.udp = root.at_path("output.udp").is_table();
  r.str("output.udp.address", &c.udpAddress);
  r.integer("output.udp.port", &c.udpPort, 1, 65535);

  r.number("loop.cycle_deadline_ms", &c.cycleDeadlineMs, 1, 60000);
  r.integer("loop.search_threads", &c.searchThreads, 1, 16);
  r.number("loop.max_latency_ms", &c.maxLatencyMs, 1, 60000);
  r.number("loop.startup_grace_ms", &c.startupGraceMs, 0, 600000);
  r.number("loop.status_period_ms", &c.statusPeriodMs, 10, 600000);

  r.boolean("tracking.enabled", &c.tracking);
  r.number("tracking.max_age_ms", &c.trackingMaxAgeMs, 0, 600000);

  // [exposure]: the limits of the firmware's exposure controller (exposure_controller.hpp).
  ExposureLimits& e = c.exposure;
  r.boolean("exposure.enabled", &e.enabled);
  r.number("exposure.target_brightness", &e.targetBrightness, 10, 245);
  r.number("exposure.tolerance", &e.tolerance, 1, 100);
  r.number("exposure.white_level", &e.whiteLevel, 20, 255);
  r.number("exposure.min_exposure_us", &e.minExposureUs, 1, 10000000);
  r.number("exposure.max_exposure_us", &e.maxExposureUs, 1, 10000000);
  r.number("exposure.min_gain", &e.minGain, 0.001, 100000);
  r.number("exposure.max_gain", &e.maxGain, 0.001, 100000);
  r.number("exposure.max_step", &e.maxStep, 1.05, 16);
  r.integer("exposure.every_frames", &e.everyFrames, 1, 1000);

  r.boolean("realtime.lock_memory", &c.lockMemory);
  r.integer("realtime.priority", &c.priority, 0, 99);
  r.intList("realtime.cpus", &c.cpus, 0, 1023);

  r.refuseUnknown();  // first: a misspelt key explains a "missing" one below
  // Keys that only make sense together.
  r.require(c.camera != CameraKind::kReplay || !c.replayDir.empty(), "camera.replay_dir",
            "is required with camera.source = \"replay\"");
  r.require(c.replayFrames == 0 || !c.replayLoop, "camera.replay_frames",
            "cannot be given with camera.replay_loop = true (which never ends)");
  r.require(c.replayFrames == 0 || c.camera == CameraKind::kReplay, "camera.replay_frames",
            "is for camera.source = \"replay\" only");
  r.require(c.camera != CameraKind::kV4l2 || !c.device.empty() || !c.card.empty(), "camera.device",
            "(or camera.card) is required with camera.source = \"v4l2\"");
  r.require(c.trigger != TriggerKind::kGpio || !c.gpioLine.empty() ||
                (!c.gpioChip.empty() && c.gpioOffset >= 0),
            "trigger.line", "(or trigger.chip with trigger.offset) is required with mode \"gpio\"");
  r.require(!c.sensorFile.empty(), "sensor.file", "must name a file (it is required)");
  r.require(c.interface.size() >= 1 && c.interface.size() <= 15, "can.interface",
            "must be 1 .. 15 characters");
  r.require(!c.udp || !c.udpAddress.empty(), "output.udp.address", "is required in [output.udp]");
  r.require(!c.udp || c.udpPort != 0, "output.udp.port", "is required in [output.udp]");
  r.require(c.udpAddress.empty() || isNumericAddress(c.udpAddress), "output.udp.address",
            "must be a numeric IPv4 or IPv6 address");
  r.require(e.maxExposureUs >= e.minExposureUs, "exposure.max_exposure_us",
            "must be >= exposure.min_exposure_us");
  r.require(e.maxGain >= e.minGain, "exposure.max_gain", "must be >= exposure.min_gain");
  r.require(e.tolerance < e.targetBrightness, "exposure.tolerance",
            "must be below exposure.target_brightness");
  r.require(e.whiteLevel > e.targetBrightness + e.tolerance, "exposure.white_level",
            "must be above exposure.target_brightness + exposure.tolerance");
  if (r.failed()) return r.error();
  return c;
}

Result<UdpDestination> parseUdpDestination(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos)
    return Error{"'" + text + "': must be ADDRESS:PORT (an IPv6 address in brackets)"};
  UdpDestination destination;
  destination.address = text.substr(0, colon);
  if (destination.address.size() >= 2 && destination.address.front() == '[' &&
      destination.address.back() == ']')
    destination.address = destination.address.substr(1, destination.address.size() - 2);
  if (!isNumericAddress(destination.address))
    return Error{"'" + text + "': '" + destination.address +
                 "' is not a numeric IPv4 or IPv6 address (IPv6 in brackets: [::1]:5005)"};
  const std::string port = text.substr(colon + 1);
  const std::optional<long> number = parseInteger(port);
  destination.port = number && *number >= 1 && *number <= 65535 ? int(*number) : 0;
  if (destination.port < 1 || destination.port > 65535)
    return Error{"'" + text + "': port '" + port + "' must be 1 .. 65535"};
  return destination;
}

Result<DaemonConfig> loadDaemonConfig(const std::string& path) {
  // A device such as /dev/zero or a huge file is refused before it is read (a FIFO too).
  constexpr std::size_t kMaxBytes = 1 << 16;  // a page of TOML
  Result<std::string> text = readTextFile(path, "configuration file", kMaxBytes);
  if (!text) return text.error();
  return parseDaemonConfig(*text, path);
}

}  // namespace syclop
