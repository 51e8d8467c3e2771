// Robust Levenberg-Marquardt over the six pose parameters (SPEC §7 "Spatial localization").
//
// Cost F(x) = 1/2 sum_i rho(|r_i(x)|^2), r_i = project(x, P_i) - observed_i (pixels), minimized
// by the shared minimizer (levenberg_marquardt.hpp) on fixed-size matrices.
#include "syclop/algo/solving/pose_solver.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"
#include "syclop/algo/solving/levenberg_marquardt.hpp"

namespace syclop {
namespace {

using Vec6 = Mat<double, 6, 1>;
using Mat6 = Mat<double, 6, 6>;
using Mat26 = Mat<double, 2, 6>;
using Mask = std::array<bool, kMaxCorrespondences>;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxRefits = 3;

struct LossValue {
  double rho;     // rho(s)
  double weight;  // rho'(s)
};

LossValue evalLoss(RobustLoss loss, double s, double delta) {
  switch (loss) {
    case RobustLoss::kSquared:
      break;
    case RobustLoss::kHuber:
      if (s > delta * delta) {
        const double r = std::sqrt(s);
        return {2 * delta * r - delta * delta, delta / r};
      }
      break;
    case RobustLoss::kCauchy: {
      const double d2 = delta * delta;
      return {d2 * std::log1p(s / d2), 1 / (1 + s / d2)};
    }
  }
  return {s, 1};
}

// Everything one evaluation at a pose yields, for the active matches.
struct Linearization {
  std::array<Vec2<double>, kMaxCorrespondences> residual;
  std::array<Mat26, kMaxCorrespondences> jacobian;  // d(pixel)/d(pose)
  std::array<double, kMaxCorrespondences> weight;   // rho'(|r|^2)
  Mask seen;
  Mat6 normal;        // A = J^T W J
  Vec6 gradient;      // g = J^T W r
  double cost;        // F
  double unseenCost;  // the part of F due to landmarks out of sight
  int seenCount;
};

// What a solve needs besides the pose: the inputs and the loss.
struct Problem {
  const SensorModel<double>& model;
  const PoseSolverOptions& opt;
  std::span<const Correspondence> matches;
  double unseenCost;  // F's share of a landmark the pose cannot see
};

Visibility projectWith(const Problem& problem, const PoseTransform<double>& tf,
                       const Vec3<double>& pw, Vec2<double>* px, Mat26* jPose) {
  if (problem.opt.model == ProjectionModel::kExact)
    return projectExact<double>(problem.model, tf, pw, px, nullptr, jPose);
  return projectVirtual<double>(problem.model, tf, pw, px, nullptr, jPose);
}

void evaluate(const Problem& problem, const Mask& active, const Pose<double>& x,
              Linearization* lin) {
  const PoseTransform<double> tf(x);
  lin->normal.setZero();
  lin->gradient.setZero();
  lin->cost = 0;
  lin->unseenCost = 0;
  lin->seenCount = 0;
  for (size_t i = 0; i < problem.matches.size(); ++i) {
    lin->seen[i] = false;
    if (!active[i]) continue;
    Vec2<double> px;
    Mat26& j = lin->jacobian[i];
    if (projectWith(problem, tf, problem.matches[i].world, &px, &j) != Visibility::kSeen ||
        !px.allFinite() || !j.allFinite()) {
      lin->cost += problem.unseenCost;
      lin->unseenCost += problem.unseenCost;
      continue;
    }
    const Vec2<double> r = px - problem.matches[i].pixel;
    const LossValue l = evalLoss(problem.opt.loss, r.squaredNorm(), problem.opt.lossScalePx);
    lin->seen[i] = true;
    ++lin->seenCount;
    lin->residual[i] = r;
    lin->weight[i] = l.weight;
    lin->cost += 0.5 * l.rho;
    const Mat<double, 6, 2> wjt = l.weight * j.transpose();
    lin->normal.noalias() += wjt * j;
    lin->gradient.noalias() += wjt * r;
  }
}

// The minimizer's view of a solve over the active matches.
struct PoseLmProblem {
  using Point = Pose<double>;
  const Problem& problem;
  const Mask& active;

