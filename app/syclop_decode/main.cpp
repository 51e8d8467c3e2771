// syclop-decode: a candump log of syclopd's bus, verified group by group (can::GroupAssembler:
// CRC, length, alive counter, FrameTag, completeness), one line per group; with --truth, the
// recorded truth and the errors beside each pose. board/can/README.md "Receiving".
#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "../syclop/locate_json.hpp"
#include "syclop/can/candump_log.hpp"
#include "syclop/can/group_assembler.hpp"
#include "syclop/can/protocol.hpp"
#include "syclop/formats/truth_file.hpp"

namespace {

using namespace syclop;
using cli::jsonNumber;

constexpr int kFailure = 1;  // unreadable input, nothing verified, --strict and a failed group
constexpr int kUsage = 2;    // the command line itself

struct Options {
  std::string log;
  std::string truth;
  std::string base = "0x680";
  bool strict = false;
  bool json = false;
};

struct Truth {
  // mm, mm, degrees
  double x = 0;
  double y = 0;
  double rz = 0;
};

// truth.csv through hal's reader; `path` is the file or its folder.
Result<std::map<long, Truth>> readTruth(std::string path, long* firstFrame) {
  const std::string suffix = "truth.csv";
  if (path.size() >= suffix.size() &&
      path.compare(path.size() - suffix.size(), suffix.size(), suffix) == 0)
    path = path.size() == suffix.size() ? "." : path.substr(0, path.size() - suffix.size() - 1);
  Result<std::vector<TruthPose>> truth = loadTruth(path);
  if (!truth) return truth.error();
  *firstFrame = truth->front().frame;  // loadTruth refuses an empty file
  std::map<long, Truth> byFrame;
  for (const TruthPose& t : *truth)
    byFrame[t.frame] = {t.pose.t.x(), t.pose.t.y(), radToDeg(t.pose.r.z())};
  return byFrame;
}

// "0x680" or "1664": a base ID whose seven IDs are all standard IDs.
std::optional<std::uint32_t> parseBaseId(const std::string& text) {
  const bool hex = text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X');
  const char* begin = text.data() + (hex ? 2 : 0);
  const char* end = text.data() + text.size();
  std::uint32_t value = 0;
  const auto [stop, error] = std::from_chars(begin, end, value, hex ? 16 : 10);
  if (error != std::errc{} || stop != end || begin == end || !can::isValidBaseId(value))
    return std::nullopt;
  return value;
}

// The pose of a verified group against the truth of its frame (mm, degrees).
struct Comparison {
  Truth truth;
  std::optional<double> planarMm;  // only for a valid pose
  std::optional<double> rzDeg;
};

struct Summary {
  int groups = 0;
  int ok = 0;       // verified and valid
  int invalid = 0;  // verified, the sender says invalid
  int failed = 0;   // a check failed: no pose
  int unknownIdFrames = 0;
  int compared = 0;
  double sumSquares = 0;
  double worst = 0;
};

class Decoder {
 public:
  Decoder(const Options& options, std::map<long, Truth> truth, long firstFrame)
      : options_(options), truth_(std::move(truth)), firstFrame_(firstFrame) {}

  void printHeader() const;
  // Prints one result; false when --strict stops here.
  bool report(const can::GroupResult& r);
  void printSummary() const;
  const Summary& summary() const { return summary_; }

 private:
  std::optional<Comparison> compare(const can::PoseGroup& g);
  void printRow(const can::GroupResult& r, const std::optional<Comparison>& c) const;
  void printJson(const can::GroupResult& r, const std::optional<Comparison>& c) const;

