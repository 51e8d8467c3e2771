// syclop-decode: a candump log of syclopd's bus, E2E-checked and assembled into groups, one line
// per group; with --truth, the recorded truth and the errors beside each pose.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "syclop/hal/can_protocol.hpp"
#include "syclop/hal/candump_log.hpp"
#include "syclop/hal/truth_file.hpp"

namespace {

using namespace syclop;

struct Truth {
  double v[6];  // x y z (mm) rx ry rz (degrees)
};

// truth.csv through hal's reader; `path` is the file or its folder.
bool readTruth(std::string path, std::map<long, Truth>* out, long* first) {
  const std::string suffix = "truth.csv";
  if (path.size() >= suffix.size() &&
      path.compare(path.size() - suffix.size(), suffix.size(), suffix) == 0)
    path = path.size() == suffix.size() ? "." : path.substr(0, path.size() - suffix.size() - 1);
  Result<std::vector<TruthPose>> truth = loadTruth(path);
  if (!truth) {
    std::fprintf(stderr, "syclop-decode: %s\n", truth.error().message.c_str());
    return false;
  }
  *first = truth->empty() ? 0 : truth->front().frame;
  for (const TruthPose& t : *truth)
    (*out)[t.frame] = {{t.pose.t.x(), t.pose.t.y(), t.pose.t.z(), radToDeg(t.pose.r.x()),
                        radToDeg(t.pose.r.y()), radToDeg(t.pose.r.z())}};
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string logPath, truthPath;
  std::uint32_t baseId = can::kDefaultBaseId;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--truth") && i + 1 < argc) {
      truthPath = argv[++i];
    } else if (!std::strcmp(argv[i], "--base") && i + 1 < argc) {
      baseId = std::uint32_t(std::strtoul(argv[++i], nullptr, 0));
    } else if (argv[i][0] != '-' && logPath.empty()) {
      logPath = argv[i];
    } else {
      std::fputs("usage: syclop-decode LOG [--truth FOLDER/truth.csv] [--base 0x680]\n", stderr);
      return 2;
    }
  }
  if (logPath.empty()) {
    std::fputs("usage: syclop-decode LOG [--truth FOLDER/truth.csv] [--base 0x680]\n", stderr);
    return 2;
  }
  Result<std::vector<CandumpRecord>> log = loadCandumpLog(logPath);
  if (!log) {
    std::fprintf(stderr, "syclop-decode: %s\n", log.error().message.c_str());
    return 1;
  }
  std::map<long, Truth> truth;
  long firstFrame = 0;
  if (!truthPath.empty() && !readTruth(truthPath, &truth, &firstFrame)) return 1;

  std::printf("%6s %-14s %9s %9s %7s %7s %7s %7s", "seq", "status", "x_mm", "y_mm", "z_mm",
              "rx_deg", "ry_deg", "rz_deg");
  if (!truth.empty())
    std::printf(" | %9s %9s %7s  %8s %7s", "true_x", "true_y", "true_rz", "dxy_mm", "drz_deg");
  std::printf("\n");

  can::E2eChecker checker(baseId);
  can::PoseGroup g;
  bool open = false;
  int bad = 0;
  double sumSq = 0, worst = 0;
  int compared = 0;
  for (const CandumpRecord& r : *log) {
    const can::E2eResult e = checker.check(r.frame);
    if (e.status == can::E2eStatus::kNotOurs) continue;
    if (!can::isUsable(e.status)) {
      ++bad;
      continue;
    }
    switch (e.kind) {
      case can::MessageKind::kStatus:
        g = can::PoseGroup{};
        g.status = can::decodeStatus(r.frame);
        open = true;
        break;
      case can::MessageKind::kPoseXy:
        g.xy = can::decodePoseXy(r.frame);
        break;
      case can::MessageKind::kPoseZRz:
        g.zRz = can::decodePoseZRz(r.frame);
        break;
      case can::MessageKind::kPoseTilt:
        g.tilt = can::decodePoseTilt(r.frame);
        break;
      case can::MessageKind::kSigmaPos:
        g.sigmaPos = can::decodeSigmaPos(r.frame);
        break;
      case can::MessageKind::kSigmaRot:
        g.sigmaRot = can::decodeSigmaRot(r.frame);
        break;
      case can::MessageKind::kQuality: {
        if (!open) break;
        open = false;
        g.quality = can::decodeQuality(r.frame);
        const char* reason = can::reasonName(g.status.reason);
        std::printf("%6u %-14s", g.status.frameSeq,
                    g.status.valid ? "ok" : (reason ? reason : "?"));
        if (g.status.valid)
          std::printf(" %9.1f %9.1f %7.1f %7.2f %7.2f %7.2f", g.xy.xMm, g.xy.yMm, g.zRz.zMm,
                      g.tilt.rxDeg, g.tilt.ryDeg, g.zRz.rzDeg);
        else
          std::printf(" %9s %9s %7s %7s %7s %7s", "-", "-", "-", "-", "-", "-");
        const auto t = truth.find(firstFrame + long(g.status.frameSeq));
        if (t != truth.end() && g.status.reason != can::Reason::kStopping) {
          std::printf(" | %9.1f %9.1f %7.2f", t->second.v[0], t->second.v[1], t->second.v[5]);
          if (g.status.valid) {
            const double d = std::hypot(g.xy.xMm - t->second.v[0], g.xy.yMm - t->second.v[1]);
            double drz = std::fmod(g.zRz.rzDeg - t->second.v[5] + 540.0, 360.0) - 180.0;
            std::printf("  %8.1f %7.2f", d, drz);
            sumSq += d * d;
            worst = std::max(worst, d);
            ++compared;
          }
        }
        std::printf("\n");
        break;
      }
    }
  }
  if (compared > 0)
    std::printf("planar error over %d poses: RMS %.1f mm, worst %.1f mm\n", compared,
                std::sqrt(sumSq / compared), worst);
  if (bad > 0) std::printf("%d frames failed the E2E check\n", bad);
  return 0;
}