  void linearize(const Pose<double>& x, Linearization* out) const {
    evaluate(problem, active, x, out);
  }
  Pose<double> moved(const Pose<double>& x, const Vec6& h) const {
    return Pose<double>::fromVector(x.toVector() + h);
  }
  bool admissible(const Pose<double>&) const { return true; }
  // Landmarks out of sight add a constant to F that no step can reduce.
  double toleranceCost(const Linearization& lin) const { return lin.cost - lin.unseenCost; }
};

// Levenberg-Marquardt from *x over the active matches; *cur must hold the evaluation at *x and
// holds the one at the returned *x; *spare is scratch.
LmRun runLm(const Problem& problem, const Mask& active, Pose<double>* x, Linearization** cur,
            Linearization** spare) {
  const PoseSolverOptions& opt = problem.opt;
  // Six unknowns need three seen points.
  if ((*cur)->seenCount < 3) return {Termination::kTooFewObservations, 0};
  return minimizeLm(PoseLmProblem{problem, active}, lmSettingsOf(opt), x, cur, spare);
}

}  // namespace

namespace {

bool finiteInput(std::span<const Correspondence> matches, const Pose<double>& initial) {
  bool finite = initial.toVector().allFinite();
  for (const Correspondence& c : matches)
    finite = finite && c.pixel.allFinite() && c.world.allFinite();
  return finite;
}

bool isInlier(const Linearization& l, size_t i, double thresholdSquared) {
  return l.seen[i] && l.residual[i].squaredNorm() <= thresholdSquared;
}

// The robust solve from `initial` over every match, then refits on the inliers until the set
// settles: a first robust pass may still be pulled far enough by gross outliers to misjudge a
// borderline match, which the next pass corrects. *active ends as the last pass's matches and
// *cur as the evaluation at *x over them.
LmRun fitWithInliers(const Problem& problem, size_t n, Pose<double>* x, Mask* active,
                     Linearization** cur, Linearization** spare, int* iterations) {
  const PoseSolverOptions& opt = problem.opt;
  std::fill_n(active->begin(), n, true);
  evaluate(problem, *active, *x, *cur);
  LmRun run = runLm(problem, *active, x, cur, spare);
  *iterations = run.iterations;
  const double thresholdSquared = opt.inlierThresholdPx * opt.inlierThresholdPx;
  const Mask all = *active;
  for (int pass = 0; pass < kMaxRefits && opt.refitInliers && converged(run.termination); ++pass) {
    if (*active != all) evaluate(problem, all, *x, *cur);  // judge every match at x
    Mask inliers{};
    int count = 0;
    for (size_t i = 0; i < n; ++i) count += (inliers[i] = isInlier(**cur, i, thresholdSquared));
    if (inliers == *active || count < 3) break;
    *active = inliers;
    evaluate(problem, *active, *x, *cur);
    run = runLm(problem, *active, x, cur, spare);
    *iterations += run.iterations;
  }
  return run;
}

// Final classification of every match at x into out's statuses, residuals, inliers and RMS; the
// matches left out of the last pass are projected here, with their Jacobian in case they now
// fall within the threshold and join the inliers. Returns the inliers' normal matrix
// J^T W J and, in *weightedSum2, their sum of w r^2.
Mat6 classifyMatches(const Problem& problem, const Mask& active, const Pose<double>& x,
                     Linearization* fin, PoseSolution* out, double* weightedSum2) {
  const PoseSolverOptions& opt = problem.opt;
  const std::span<const Correspondence> matches = problem.matches;
  const size_t n = matches.size();
  const PoseTransform<double> tf(x);
  for (size_t i = 0; i < n; ++i) {
    if (active[i]) continue;
    Vec2<double> px;
    Mat26 j;
    fin->seen[i] = projectWith(problem, tf, matches[i].world, &px, &j) == Visibility::kSeen &&
                   px.allFinite() && j.allFinite();
    if (!fin->seen[i]) continue;
    fin->residual[i] = px - matches[i].pixel;
    fin->jacobian[i] = j;
    fin->weight[i] = evalLoss(opt.loss, fin->residual[i].squaredNorm(), opt.lossScalePx).weight;
  }
  const double thresholdSquared = opt.inlierThresholdPx * opt.inlierThresholdPx;
  Mat6 normal = Mat6::Zero();
  double sum2 = 0;
  double wsum2 = 0;
  for (size_t i = 0; i < n; ++i) {
    out->residualPx[i] = fin->seen[i] ? fin->residual[i] : Vec2<double>::Constant(kInf);
    if (!fin->seen[i]) {
      out->status[i] = PointStatus::kNotSeen;
      ++out->unseen;
      continue;
    }
    if (!isInlier(*fin, i, thresholdSquared)) {
      out->status[i] = PointStatus::kOutlier;
      continue;
    }
    out->status[i] = PointStatus::kInlier;
    ++out->inliers;
    const double s = fin->residual[i].squaredNorm();
    sum2 += s;
    wsum2 += fin->weight[i] * s;
    normal.noalias() += (fin->weight[i] * fin->jacobian[i].transpose()) * fin->jacobian[i];
  }
  out->rmsPx = out->inliers > 0 ? std::sqrt(sum2 / out->inliers) : kInf;
  *weightedSum2 = wsum2;
  return normal;
}

// Conditioning and covariance of the inliers' geometry into out; returns the largest position
// sigma per pixel of image noise (mm/px), infinite when the normal matrix is singular. The
// conditioning is free of units by the Jacobi scaling S = D^-1/2 A D^-1/2, D = diag(A):
// LAPACK's reciprocal condition 1 / (|S|_1 |S^-1|_1), within a factor 6 of
// lambda_min / lambda_max, from the inverse the covariance needs anyway.
double estimateCovariance(const Mat6& normal, double weightedSum2, const PoseSolverOptions& opt,
                          PoseSolution* out) {
  const Vec6 d = normal.diagonal();
  const Eigen::LLT<Mat6> llt(normal);
  if (!(d.array() > 0).all() || llt.info() != Eigen::Success) return kInf;
  const Mat6 inverse = llt.solve(Mat6::Identity());
  const Vec6 sd = d.cwiseSqrt();
  const Mat6 s = sd.cwiseInverse().asDiagonal() * normal * sd.cwiseInverse().asDiagonal();
  const Mat6 sInv = sd.asDiagonal() * inverse * sd.asDiagonal();
  const double norm1 = s.cwiseAbs().colwise().sum().maxCoeff();
  const double normInv1 = sInv.cwiseAbs().colwise().sum().maxCoeff();
  if (inverse.allFinite() && norm1 * normInv1 > 0)
    out->reciprocalCondition = 1 / (norm1 * normInv1);
  const int dof = 2 * out->inliers - kPoseParams;
  if (dof > 0) {
    const double sigma2 = opt.covarianceSigmaPx > 0 ? opt.covarianceSigmaPx * opt.covarianceSigmaPx
                                                    : weightedSum2 / dof;
    out->sigmaPx = std::sqrt(sigma2);
    out->covariance = sigma2 * inverse;
  }
  return std::sqrt(inverse.diagonal().head<3>().maxCoeff());
}

// Validity, first failing check wins (PoseRejection).
PoseRejection judge(const PoseSolution& out, const Pose<double>& initial, double positionSigmaPerPx,
                    const PoseSolverOptions& opt) {
  const Vec6 change = out.pose.toVector() - initial.toVector();
  if (!converged(out.termination)) return PoseRejection::kNotConverged;
  if (!change.allFinite() || change.head<3>().norm() > opt.maxTranslationChangeMm ||
      change.tail<3>().cwiseAbs().maxCoeff() > opt.maxRotationChangeRad)
    return PoseRejection::kDiverged;
  if (out.inliers < opt.minInliers) return PoseRejection::kTooFewInliers;
  if (out.unseen > opt.maxUnseenPoints) return PoseRejection::kPointNotSeen;
  if (!(out.reciprocalCondition >= opt.minReciprocalCondition) ||
      !(positionSigmaPerPx <= opt.maxPositionSigmaPerPxMm) || !out.covariance.allFinite())
    return PoseRejection::kIllConditioned;
  if (!(out.rmsPx <= opt.maxRmsPx)) return PoseRejection::kRmsTooHigh;
  return PoseRejection::kNone;
}

}  // namespace

PoseSolution PoseSolver::solve(std::span<const Correspondence> matches,
                               const Pose<double>& initial) const {
  const PoseSolverOptions& opt = options_;
  PoseSolution out;
  out.pose = initial;
  out.covariance.setZero();
  out.covariance.diagonal().setConstant(kInf);
  if (matches.size() > size_t(kMaxCorrespondences) || !finiteInput(matches, initial) ||
      (opt.loss != RobustLoss::kSquared && !(opt.lossScalePx > 0))) {
    out.termination = Termination::kInvalidInput;
    return out;
  }

  // A landmark out of sight costs as much as the largest residual the frame can hold, so that
  // a step cannot lower the cost by hiding points, and a point coming into view lowers it.
  const double frame2 = double(model_.params().width) * model_.params().width +
                        double(model_.params().height) * model_.params().height;
  const Problem problem{model_, opt, matches,
                        0.5 * evalLoss(opt.loss, frame2, opt.lossScalePx).rho};

  Linearization bufferA;
  Linearization bufferB;
  Linearization* cur = &bufferA;
  Linearization* spare = &bufferB;
  Mask active{};
  Pose<double> x = initial;
  const LmRun run =
      fitWithInliers(problem, matches.size(), &x, &active, &cur, &spare, &out.iterations);
  out.termination = run.termination;
  out.pose = x;
  double weightedSum2 = 0;
  const Mat6 normal = classifyMatches(problem, active, x, cur, &out, &weightedSum2);
  const double positionSigmaPerPx = estimateCovariance(normal, weightedSum2, opt, &out);
  out.rejection = judge(out, initial, positionSigmaPerPx, opt);
  out.valid = out.rejection == PoseRejection::kNone;
  return out;
}

const char* terminationName(Termination t) {
  switch (t) {
    case Termination::kGradient:
      return "gradient below tolerance";
    case Termination::kStep:
      return "step below tolerance";
    case Termination::kCost:
      return "cost decrease below tolerance";
    case Termination::kMaxIterations:
      return "iteration limit";
    case Termination::kNoProgress:
      return "no descent step";
    case Termination::kSingular:
      return "singular normal equations";
    case Termination::kTooFewObservations:
      return "too few seen points";
    case Termination::kInvalidInput:
      return "invalid input";
  }
  return "?";
}

const char* poseRejectionName(PoseRejection r) {
  switch (r) {
    case PoseRejection::kNone:
      return "valid";
    case PoseRejection::kNotConverged:
      return "not converged";
    case PoseRejection::kDiverged:
      return "diverged";
    case PoseRejection::kTooFewInliers:
      return "too few inliers";
    case PoseRejection::kPointNotSeen:
      return "landmark not seen from the solution";
    case PoseRejection::kIllConditioned:
      return "ill-conditioned geometry";
    case PoseRejection::kRmsTooHigh:
      return "RMS too high";
  }
  return "?";
}

}  // namespace syclop
