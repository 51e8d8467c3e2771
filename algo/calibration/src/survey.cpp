// Bundle adjustment of frame poses and landmark positions (levenberg_marquardt.hpp), with the
// association of extracted points to landmarks redone from each result at a narrowing gate.
//
// Unknowns: 6 per used frame (x y z rx ry rz, as Pose::toVector), then 3 per surveyed landmark
// (x y z, mm). The system is dense: 20 frames and 13 free landmarks make 159 unknowns, whose
// normal matrix and Cholesky factorisation cost little next to the exact projections.
#include "syclop/algo/calibration/survey.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/algo/solving/levenberg_marquardt.hpp"

namespace syclop {

const char* surveyStatusName(SurveyStatus s) {
  switch (s) {
    case SurveyStatus::kOk:
      return "ok";
    case SurveyStatus::kTooFewFixed:
      return "fewer than three fixed landmarks";
    case SurveyStatus::kFixedCollinear:
      return "the fixed landmarks are on one line";
    case SurveyStatus::kFixedNotSeen:
      return "fewer than three fixed landmarks seen";
    case SurveyStatus::kTooFewFrames:
      return "no frame sees enough landmarks";
    case SurveyStatus::kNotConverged:
      return "the adjustment did not converge";
  }
  return "?";
}

void associateLandmarks(const SensorModel<double>& sensor, const Pose<double>& pose,
                        std::span<const Landmark> landmarks, std::span<const ImagePoint> points,
                        double gatePx, int frame, std::vector<SurveyObservation>* out) {
  const PoseTransform<double> tf(pose);
  std::vector<Vec2<double>> projected(landmarks.size());
  std::vector<bool> seen(landmarks.size(), false);
  for (size_t l = 0; l < landmarks.size(); ++l)
    seen[l] =
        projectExact<double>(sensor, tf, landmarks[l].position, &projected[l]) == Visibility::kSeen;
  const auto pixelOf = [&](size_t p) { return Vec2<double>(points[p].u, points[p].v); };
  // Each point's nearest seen landmark, to keep only mutual pairs.
  std::vector<int> nearestLandmark(points.size(), -1);
  for (size_t p = 0; p < points.size(); ++p) {
    double best = std::numeric_limits<double>::infinity();
    for (size_t l = 0; l < landmarks.size(); ++l) {
      if (!seen[l]) continue;
      const double d = (projected[l] - pixelOf(p)).squaredNorm();
      if (d < best) {
        best = d;
        nearestLandmark[p] = int(l);
      }
    }
  }
  for (size_t l = 0; l < landmarks.size(); ++l) {
    if (!seen[l]) continue;
    int nearest = -1;
    double best = gatePx * gatePx;
    for (size_t p = 0; p < points.size(); ++p) {
      const double d = (projected[l] - pixelOf(p)).squaredNorm();
      if (d <= best) {
        best = d;
        nearest = int(p);
      }
    }
    if (nearest >= 0 && nearestLandmark[size_t(nearest)] == int(l))
      out->push_back({frame, int(l), pixelOf(size_t(nearest))});
  }
}

namespace {

using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;

// Where each frame's and landmark's unknowns sit in the vector (-1: held).
struct Layout {
  std::vector<int> frameColumn;
  std::vector<int> landmarkColumn;
  int count = 0;
};

struct Problem {
  const SensorModel<double>& sensor;
  std::span<const SurveyObservation> observations;
  std::vector<bool> active;             // per observation
  std::vector<Pose<double>> poses;      // the held values (and the start)
  std::vector<Vec3<double>> positions;  // the held values (and the start)
  std::vector<bool> fixed;              // per landmark
  Layout layout;
  bool huber = true;
  double huberPx = 1;
  double unseenCost = 0;  // the cost of an observation whose landmark is out of sight
};

Pose<double> poseOf(const Problem& problem, const VecX& x, int frame) {
  const int c = problem.layout.frameColumn[size_t(frame)];
  if (c < 0) return problem.poses[size_t(frame)];
  return Pose<double>::fromVector(x.segment<kPoseParams>(c));
}

Vec3<double> positionOf(const Problem& problem, const VecX& x, int landmark) {
  const int c = problem.layout.landmarkColumn[size_t(landmark)];
  if (c < 0) return problem.positions[size_t(landmark)];
  return x.segment<3>(c);
}

struct Evaluation {
  double cost = 0;
  int seen = 0;
  std::vector<Vec2<double>> residual;  // per observation
  std::vector<bool> seenObservation;
  MatX normal;    // J^T W J
  VecX gradient;  // J^T W r
};

void evaluate(const Problem& problem, const VecX& x, bool withJacobian, Evaluation* ev) {
  const size_t n = problem.observations.size();
  ev->cost = 0;
  ev->seen = 0;
  ev->residual.assign(n, Vec2<double>::Zero());
  ev->seenObservation.assign(n, false);
  if (withJacobian) {
    ev->normal.setZero(problem.layout.count, problem.layout.count);
    ev->gradient.setZero(problem.layout.count);
  }
  for (size_t k = 0; k < n; ++k) {
    if (!problem.active[k]) continue;
    const SurveyObservation& o = problem.observations[k];
    // Only observations joining an adjusted frame to an adjusted or fixed landmark: a held
    // pose or a landmark left where the tape put it would bias the rest.
    if (problem.layout.frameColumn[size_t(o.frame)] < 0 ||
        (problem.layout.landmarkColumn[size_t(o.landmark)] < 0 &&
         !problem.fixed[size_t(o.landmark)]))
      continue;
    const PoseTransform<double> tf(poseOf(problem, x, o.frame));
    Vec2<double> px;
    Mat<double, 2, 3> jPoint;
    Mat<double, 2, kPoseParams> jPose;
    const Visibility vis =
        projectExact<double>(problem.sensor, tf, positionOf(problem, x, o.landmark), &px,
                             withJacobian ? &jPoint : nullptr, withJacobian ? &jPose : nullptr);
    if (vis != Visibility::kSeen || !px.allFinite()) {
      ev->cost += problem.unseenCost;
      continue;
    }
    const Vec2<double> r = px - o.pixel;
    ev->residual[k] = r;
    ev->seenObservation[k] = true;
    ++ev->seen;
    const double s = r.squaredNorm();
    const double d = problem.huberPx;
    double rho = s;
    double w = 1;
    if (problem.huber && s > d * d) {
      const double norm = std::sqrt(s);
      rho = 2 * d * norm - d * d;
      w = d / norm;
    }
    ev->cost += 0.5 * rho;
    if (!withJacobian) continue;
    if (!jPoint.allFinite() || !jPose.allFinite()) continue;
    // The observation's 9 columns: its frame's pose (6), its landmark's position (3).
    Mat<double, 2, 9> j;
    j.leftCols<kPoseParams>() = jPose;
    j.rightCols<3>() = jPoint;
    std::array<int, 9> column;
    const int fc = problem.layout.frameColumn[size_t(o.frame)];
    const int lc = problem.layout.landmarkColumn[size_t(o.landmark)];
    for (int a = 0; a < kPoseParams; ++a) column[size_t(a)] = fc < 0 ? -1 : fc + a;
    for (int a = 0; a < 3; ++a) column[size_t(kPoseParams + a)] = lc < 0 ? -1 : lc + a;
    for (int a = 0; a < 9; ++a) {
      const int ia = column[size_t(a)];
      if (ia < 0) continue;
      ev->gradient[ia] += w * j.col(a).dot(r);
      for (int b = 0; b < 9; ++b) {
        const int ib = column[size_t(b)];
        if (ib >= 0) ev->normal(ia, ib) += w * j.col(a).dot(j.col(b));
      }
    }
  }
}

struct BundleLmProblem {
  using Point = VecX;
  const Problem& problem;

