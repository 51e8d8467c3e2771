// The localization pipeline: extraction, base scan, fine search, refinement, LM (SPEC §7).
#include "syclop/algo/localizer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "syclop/algo/camera.hpp"
#include "syclop/algo/exact_model.hpp"
#include "syclop/algo/virtual_model.hpp"

namespace syclop {

namespace {

using Clock = std::chrono::steady_clock;
double microsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

LocalizeStatus statusOf(PoseRejection r) {
  switch (r) {
    case PoseRejection::kNone:
      return LocalizeStatus::kOk;
    case PoseRejection::kNotConverged:
    case PoseRejection::kDiverged:
      return LocalizeStatus::kDiverged;
    case PoseRejection::kTooFewInliers:
      return LocalizeStatus::kTooFewPoints;
    case PoseRejection::kPointNotSeen:
      return LocalizeStatus::kNoMatch;
    case PoseRejection::kIllConditioned:
      return LocalizeStatus::kIllPosed;
    case PoseRejection::kRmsTooHigh:
      return LocalizeStatus::kHighRms;
  }
  return LocalizeStatus::kDiverged;
}

}  // namespace

const char* localizeStatusName(LocalizeStatus s) {
  switch (s) {
    case LocalizeStatus::kOk:
      return "ok";
    case LocalizeStatus::kBadFrame:
      return "bad frame";
    case LocalizeStatus::kTooFewPoints:
      return "too few points";
    case LocalizeStatus::kNoMatch:
      return "no match";
    case LocalizeStatus::kAmbiguous:
      return "ambiguous";
    case LocalizeStatus::kDiverged:
      return "diverged";
    case LocalizeStatus::kHighRms:
      return "high rms";
    case LocalizeStatus::kIllPosed:
      return "ill-posed";
  }
  return "?";
}

Localizer::Localizer(const SensorModel<double>& sensor, std::span<const Landmark> landmarks,
                     const ImageBaseView& base, const LocalizerConfig& config)
    : sensor_(sensor),
      base_(base),
      config_(config),
      extractor_(sensor, config.extractor),
      solver_(sensor, config.solver),
      kernel_(&HausdorffKernel::best()) {
  nLandmarks_ = int(std::min<size_t>(landmarks.size(), kEntryPoints));
  for (int i = 0; i < nLandmarks_; ++i) landmarks_[i] = landmarks[i];
  projectPinhole(sensor.params(), sensor.params().ct, &apexPx_);
  // Which way a turn of the sensor about its axis turns the image about the apex image: the
  // sign depends on the camera looking up at a mirror (image mirrored), so measure it.
  const Vec3<double> probe(1000, 0, -60);
  Vec2<double> a, b;
  Pose<double> p;
  projectVirtual(sensor_, PoseTransform<double>(p), probe, &a);
  p.r.z() = 0.01;
  projectVirtual(sensor_, PoseTransform<double>(p), probe, &b);
  const double angA = std::atan2(a.y() - apexPx_.y(), a.x() - apexPx_.x());
  const double angB = std::atan2(b.y() - apexPx_.y(), b.x() - apexPx_.x());
  imageTurn_ = std::remainder(angB - angA, 2 * kPi<double>) > 0 ? 1 : -1;
}

void Localizer::projectModel(double x, double y, double rz,
                             std::array<Point16, kEntryPoints>* out) const {
  Pose<double> p;
  p.t << x, y, base_.grid.z;
  p.r << 0, 0, rz;
  const PoseTransform<double> tf(p);
  out->fill(kNotSeen);
  for (int i = 0; i < nLandmarks_; ++i) {
    Vec2<double> px;
    if (projectVirtual(sensor_, tf, landmarks_[i].position, &px) == Visibility::kSeen)
      quantizePoint(px.x(), px.y(), &(*out)[i]);
  }
}

std::int32_t Localizer::score(const std::array<Point16, kEntryPoints>& model,
                              std::int32_t bound) const {
  const int kImage = std::min(config_.imageRank, image_.size());
  return kernel_->partialSymmetricSq(PointSet16{model.data(), kEntryPoints}, image_.view(),
                                     config_.modelRank, kImage, bound);
}

// The base is coarse (500 mm windows): about a window's pose, a 100 mm grid of positions, each
// with a range of orientations. Orientations come cheaply: turning the sensor about its axis
// turns the image about the apex image, so one projection per position serves them all (the
// small tilt and distortion offsets make this approximate, well within what the search needs).
Localizer::Hypothesis Localizer::fineSearch(double xc, double yc, double rzc) const {
  Hypothesis best;
  const int nSteps = int(std::floor(config_.fineHalfMm / config_.fineStepMm + 1e-9));
  const int nYaw = int(std::floor(config_.fineYawHalfDeg / config_.fineYawStepDeg + 1e-9));
  std::array<Point16, kEntryPoints> atZero, model;
  for (int ix = -nSteps; ix <= nSteps; ++ix)
    for (int iy = -nSteps; iy <= nSteps; ++iy) {
      const double x = xc + ix * config_.fineStepMm, y = yc + iy * config_.fineStepMm;
      projectModel(x, y, rzc, &atZero);
      for (int k = -nYaw; k <= nYaw; ++k) {
        const double dyaw = degToRad(k * config_.fineYawStepDeg);
        const double c = std::cos(imageTurn_ * dyaw), s = std::sin(imageTurn_ * dyaw);
        model.fill(kNotSeen);
        for (int i = 0; i < nLandmarks_; ++i) {
          if (!isSeen(atZero[i])) continue;
          const double du = toPixels(atZero[i].x) - apexPx_.x();
          const double dv = toPixels(atZero[i].y) - apexPx_.y();
          quantizePoint(apexPx_.x() + c * du - s * dv, apexPx_.y() + s * du + c * dv, &model[i]);
        }
        const std::int32_t sc = score(model, best.scoreSq);
        if (sc < best.scoreSq) best = {x, y, rzc + dyaw, sc};
      }
    }
  return best;
}

// The paper's refinement (SPEC §7): a 100 mm window sampled every 25 mm, then a 50 mm window
// every 12.5 mm about the best sample; at each sample only the orientation is optimised.
Localizer::Hypothesis Localizer::refine(const Hypothesis& start) const {
  Hypothesis best = start;
  struct Stage {
    double halfMm, stepMm, yawHalfDeg, yawStepDeg;
  };
  const Stage stages[2] = {{50, 25, 1.0, 0.25}, {25, 12.5, 0.25, 0.0625}};
  std::array<Point16, kEntryPoints> model;
  for (const Stage& st : stages) {
    const Hypothesis centre = best;
    best.scoreSq = kNoMatchSq;
    const int n = int(std::lround(st.halfMm / st.stepMm));
    const int nYaw = int(std::lround(st.yawHalfDeg / st.yawStepDeg));
    for (int ix = -n; ix <= n; ++ix)
      for (int iy = -n; iy <= n; ++iy)
        for (int k = -nYaw; k <= nYaw; ++k) {
          const double x = centre.x + ix * st.stepMm, y = centre.y + iy * st.stepMm;
          const double rz = centre.rz + degToRad(k * st.yawStepDeg);
          projectModel(x, y, rz, &model);
          const std::int32_t sc = score(model, best.scoreSq);
          if (sc < best.scoreSq) best = {x, y, rz, sc};
        }
    if (best.scoreSq == kNoMatchSq) best = centre;
  }
  return best;
}

bool Localizer::solveFrom(const Pose<double>& start, LocalizeResult* result) const {
  Pose<double> pose = start;
  // Match, solve, and match again from the solution: landmarks too far off at the start to be
  // matched come in on the later rounds.
  constexpr int kRounds = 3;
  for (int round = 0; round < kRounds; ++round) {
    const std::int32_t gateSq =
        pixelsToDistSq(round == 0 ? config_.startGatePx : config_.matchGatePx);
    std::array<Point16, kEntryPoints> model;
    model.fill(kNotSeen);
    const PoseTransform<double> tf(pose);
    for (int i = 0; i < nLandmarks_; ++i) {
      Vec2<double> px;
      if (projectExact(sensor_, tf, landmarks_[i].position, &px) == Visibility::kSeen)
        quantizePoint(px.x(), px.y(), &model[i]);
    }
    std::array<ModelMatch, kEntryPoints> matches;
    matchModelPoints(PointSet16{model.data(), kEntryPoints}, image_.view(), matches);
    std::array<Correspondence, kEntryPoints> corr;
    int n = 0;
    for (int i = 0; i < nLandmarks_; ++i) {
      const ModelMatch& m = matches[i];
      if (m.image < 0 || !m.mutual || m.distSq > gateSq) continue;
      corr[n++] = {Vec2<double>(points_[m.image].u, points_[m.image].v), landmarks_[i].position};
    }
    // Six matches (twelve residuals) let a first round move towards the pose; a trusted one
    // needs the solver's minimum.
    if (n < (round == 0 ? 6 : config_.solver.minInliers)) {
      result->status = LocalizeStatus::kTooFewPoints;
      return false;
    }
    const PoseSolution sol = solver_.solve(std::span<const Correspondence>(corr.data(), n), pose);
    result->pose = sol.pose;
    result->covariance = sol.covariance;
    result->rmsPx = sol.rmsPx;
    result->inliers = sol.inliers;
    result->valid = sol.valid;
    result->status = statusOf(sol.rejection);
    // A first round from a rough start may stop short (iteration limit, too few inliers) yet
    // land near the pose: matching again from there is what the next round is for. Only the
    // last round's verdict counts, and a run-away first round ends it.
    if (sol.rejection == PoseRejection::kDiverged) return false;
    if (round == kRounds - 1) return sol.valid;
    pose = sol.pose;
  }
  return false;
}

LocalizeResult Localizer::locate(const ImageView& frame, const Pose<double>* prior) {
  LocalizeResult r;
  auto t0 = Clock::now();
  nPoints_ = extractor_.extract(frame, points_);
  r.extractUs = microsSince(t0);
  if (nPoints_ < 0) {
    nPoints_ = 0;
    r.status = LocalizeStatus::kBadFrame;
    return r;
  }
  return locateFromPoints(r, prior);
}

LocalizeResult Localizer::locatePoints(std::span<const ImagePoint> points,
                                       const Pose<double>* prior) {
  nPoints_ = int(std::min(points.size(), points_.size()));
  std::copy_n(points.begin(), nPoints_, points_.begin());
  return locateFromPoints(LocalizeResult{}, prior);
}

LocalizeResult Localizer::locateFromPoints(LocalizeResult r, const Pose<double>* prior) {
  r.extracted = nPoints_;
  image_.clear();
  for (int i = 0; i < nPoints_; ++i) image_.push(points_[i].u, points_[i].v);
  if (nPoints_ < config_.minPoints) {
    r.status = LocalizeStatus::kTooFewPoints;
    return r;
  }
  auto t0 = Clock::now();

  if (prior != nullptr) {
    LocalizeResult tr = r;
    const bool ok = solveFrom(*prior, &tr);
    tr.solveUs = microsSince(t0);
    if (ok && (tr.pose.t - prior->t).norm() <= config_.trackMaxStepMm) {
      tr.tracked = true;
      return tr;
    }
  }

  // Global search: the base scan gives candidate windows; each is searched finely.
  t0 = Clock::now();
  ScanParams sp;
  sp.modelRank = config_.modelRank;
  sp.imageRank = std::min(config_.imageRank, image_.size());
  // The best orientation of every base position (the positions' orientations are contiguous),
  // so that one position scoring well at several orientations cannot crowd out the others.
  struct Window {
    std::size_t entry = 0;
    std::int32_t scoreSq = kNoMatchSq;
  };
  std::array<Window, kMaxWindows> windows{};
  int nWindows = 0;
  const std::size_t perPosition = std::size_t(base_.grid.orientations);
  for (std::size_t pos = 0; pos * perPosition < base_.entries.size(); ++pos) {
    const ScanResult scan =
        kernel_->scan(base_.entries.subspan(pos * perPosition, perPosition), image_.view(), sp);
    if (scan.count == 0) continue;
    const Window w{pos * perPosition + std::size_t(scan.best[0].entry), scan.best[0].scoreSq};
    // Keep the `windows` best, sorted.
    int at = std::min(nWindows, config_.windows);
    while (at > 0 && windows[at - 1].scoreSq > w.scoreSq) {
      if (at < config_.windows) windows[at] = windows[at - 1];
      --at;
    }
    if (at < config_.windows) {
      windows[at] = w;
      nWindows = std::min(nWindows + 1, config_.windows);
    }
  }
  std::array<Hypothesis, kMaxWindows> hyps;
  int nHyps = 0;
  for (int c = 0; c < nWindows; ++c) {
    const Pose<double> p = base_.grid.pose(windows[c].entry);
    hyps[nHyps++] = fineSearch(p.t.x(), p.t.y(), p.r.z());
  }
  std::sort(hyps.begin(), hyps.begin() + nHyps,
            [](const Hypothesis& a, const Hypothesis& b) { return a.scoreSq < b.scoreSq; });
  r.searchUs = microsSince(t0);
  if (nHyps == 0 || hyps[0].scoreSq == kNoMatchSq) {
    r.status = LocalizeStatus::kNoMatch;
    return r;
  }

  // The best hypotheses are refined and solved in turn: the Hausdorff score ranks them, the
  // solve decides (a pose explaining more landmarks, then a lower RMS, wins). Two trusted poses
  // far apart that explain about as many landmarks are ambiguous.
  LocalizeResult best = r, runnerUp = r;
  best.valid = runnerUp.valid = false;
  for (int h = 0; h < nHyps && h < config_.verify; ++h) {
    if (hyps[h].scoreSq == kNoMatchSq) break;
    // Stop once a pose is trusted and the next hypothesis scores clearly worse.
    if (best.valid && double(hyps[h].scoreSq) >
                          config_.ambiguityRatio * config_.ambiguityRatio * double(hyps[0].scoreSq))
      break;
    t0 = Clock::now();
    const Hypothesis refined = refine(hyps[h]);
    r.refineUs += microsSince(t0);
    t0 = Clock::now();
    Pose<double> start;
    start.t << refined.x, refined.y, base_.grid.z;
    start.r << 0, 0, refined.rz;
    LocalizeResult trial = r;
    solveFrom(start, &trial);
    r.solveUs += microsSince(t0);
    const bool better =
        trial.valid && (!best.valid || trial.inliers > best.inliers ||
                        (trial.inliers == best.inliers && trial.rmsPx < best.rmsPx));
    if (better) {
      if (best.valid) runnerUp = best;
      best = trial;
    } else if (trial.valid && !runnerUp.valid) {
      runnerUp = trial;
    }
    if (h == 0 && !best.valid) best = trial;  // keep the first failure's reason
  }
  best.extractUs = r.extractUs, best.searchUs = r.searchUs;
  best.refineUs = r.refineUs, best.solveUs = r.solveUs;
  if (best.valid && runnerUp.valid && runnerUp.inliers + 1 >= best.inliers &&
      (runnerUp.pose.t - best.pose.t).head<2>().norm() > config_.ambiguityMm) {
    best.valid = false;
    best.status = LocalizeStatus::kAmbiguous;
  }
  return best;
}

}  // namespace syclop