  const Options& options_;
  std::map<long, Truth> truth_;
  long firstFrame_;
  Summary summary_;
};

void Decoder::printHeader() const {
  if (options_.json) return;
  std::printf("%6s %-14s %9s %9s %7s %7s %7s %7s", "seq", "status", "x_mm", "y_mm", "z_mm",
              "rx_deg", "ry_deg", "rz_deg");
  if (!truth_.empty())
    std::printf(" | %9s %9s %7s  %8s %7s", "true_x", "true_y", "true_rz", "dxy_mm", "drz_deg");
  std::printf("\n");
}

std::optional<Comparison> Decoder::compare(const can::PoseGroup& g) {
  const auto t = truth_.find(firstFrame_ + long(g.status.frameSeq));
  // Stopping repeats the last frame's number without a frame of its own.
  if (t == truth_.end() || g.status.reason == can::Reason::kStopping) return std::nullopt;
  Comparison c{t->second, std::nullopt, std::nullopt};
  if (!g.status.valid) return c;
  const double d = std::hypot(g.xy.xMm - c.truth.x, g.xy.yMm - c.truth.y);
  c.planarMm = d;
  c.rzDeg = wrapDegrees(g.zRz.rzDeg - c.truth.rz);
  summary_.sumSquares += d * d;
  summary_.worst = std::max(summary_.worst, d);
  ++summary_.compared;
  return c;
}

// The sender's word for a verified group, or the check that failed.
std::string statusName(const can::GroupResult& r) {
  if (!r.verified()) return can::faultName(r.failure.fault);
  if (r.group->status.valid) return "ok";
  const char* reason = can::reasonName(r.group->status.reason);
  return reason ? reason : "Reason" + std::to_string(unsigned(r.group->status.reason));
}

void Decoder::printRow(const can::GroupResult& r, const std::optional<Comparison>& c) const {
  const std::string seq = r.frameSeq ? std::to_string(*r.frameSeq) : "-";
  std::printf("%6s %-14s", seq.c_str(), statusName(r).c_str());
  if (r.usable()) {
    const can::PoseGroup& g = *r.group;
    std::printf(" %9.1f %9.1f %7.1f %7.2f %7.2f %7.2f", g.xy.xMm, g.xy.yMm, g.zRz.zMm, g.tilt.rxDeg,
                g.tilt.ryDeg, g.zRz.rzDeg);
  } else {
    std::printf(" %9s %9s %7s %7s %7s %7s", "-", "-", "-", "-", "-", "-");
  }
  if (!r.verified()) {
    std::printf("  %s\n", can::describe(r.failure).c_str());
    return;
  }
  if (c) {
    std::printf(" | %9.1f %9.1f %7.2f", c->truth.x, c->truth.y, c->truth.rz);
    if (c->planarMm) std::printf("  %8.1f %7.2f", *c->planarMm, *c->rzDeg);
  }
  std::printf("\n");
}

void Decoder::printJson(const can::GroupResult& r, const std::optional<Comparison>& c) const {
  nlohmann::ordered_json j;
  j["seq"] = r.frameSeq ? nlohmann::ordered_json(*r.frameSeq) : nullptr;
  j["status"] = statusName(r);
  j["verified"] = r.verified();
  j["valid"] = r.usable();
  j["fault"] = r.verified() ? nullptr : nlohmann::ordered_json(can::describe(r.failure));
  const bool usable = r.usable();
  const can::PoseGroup g = usable ? *r.group : can::PoseGroup{};  // all "not available"
  j["x_mm"] = jsonNumber(g.xy.xMm, 1);
  j["y_mm"] = jsonNumber(g.xy.yMm, 1);
  j["z_mm"] = jsonNumber(g.zRz.zMm, 1);
  j["rx_deg"] = jsonNumber(g.tilt.rxDeg, 2);
  j["ry_deg"] = jsonNumber(g.tilt.ryDeg, 2);
  j["rz_deg"] = jsonNumber(g.zRz.rzDeg, 2);
  j["latency_ms"] = r.verified() ? jsonNumber(r.group->status.latencyMs, 1) : nullptr;
  j["reproj_rms_px"] = r.verified() ? jsonNumber(r.group->quality.reprojRmsPx, 2) : nullptr;
  if (!truth_.empty()) {
    j["true_x_mm"] = c ? jsonNumber(c->truth.x, 1) : nullptr;
    j["true_y_mm"] = c ? jsonNumber(c->truth.y, 1) : nullptr;
    j["true_rz_deg"] = c ? jsonNumber(c->truth.rz, 2) : nullptr;
    j["dxy_mm"] = c && c->planarMm ? jsonNumber(*c->planarMm, 1) : nullptr;
    j["drz_deg"] = c && c->rzDeg ? jsonNumber(*c->rzDeg, 2) : nullptr;
  }
  std::printf("%s\n", j.dump().c_str());
}

bool Decoder::report(const can::GroupResult& r) {
  // Another node's frames (or a future message) are no group of ours: counted, not listed.
  if (r.failure.fault == can::GroupFault::kUnknownId) {
    ++summary_.unknownIdFrames;
    return true;
  }
  ++summary_.groups;
  std::optional<Comparison> c;
  if (!r.verified())
    ++summary_.failed;
  else if (r.usable())
    ++summary_.ok;
  else
    ++summary_.invalid;
  if (r.verified()) c = compare(*r.group);
  if (options_.json)
    printJson(r, c);
  else
    printRow(r, c);
  return r.verified() || !options_.strict;
}

void Decoder::printSummary() const {
  const Summary& s = summary_;
  const double rms = s.compared > 0 ? std::sqrt(s.sumSquares / s.compared) : NAN;
  if (options_.json) {
    nlohmann::ordered_json j;
    j["groups"] = s.groups;
    j["ok"] = s.ok;
    j["invalid"] = s.invalid;
    j["failed"] = s.failed;
    j["unknown_id_frames"] = s.unknownIdFrames;
    j["compared"] = s.compared;
    j["planar_rms_mm"] = jsonNumber(rms, 2);
    j["planar_worst_mm"] = s.compared > 0 ? jsonNumber(s.worst, 2) : nullptr;
    std::printf("%s\n", j.dump().c_str());
    return;
  }
  if (s.compared > 0)
    std::printf("planar error over %d poses: RMS %.1f mm, worst %.1f mm\n", s.compared, rms,
                s.worst);
  std::printf("groups: %d (%d ok, %d invalid, %d failed verification)", s.groups, s.ok, s.invalid,
              s.failed);
  if (s.unknownIdFrames > 0) std::printf("; %d frames of other IDs ignored", s.unknownIdFrames);
  std::printf("\n");
}

int run(const Options& o) {
  const std::optional<std::uint32_t> baseId = parseBaseId(o.base);
  if (!baseId) {
    std::fprintf(stderr, "syclop-decode: --base %s: not a base ID (0x000 to 0x7F9)\n",
                 o.base.c_str());
    return kUsage;
  }
  Result<std::vector<CandumpRecord>> log = loadCandumpLog(o.log);
  if (!log) {
    std::fprintf(stderr, "syclop-decode: %s\n", log.error().message.c_str());
    return kFailure;
  }
  std::map<long, Truth> truth;
  long firstFrame = 0;
  if (!o.truth.empty()) {
    Result<std::map<long, Truth>> t = readTruth(o.truth, &firstFrame);
    if (!t) {
      std::fprintf(stderr, "syclop-decode: --truth: %s\n", t.error().message.c_str());
      return kFailure;
    }
    truth = std::move(*t);
  }

  Decoder decoder(o, std::move(truth), firstFrame);
  decoder.printHeader();
  can::GroupAssembler assembler(*baseId);
  bool stopped = false;
  for (const CandumpRecord& r : *log) {
    const std::optional<can::GroupResult> g = assembler.feed(r.frame);
    if (g && !decoder.report(*g)) {
      stopped = true;
      break;
    }
  }
  if (!stopped)
    if (const std::optional<can::GroupResult> g = assembler.finish()) stopped = !decoder.report(*g);
  decoder.printSummary();
  std::fflush(stdout);

  const Summary& s = decoder.summary();
  if (stopped) {
    std::fprintf(stderr, "syclop-decode: %s: --strict: stopped at the first failed group\n",
                 o.log.c_str());
    return kFailure;
  }
  if (s.ok + s.invalid == 0) {
    std::fprintf(stderr, "syclop-decode: %s: no group verified (%zu frames, %d failed groups)\n",
                 o.log.c_str(), log->size(), s.failed);
    return kFailure;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{
      "Decodes a candump log of syclopd's CAN bus: every group checked (CRC, length, alive "
      "counter, FrameTag, completeness) and printed, 'ok' only when it passed and the pose is "
      "valid. Exit 0 when the log was read and at least one group verified (and, with --strict, "
      "none failed); 1 otherwise; 2 for a bad command line.",
      "syclop-decode"};
  app.add_option("log", o.log, "candump -l log of the bus (a regular file)")->required();
  app.add_option("--truth", o.truth, "truth.csv of the replayed frames, or its folder");
  app.add_option("--base", o.base, "CAN base ID of the seven messages")->capture_default_str();
  app.add_flag("--strict", o.strict, "stop and exit 1 at the first group that fails a check");
  app.add_flag("--json", o.json, "one JSON object per group and a summary object, no table");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kUsage;
  }
  return run(o);
}