  void linearize(const VecX& x, Evaluation* out) const { evaluate(problem, x, true, out); }
  VecX moved(const VecX& x, const VecX& h) const { return x + h; }
  bool admissible(const VecX&) const { return true; }
  double toleranceCost(const Evaluation& ev) const { return ev.cost; }
};

LmRun adjust(const Problem& problem, const SurveyOptions& opt, VecX* x) {
  if (problem.layout.count == 0) return {Termination::kTooFewObservations, 0};
  return minimizeLmFrom<Evaluation>(
      BundleLmProblem{problem}, lmSettingsOf(opt), x,
      [&](const Evaluation& ev) { return ev.seen * 2 >= problem.layout.count; });
}

// Distance of p from the line through a and b (mm).
double distanceFromLine(const Vec3<double>& p, const Vec3<double>& a, const Vec3<double>& b) {
  const Vec3<double> ab = b - a;
  const double len = ab.norm();
  if (len == 0) return (p - a).norm();
  return ab.cross(p - a).norm() / len;
}

// Which frames and landmarks the observations determine; the layout of their unknowns.
Layout layoutFor(std::span<const SurveyObservation> observations, const std::vector<bool>& active,
                 const std::vector<bool>& fixed, size_t frames, const SurveyOptions& opt) {
  std::vector<int> perFrame(frames, 0);
  for (size_t k = 0; k < observations.size(); ++k)
    if (active[k]) ++perFrame[size_t(observations[k].frame)];
  std::vector<std::vector<bool>> seenIn(fixed.size(), std::vector<bool>(frames, false));
  for (size_t k = 0; k < observations.size(); ++k) {
    const SurveyObservation& o = observations[k];
    if (active[k] && perFrame[size_t(o.frame)] >= opt.minFrameObservations)
      seenIn[size_t(o.landmark)][size_t(o.frame)] = true;
  }
  Layout layout;
  layout.frameColumn.assign(frames, -1);
  layout.landmarkColumn.assign(fixed.size(), -1);
  for (size_t f = 0; f < frames; ++f) {
    if (perFrame[f] < opt.minFrameObservations) continue;
    layout.frameColumn[f] = layout.count;
    layout.count += kPoseParams;
  }
  for (size_t l = 0; l < fixed.size(); ++l) {
    const int nFrames = int(std::count(seenIn[l].begin(), seenIn[l].end(), true));
    if (fixed[l] || nFrames < opt.minLandmarkFrames) continue;
    layout.landmarkColumn[l] = layout.count;
    layout.count += 3;
  }
  return layout;
}

VecX unknownsOf(const Problem& problem) {
  VecX x(problem.layout.count);
  for (size_t f = 0; f < problem.poses.size(); ++f)
    if (problem.layout.frameColumn[f] >= 0)
      x.segment<kPoseParams>(problem.layout.frameColumn[f]) = problem.poses[f].toVector();
  for (size_t l = 0; l < problem.positions.size(); ++l)
    if (problem.layout.landmarkColumn[l] >= 0)
      x.segment<3>(problem.layout.landmarkColumn[l]) = problem.positions[l];
  return x;
}

// Writes the unknowns back into the held values, so that the next layout starts from them.
void storeUnknowns(const VecX& x, Problem* problem) {
  for (size_t f = 0; f < problem->poses.size(); ++f)
    problem->poses[f] = poseOf(*problem, x, int(f));
  for (size_t l = 0; l < problem->positions.size(); ++l)
    problem->positions[l] = positionOf(*problem, x, int(l));
}

// The observations to keep: seen, and within max(outlierPx, outlierSigmas x the RMS of the
// better 80 %).
std::vector<bool> inliersOf(const Evaluation& ev, const std::vector<bool>& active,
                            const SurveyOptions& opt) {
  std::vector<double> norms;
  for (size_t k = 0; k < active.size(); ++k)
    if (active[k] && ev.seenObservation[k]) norms.push_back(ev.residual[k].norm());
  std::sort(norms.begin(), norms.end());
  const size_t core = std::max<size_t>(1, norms.size() * 8 / 10);
  double sum = 0;
  for (size_t k = 0; k < core && k < norms.size(); ++k) sum += norms[k] * norms[k];
  const double rmsCore = norms.empty() ? 0 : std::sqrt(sum / double(core));
  const double threshold = std::max(opt.outlierPx, opt.outlierSigmas * rmsCore);
  std::vector<bool> keep(active.size(), false);
  for (size_t k = 0; k < active.size(); ++k)
    keep[k] = active[k] && ev.seenObservation[k] && ev.residual[k].norm() <= threshold;
  return keep;
}

}  // namespace

double fixedLandmarkSpread(std::span<const Vec3<double>> fixed) {
  if (fixed.size() < 3) return 0;
  size_t a = 0;
  size_t b = 1;
  for (size_t i = 0; i < fixed.size(); ++i)
    for (size_t j = i + 1; j < fixed.size(); ++j)
      if ((fixed[i] - fixed[j]).norm() > (fixed[a] - fixed[b]).norm()) {
        a = i;
        b = j;
      }
  double spread = 0;
  for (const Vec3<double>& p : fixed)
    spread = std::max(spread, distanceFromLine(p, fixed[a], fixed[b]));
  return spread;
}

SurveyResult LandmarkSurvey::solve(std::span<const Landmark> landmarks,
                                   const std::vector<bool>& fixed,
                                   std::span<const SurveyFrame> frames) const {
  const SurveyOptions& opt = options_;
  SurveyResult out;
  out.landmarks.resize(landmarks.size());
  for (size_t f = 0; f < frames.size(); ++f) out.poses.push_back(frames[f].initialPose);
  out.frameUsed.assign(frames.size(), false);
  std::vector<Vec3<double>> fixedPoints;
  for (size_t l = 0; l < landmarks.size(); ++l) {
    out.landmarks[l].position = landmarks[l].position;
    out.landmarks[l].fixed = l < fixed.size() && fixed[l];
    if (out.landmarks[l].fixed) fixedPoints.push_back(landmarks[l].position);
  }
  if (fixedPoints.size() < 3 || fixed.size() != landmarks.size()) {
    out.status = SurveyStatus::kTooFewFixed;
    return out;
  }
  if (fixedLandmarkSpread(fixedPoints) < opt.minFixedSpreadMm) {
    out.status = SurveyStatus::kFixedCollinear;
    return out;
  }

  std::vector<SurveyObservation> observations;
  Problem problem{sensor_, {}, {}, out.poses, {}, fixed, {}, true, opt.huberPx, 0};
  for (const Landmark& l : landmarks) problem.positions.push_back(l.position);
  const SensorParams<double>& sp = sensor_.params();
  const double frame2 = double(sp.width) * sp.width + double(sp.height) * sp.height;
  problem.unseenCost = 0.5 * (2 * opt.huberPx * std::sqrt(frame2) - opt.huberPx * opt.huberPx);
  LmRun run;
  VecX x;
  Evaluation ev;
  for (size_t g = 0; g < opt.gatesPx.size(); ++g) {
    // Associate afresh from the last result (held values), at this gate.
    observations.clear();
    for (size_t f = 0; f < frames.size(); ++f) {
      std::vector<Landmark> current(landmarks.begin(), landmarks.end());
      for (size_t l = 0; l < current.size(); ++l) current[l].position = problem.positions[l];
      associateLandmarks(sensor_, problem.poses[f], current, frames[f].points, opt.gatesPx[g],
                         int(f), &observations);
    }
    problem.observations = observations;
    problem.active.assign(observations.size(), true);
    problem.huber = true;
    problem.layout = layoutFor(observations, problem.active, fixed, frames.size(), opt);
    x = unknownsOf(problem);
    run = adjust(problem, opt, &x);
    out.iterations += run.iterations;
    storeUnknowns(x, &problem);
    // Then, at the last gate, the outliers out and the squared loss on the rest until settled.
    const bool last = g + 1 == opt.gatesPx.size();
    for (int pass = 0; last && pass < opt.maxOutlierPasses && converged(run.termination); ++pass) {
      problem.active.assign(observations.size(), true);
      evaluate(problem, x, false, &ev);
      const std::vector<bool> keep = inliersOf(ev, problem.active, opt);
      const bool settled = pass > 0 && keep == problem.active;
      problem.active = keep;
      if (settled) break;
      problem.huber = false;
      problem.layout = layoutFor(observations, problem.active, fixed, frames.size(), opt);
      x = unknownsOf(problem);
      run = adjust(problem, opt, &x);
      out.iterations += run.iterations;
      storeUnknowns(x, &problem);
    }
  }
  out.termination = run.termination;
  out.poses = problem.poses;
  out.observations = observations;

  int fixedSeen = 0;
  for (size_t f = 0; f < frames.size(); ++f) out.frameUsed[f] = problem.layout.frameColumn[f] >= 0;
  if (problem.layout.count == 0 ||
      std::none_of(out.frameUsed.begin(), out.frameUsed.end(), [](bool u) { return u; })) {
    out.status = SurveyStatus::kTooFewFrames;
    return out;
  }

  // Residuals of every observation; statistics and covariance over the inliers.
  std::vector<bool> inlier = problem.active;
  problem.active.assign(observations.size(), true);
  evaluate(problem, x, false, &ev);
  problem.active = inlier;
  Evaluation fin;
  evaluate(problem, x, true, &fin);
  out.residualPx = ev.residual;
  out.inlier.assign(observations.size(), false);
  double sumSq = 0;
  std::vector<double> landmarkSumSq(landmarks.size(), 0);
  std::vector<std::vector<bool>> landmarkFrames(landmarks.size(),
                                                std::vector<bool>(frames.size(), false));
  for (size_t k = 0; k < observations.size(); ++k) {
    const SurveyObservation& o = observations[k];
    out.inlier[k] = inlier[k] && fin.seenObservation[k] && out.frameUsed[size_t(o.frame)];
    if (!ev.seenObservation[k])
      out.residualPx[k] = Vec2<double>::Constant(std::numeric_limits<double>::infinity());
    if (!out.inlier[k]) continue;
    ++out.inliers;
    const double s = out.residualPx[k].squaredNorm();
    sumSq += s;
    landmarkSumSq[size_t(o.landmark)] += s;
    landmarkFrames[size_t(o.landmark)][size_t(o.frame)] = true;
  }
  out.rmsPx = out.inliers ? std::sqrt(sumSq / out.inliers) : 0;
  const int dof = 2 * out.inliers - problem.layout.count;
  out.sigmaPx = dof > 0 ? std::sqrt(sumSq / dof) : 0;
  // The inverse of the normal matrix: times sigma^2, the covariance.
  MatX inverse = MatX::Constant(problem.layout.count, problem.layout.count,
                                std::numeric_limits<double>::infinity());
  const Eigen::LDLT<MatX> ldlt(fin.normal);
  if (ldlt.info() == Eigen::Success)
    inverse = ldlt.solve(MatX::Identity(problem.layout.count, problem.layout.count));
  const MatX covariance =
      ldlt.info() == Eigen::Success ? MatX(out.sigmaPx * out.sigmaPx * inverse) : inverse;

  // The used frames' planar pose variance: here, and with every landmark exact (a frame's own
  // block of the normal matrix, its observations alone).
  double withMap = 0, exact = 0;
  int used = 0;
  for (size_t f = 0; f < frames.size(); ++f) {
    const int c = problem.layout.frameColumn[f];
    if (c < 0) continue;
    ++used;
    withMap += inverse(c, c) + inverse(c + 1, c + 1);
    const Mat<double, kPoseParams, kPoseParams> own =
        fin.normal.block<kPoseParams, kPoseParams>(c, c).inverse();
    exact += own(0, 0) + own(1, 1);
  }
  if (exact > 0 && std::isfinite(withMap)) {
    out.mapCost = std::sqrt(std::max(withMap / exact, 1.0)) - 1;
    const double excess = (1 + out.mapCost) * (1 + out.mapCost) - 1;
    const double target = (1 + opt.mapCostTarget) * (1 + opt.mapCostTarget) - 1;
    out.framesForTarget = target > 0 ? int(std::ceil(used * excess / target)) : 0;
  }

  for (size_t l = 0; l < landmarks.size(); ++l) {
    SurveyedLandmark& s = out.landmarks[l];
    s.position = problem.positions[l];
    s.correction = s.position - landmarks[l].position;
    s.frames = int(std::count(landmarkFrames[l].begin(), landmarkFrames[l].end(), true));
    // Of this landmark's inlier observations: how many there are is not kept, so the RMS uses
    // the sum over its frames' observations (one per frame).
    s.rmsPx = s.frames ? std::sqrt(landmarkSumSq[l] / s.frames) : 0;
    if (s.fixed && s.frames > 0) ++fixedSeen;
    const int c = problem.layout.landmarkColumn[l];
    s.surveyed = c >= 0;
    if (s.fixed) continue;
    if (!s.surveyed) {
      s.covariance = Mat3<double>::Identity() * std::numeric_limits<double>::infinity();
      s.sigmaMm = std::numeric_limits<double>::infinity();
      continue;
    }
    s.covariance = covariance.block<3, 3>(c, c);
    s.sigmaMm = std::sqrt(s.covariance.diagonal().maxCoeff());
  }
  if (fixedSeen < 3)
    out.status = SurveyStatus::kFixedNotSeen;
  else if (!converged(run.termination))
    out.status = SurveyStatus::kNotConverged;
  else
    out.status = SurveyStatus::kOk;
  return out;
}

}  // namespace syclop
