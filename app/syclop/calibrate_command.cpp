// `syclop calibrate --pattern FILE --nominal SENSOR IMAGE... -o SENSOR_OUT [--report DIR]`:
// detects the calibration points in every image, calibrates each image alone (the paper's
// Table 2: mean and spread) and all images jointly (the output), prints the parameter table and
// a JSON summary as the last line, and writes the sensor file.
#include "calibrate_command.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "calibrate_report.hpp"
#include "cli_common.hpp"
#include "locate_json.hpp"
#include "syclop/algo/calibration/calibrator.hpp"
#include "syclop/formats/image_io.hpp"
#include "syclop/formats/pattern_file.hpp"
#include "syclop/formats/sensor_file.hpp"

namespace syclop::cli {

namespace {

struct CalibrateArgs {
  std::string pattern, nominal, output, report, model = "exact";
  std::vector<std::string> images;
};

// Names, units and display scale (radians shown in degrees) of the calibration parameters.
struct ParamInfo {
  const char* name;
  const char* unit;
  double scale;
  const char* format;
};
constexpr ParamInfo kParams[kSensorParams] = {{"au", "px", 1, "%12.4f"},
                                              {"av", "px", 1, "%12.4f"},
                                              {"u0", "px", 1, "%12.4f"},
                                              {"v0", "px", 1, "%12.4f"},
                                              {"k1", "1/px^2", 1, "%12.4e"},
                                              {"crx", "deg", 180 / kPi<double>, "%12.5f"},
                                              {"cry", "deg", 180 / kPi<double>, "%12.5f"},
                                              {"ctx", "mm", 1, "%12.4f"},
                                              {"cty", "mm", 1, "%12.4f"},
                                              {"ctz", "mm", 1, "%12.4f"}};

std::string num(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string baseName(const std::string& path) {
  const size_t s = path.find_last_of('/');
  return s == std::string::npos ? path : path.substr(s + 1);
}

std::string stem(const std::string& path) {
  const std::string b = baseName(path);
  const size_t d = b.find_last_of('.');
  return d == std::string::npos ? b : b.substr(0, d);
}

Status makeDir(const std::string& dir) {
  if (mkdir(dir.c_str(), 0755) == 0 || errno == EEXIST) {
    struct stat st;
    if (stat(dir.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) return Ok{};
  }
  return Error{dir + ": cannot create report folder: " + std::strerror(errno)};
}

struct Loaded {
  std::string path;
  Image image;
  PatternDetection detection;
};

int runCalibrate(const CalibrateArgs& a) {
  auto pattern = loadPatternFile(a.pattern);
  if (!pattern) return fail(pattern.error());
  auto nominal = loadSensorFile(a.nominal);
  if (!nominal) return fail(nominal.error());
  if (a.model != "exact" && a.model != "virtual")
    return fail(Error{"--model '" + a.model + "': expected exact or virtual"});
  if (!a.report.empty())
    if (const Status s = makeDir(a.report); !s) return fail(s.error());

  // Detection; images where the pattern is not found are named and skipped.
  const PatternDetector detector(*pattern, *nominal);
  std::vector<Loaded> used;
  for (const std::string& path : a.images) {
    auto img = readImage(path);
    std::fflush(stdout);  // keep the messages of each image in order when both go to one file
    if (!img) {
      std::fprintf(stderr, "syclop: %s (skipped)\n", img.error().message.c_str());
      continue;
    }
    if (img->width() != nominal->width || img->height() != nominal->height) {
      std::fprintf(stderr, "syclop: %s: %d x %d image, the sensor's is %d x %d (skipped)\n",
                   path.c_str(), img->width(), img->height(), nominal->width, nominal->height);
      continue;
    }
    PatternDetection d = detector.detect(img->view());
    if (!d.found || d.points.size() < 50) {
      std::fprintf(stderr, "syclop: %s: calibration pattern not found: %s (skipped)\n",
                   path.c_str(),
                   d.found ? ("only " + std::to_string(d.points.size()) + " points").c_str()
                           : d.failure.c_str());
      continue;
    }
    std::printf("%s: %zu calibration points (%zu radial lines, %zu curves), mark at %.1f, %.1f\n",
                path.c_str(), d.points.size(), d.lines.size(), d.arcs.size(), d.markPixel.x(),
                d.markPixel.y());
    used.push_back({path, std::move(*img), std::move(d)});
  }
  if (used.empty())
    return fail(Error{"no usable calibration image: the pattern was found in none of the " +
                      std::to_string(a.images.size()) + " given"});

  std::vector<CalibrationImage> images;
  for (const Loaded& l : used) {
    CalibrationImage ci;
    ci.points = l.detection.points;
    ci.initialPose.r.z() = l.detection.yaw;
    images.push_back(std::move(ci));
  }
  CalibratorOptions opt;
  opt.model = a.model == "exact" ? ProjectionModel::kExact : ProjectionModel::kVirtual;
  const Calibrator calibrator(*nominal, opt);
  const CalibrationStudy st = calibrateStudy(calibrator, images);
  const CalibrationResult& joint = st.joint;
  if (!joint.converged)
    return fail(Error{"calibration did not converge (" +
                      std::string(terminationName(joint.termination)) + ")"});

  // The parameter table: the joint solution (written) beside the paper's per-image protocol,
  // with the standard error of the image mean (image SD / sqrt(images)) to compare with sigma.
  const auto jv = joint.sensor.calibVector();
  const auto nv = nominal->calibVector();
  const Mat<double, kSensorParams, 1> meanError =
      st.spread / std::sqrt(double(std::max(st.averaged, 1)));
  std::printf(
      "\n%d sensor parameters calibrated; the 11th, the camera's rotation about the cone axis, is\n"
      "not observable (the mirror is a solid of revolution) and stays 0 (SPEC §1)\n",
      kSensorParams);
  std::printf("%-4s %-7s %12s %12s %12s %12s %12s %12s\n", "", "unit", "joint", "sigma", "nominal",
              "image mean", "image SD", "mean s.e.");
  const char* const none = "           -";
  for (int k = 0; k < kSensorParams; ++k) {
    const ParamInfo& p = kParams[k];
    std::printf(
        "%-4s %-7s %s %s %s %s %s %s\n", p.name, p.unit, num(p.format, jv[k] * p.scale).c_str(),
        num(p.format, joint.sigma[k] * p.scale).c_str(), num(p.format, nv[k] * p.scale).c_str(),
        st.averaged > 0 ? num(p.format, st.mean[k] * p.scale).c_str() : none,
        st.averaged > 1 ? num(p.format, st.spread[k] * p.scale).c_str() : none,
        st.averaged > 1 ? num(p.format, meanError[k] * p.scale).c_str() : none);
  }
  std::printf(
      "\nmodel: %s; reprojection RMS %.4f px over %d of %d points (%d outliers), %d images\n",
      a.model.c_str(), joint.rmsPx, joint.inliers, joint.points, joint.points - joint.inliers,
      int(used.size()));
  for (size_t i = 0; i < used.size(); ++i) {
    const ImageCalibration& ic = joint.images[i];
    const CalibrationResult& alone = st.perImage[i];
    std::printf("  %s: RMS %.4f px (%d points); alone: %s, RMS %.4f px\n", used[i].path.c_str(),
                ic.rmsPx, ic.inliers, alone.converged ? "converged" : "not converged", alone.rmsPx);
  }
  // The worst residuals of the joint solve.
  struct Worst {
    double norm;
    size_t image, point;
  };
  std::vector<Worst> worst;
  for (size_t i = 0; i < used.size(); ++i)
    for (size_t k = 0; k < joint.images[i].residual.size(); ++k)
      worst.push_back({joint.images[i].residual[k].norm(), i, k});
  std::sort(worst.begin(), worst.end(),
            [](const Worst& x, const Worst& y) { return x.norm > y.norm; });
  std::printf("worst residuals:\n");
  for (size_t w = 0; w < std::min<size_t>(5, worst.size()); ++w) {
    const CalibrationPoint& cp = used[worst[w].image].detection.points[worst[w].point];
    std::printf("  %.4f px  %s  face %s column %d row %d at %.1f, %.1f%s\n", worst[w].norm,
                used[worst[w].image].path.c_str(), pattern->faces[size_t(cp.face)].name.c_str(),
                cp.column, cp.row, cp.pixel.x(), cp.pixel.y(),
                joint.images[worst[w].image].inlier[worst[w].point] ? "" : " (outlier)");
  }
  // Which of the two is kept, and why: the joint solve fits one sensor to every point, while
  // each single-image solve spends its points on its own sensor, so the mean of those is the
  // less precise (its standard error is the larger) wherever the images' errors dominate.
  std::printf("output: the joint solution (one sensor, one box pose per image)");
  if (st.averaged > 1) {
    int smaller = 0;
    int free = 0;
    double worstZ = 0;
    for (int k = 0; k < kSensorParams; ++k) {
      if (!(joint.sigma[k] > 0)) continue;
      ++free;
      smaller += joint.sigma[k] < meanError[k];
      worstZ = std::max(worstZ, std::abs(st.mean[k] - jv[k]) / (meanError[k] + joint.sigma[k]));
    }
    std::printf(
        ", not the image mean:\n  its sigma is below the mean's standard error (image SD / "
        "sqrt(images)) for %d of %d parameters,\n  and the two agree within %.2f of their "
        "combined uncertainty",
        smaller, free, worstZ);
  }
  std::printf("\nobservability: reciprocal condition %.2e of the scaled normal matrix\n",
              joint.reciprocalCondition);
  // The principal point trades off with the camera tilt and the apex's lateral offset, most for
  // k1 near -3e-7 (README, Calibration); more images are the remedy (sigma ~ 1 / sqrt(images)).
  constexpr double kPrincipalPointSigmaPx = 0.5 / 3;  // a third of the 0.5 px target
  std::string weak;
  for (const int k : {int(kU0), int(kV0)})
    if (joint.sigma[k] > kPrincipalPointSigmaPx)
      weak += std::string(weak.empty() ? "" : ", ") + "sigma(" + kParams[k].name + ") " +
              num("%.2f", joint.sigma[k]) + " px";
  if (!weak.empty())
    std::printf(
        "note: %s:\n  for this sensor the principal point trades off with the camera tilt; "
        "grab more images\n  (sigma falls as 1 / sqrt(images)) and calibrate again on all of "
        "them\n",
        weak.c_str());

  const std::string comment = "Calibrated by syclop calibrate from " + std::to_string(used.size()) +
                              " image(s) of " + a.pattern + ", " + a.model +
                              " model, reprojection RMS " + num("%.4f", joint.rmsPx) + " px over " +
                              std::to_string(joint.inliers) + " points.";
  if (const Status s = writeSensorFile(a.output, joint.sensor, comment); !s) return fail(s.error());
  std::printf("wrote %s\n", a.output.c_str());

  if (!a.report.empty()) {
    std::vector<ReportImage> rep;
    for (size_t i = 0; i < used.size(); ++i)
      rep.push_back({baseName(used[i].path), &used[i].image, &used[i].detection, &joint.images[i]});
    for (size_t i = 0; i < used.size(); ++i) {
      const std::string overlay = a.report + "/" + stem(used[i].path) + "-overlay";
      if (const Status s = writeOverlay(overlay, rep[i], 200); !s) return fail(s.error());
    }
    if (const Status s = writeResidualPlots(a.report, rep, joint.rmsPx); !s) return fail(s.error());
    std::printf("report: %s (%zu overlays, residuals, residual-norm; PNG and SVG)\n",
                a.report.c_str(), used.size());
  }
  nlohmann::ordered_json summary;
  summary["rms_px"] = jsonNumber(joint.rmsPx, 6);
  summary["images"] = used.size();
  summary["points"] = joint.inliers;
  std::printf("%s\n", summary.dump().c_str());
  return 0;
}

}  // namespace

void addCalibrateCommand(CLI::App& app, std::function<int()>* run) {
  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate", "Calibrate the sensor from images of the calibration box (paper §3, SPEC §6)");
  cmd->add_option("--pattern", a->pattern, "Pattern file (board/maps/calib-box/pattern.toml)")
      ->required();
  cmd->add_option("--nominal", a->nominal, "Nominal sensor file: the starting point")->required();
  cmd->add_option("images", a->images, "Calibration images (PGM or PNG)")->required();
  cmd->add_option("-o,--output", a->output, "Sensor file to write")->required();
  cmd->add_option(
      "--report", a->report,
      "Folder for the report: an overlay per image, residuals and residual-norm (PNG and SVG)");
  cmd->add_option("--model", a->model,
                  "Projection model of the fit: exact (SPEC §4) or virtual (SPEC §3)")
      ->capture_default_str();
  cmd->callback([a, run] { *run = [a] { return runCalibrate(*a); }; });
}

}  // namespace syclop::cli
