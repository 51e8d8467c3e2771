// Levenberg-Marquardt (levenberg_marquardt.hpp, the pose solver's minimizer) over the sensor and
// the box poses, on a dense system of 10 + 6 N unknowns: small enough (40 for five images) that
// forming A = J^T W J and a Cholesky factorisation per step costs nothing next to the
// projections.
#include "syclop/algo/calibration/calibrator.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "syclop/algo/sensor/camera.hpp"
#include "syclop/algo/sensor/exact_model.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"
#include "syclop/algo/solving/levenberg_marquardt.hpp"

namespace syclop {
namespace {

using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;
using Mat23 = Mat<double, 2, 3>;
using Mat2S = Mat<double, 2, kSensorParams>;

constexpr int kPerImage = kPoseParams;

struct Problem {
  SensorParams<double> nominal;  // with the rim moved out (see solve())
  const CalibratorOptions& opt;
  std::span<const CalibrationImage> images;
  std::vector<std::vector<bool>> active;  // per image, per point
  std::vector<int> column;                // per unknown of the full vector: its free index, -1
  int freeCount = 0;
  bool huber = true;
  double unseenCost = 0;
};

SensorParams<double> sensorOf(const Problem& problem, const VecX& x) {
  SensorParams<double> s = problem.nominal;
  s.setCalibVector(x.head<kSensorParams>());
  return s;
}

Pose<double> poseOf(const VecX& x, size_t image) {
  return Pose<double>::fromVector(
      x.segment<kPerImage>(kSensorParams + kPerImage * Eigen::Index(image)));
}

struct Evaluation {
  double cost = 0;
  int seen = 0;
  std::vector<std::vector<Vec2<double>>> residual;
  std::vector<std::vector<bool>> seenPoint;
  MatX normal;    // A = J^T W J over the free unknowns
  VecX gradient;  // g = J^T W r
};

// Projection with the Jacobians d/dP_C and d/dsensor of the solve's model.
Visibility project(const Problem& problem, const ExactCalibrationProjector& exact,
                   const Vec3<double>& pc, Vec2<double>* px, Mat23* jCone, Mat2S* jSensor) {
  if (problem.opt.model == ProjectionModel::kExact) return exact.project(pc, px, jCone, jSensor);
  return projectVirtualCone<double>(exact.model(), pc, px, jCone, jSensor);
}

void evaluate(const Problem& problem, const VecX& x, bool withJacobian, Evaluation* ev) {
  const ExactCalibrationProjector exact(sensorOf(problem, x));
  ev->cost = 0;
  ev->seen = 0;
  ev->residual.resize(problem.images.size());
  ev->seenPoint.resize(problem.images.size());
  if (withJacobian) {
    ev->normal.setZero(problem.freeCount, problem.freeCount);
    ev->gradient.setZero(problem.freeCount);
  }
  for (size_t i = 0; i < problem.images.size(); ++i) {
    const CalibrationImage& img = problem.images[i];
    const PoseTransform<double> tf(poseOf(x, i));
    ev->residual[i].assign(img.points.size(), Vec2<double>::Zero());
    ev->seenPoint[i].assign(img.points.size(), false);
    // Free indices of this image's local unknowns: 10 sensor, then its 6 pose parameters.
    std::array<int, kSensorParams + kPerImage> idx;
    for (int k = 0; k < kSensorParams; ++k) idx[size_t(k)] = problem.column[size_t(k)];
    for (int k = 0; k < kPerImage; ++k)
      idx[size_t(kSensorParams + k)] =
          problem.column[size_t(kSensorParams + kPerImage * int(i) + k)];
    for (size_t p = 0; p < img.points.size(); ++p) {
      if (!problem.active[i][p]) continue;
      const CalibrationPoint& cp = img.points[p];
      const Vec3<double> pc = tf.toCone(cp.box);
      Vec2<double> px;
      Mat23 jCone;
      Mat2S jSensor = Mat2S::Zero();
      if (project(problem, exact, pc, &px, withJacobian ? &jCone : nullptr,
                  withJacobian ? &jSensor : nullptr) != Visibility::kSeen ||
          !px.allFinite()) {
        ev->cost += problem.unseenCost;
        continue;
      }
      const Vec2<double> r = px - cp.pixel;
      ev->residual[i][p] = r;
      ev->seenPoint[i][p] = true;
      ++ev->seen;
      const double s = r.squaredNorm();
      const double d = problem.opt.huberPx;
      double rho = s;
      double w = 1;
      if (problem.huber && s > d * d) {
        const double n = std::sqrt(s);
        rho = 2 * d * n - d * d;
        w = d / n;
      }
      ev->cost += 0.5 * rho;
      if (!withJacobian) continue;
      Mat<double, 2, kSensorParams + kPerImage> j;
      j.leftCols<kSensorParams>() = jSensor;
      j.rightCols<kPerImage>() = jCone * tf.coneJacobianPose(cp.box);
      if (!j.allFinite()) continue;
      for (int a = 0; a < kSensorParams + kPerImage; ++a) {
        const int ia = idx[size_t(a)];
        if (ia < 0) continue;
        ev->gradient[ia] += w * j.col(a).dot(r);
        for (int b = 0; b < kSensorParams + kPerImage; ++b) {
          const int ib = idx[size_t(b)];
          if (ib >= 0) ev->normal(ia, ib) += w * j.col(a).dot(j.col(b));
        }
      }
    }
  }
}

// The minimizer's view of the calibration problem: the full vector of unknowns moves only in
// its free columns, and a step into an impossible sensor is refused.
struct CalibrationLmProblem {
  using Point = VecX;
  const Problem& problem;

  void linearize(const VecX& x, Evaluation* out) const { evaluate(problem, x, true, out); }
  VecX moved(const VecX& x, const VecX& h) const {
    VecX next = x;
    for (size_t k = 0; k < problem.column.size(); ++k)
      if (problem.column[k] >= 0) next[Eigen::Index(k)] += h[problem.column[k]];
    return next;
  }
  bool admissible(const VecX& x) const { return !validateSensorParams(sensorOf(problem, x)); }
  double toleranceCost(const Evaluation& ev) const { return ev.cost; }
};

// Levenberg-Marquardt from *x over the free unknowns of problem.
LmRun runLm(const Problem& problem, VecX* x) {
  return minimizeLmFrom<Evaluation>(
      CalibrationLmProblem{problem}, lmSettingsOf(problem.opt), x,
      [&](const Evaluation& ev) { return ev.seen * 2 >= problem.freeCount; });
}

// Which unknowns move: the sensor's unless fixed (or `posesOnly`), every pose parameter.
void setFree(Problem* problem, bool posesOnly) {
  const int n = kSensorParams + kPerImage * int(problem->images.size());
  problem->column.assign(size_t(n), -1);
  problem->freeCount = 0;
  for (int k = 0; k < n; ++k) {
    const bool sensor = k < kSensorParams;
    if (sensor && (posesOnly || problem->opt.fixed[size_t(k)])) continue;
    problem->column[size_t(k)] = problem->freeCount++;
  }
}

}  // namespace

ExactCalibrationProjector::ExactCalibrationProjector(const SensorParams<double>& sensor)
    : model_(sensor) {
  for (int k = kCrx; k < kSensorParams; ++k) {
    const double h = kSteps[size_t(k - kCrx)];
    Mat<double, kSensorParams, 1> v = sensor.calibVector();
    SensorParams<double> sp = sensor;
    SensorParams<double> sm = sensor;
    v[k] += h;
    sp.setCalibVector(v);
    v[k] -= 2 * h;
    sm.setCalibVector(v);
    plus_.emplace_back(sp);
    minus_.emplace_back(sm);
  }
}

Visibility ExactCalibrationProjector::project(const Vec3<double>& pc, Vec2<double>* px,
                                              Mat23* jCone, Mat2S* jSensor) const {
  Vec3<double> mirror;
  const Visibility vis = projectExactCone<double>(model_, pc, px, &mirror, jCone);
  if (vis != Visibility::kSeen || jSensor == nullptr) return vis;
  jSensor->setZero();
  Vec2<double> at;
  Mat<double, 2, 5> jIntrinsics;
  if (projectPinhole<double>(model_.params(), model_.coneToCamera(mirror), &at, nullptr,
                             &jIntrinsics))
    jSensor->leftCols<kCrx>() = jIntrinsics;
  for (int k = kCrx; k < kSensorParams; ++k) {
    Vec2<double> pp, pm;
    if (projectExactCone<double>(plus_[size_t(k - kCrx)], pc, &pp) == Visibility::kSeen &&
        projectExactCone<double>(minus_[size_t(k - kCrx)], pc, &pm) == Visibility::kSeen)
      jSensor->col(k) = (pp - pm) / (2 * kSteps[size_t(k - kCrx)]);
  }
  return vis;
}

CalibrationResult Calibrator::solve(std::span<const CalibrationImage> images) const {
  const CalibratorOptions& opt = options_;
  CalibrationResult out;
  out.sensor = nominal_;
  if (images.empty()) return out;
  // The residuals use the same cone with its rim twice as far from the apex (R and H scaled
  // together keep the half-angle): every calibration point was seen, so the rim has nothing to
  // say about it, and a point near the rim must not drop out of view (and out of the cost) as
  // the parameters move on the way to the solution.
  SensorParams<double> unlimited = nominal_;
  unlimited.mirrorRadius *= 2;
  unlimited.mirrorHeight *= 2;
  Problem problem{unlimited, opt, images, {}, {}, 0, true, 0};
  const double frame2 =
      double(nominal_.width) * nominal_.width + double(nominal_.height) * nominal_.height;
  problem.unseenCost = 0.5 * (2 * opt.huberPx * std::sqrt(frame2) - opt.huberPx * opt.huberPx);
  VecX x(kSensorParams + kPerImage * Eigen::Index(images.size()));
  x.head<kSensorParams>() = nominal_.calibVector();
  for (size_t i = 0; i < images.size(); ++i) {
    x.segment<kPerImage>(kSensorParams + kPerImage * Eigen::Index(i)) =
        images[i].initialPose.toVector();
    problem.active.emplace_back(images[i].points.size(), true);
  }

  // The box poses first with the nominal sensor, so that the full solve starts near its basin;
  // then everything, robustly; then on the inliers with the squared loss until they settle.
  setFree(&problem, true);
  LmRun run = runLm(problem, &x);
  out.iterations += run.iterations;
  setFree(&problem, false);
  run = runLm(problem, &x);
  out.iterations += run.iterations;
  Evaluation ev;
  for (int pass = 0; pass < opt.maxOutlierPasses && converged(run.termination); ++pass) {
    for (auto& a : problem.active) std::fill(a.begin(), a.end(), true);
    evaluate(problem, x, false, &ev);
    // The threshold from a robust spread: the RMS of the better 80 % of the points.
    std::vector<double> norms;
    for (size_t i = 0; i < images.size(); ++i)
      for (size_t p = 0; p < images[i].points.size(); ++p)
        if (ev.seenPoint[i][p]) norms.push_back(ev.residual[i][p].norm());
    std::sort(norms.begin(), norms.end());
    double core = 0;
    const size_t m = std::max<size_t>(1, norms.size() * 8 / 10);
    for (size_t k = 0; k < m && k < norms.size(); ++k) core += norms[k] * norms[k];
    const double rmsCore = norms.empty() ? 0 : std::sqrt(core / double(m));
    const double thr = std::max(opt.outlierPx, opt.outlierSigmas * rmsCore);
    std::vector<std::vector<bool>> next = problem.active;
    for (size_t i = 0; i < images.size(); ++i)
      for (size_t p = 0; p < images[i].points.size(); ++p)
        next[i][p] = ev.seenPoint[i][p] && ev.residual[i][p].norm() <= thr;
    const bool settled = pass > 0 && !problem.huber && next == problem.active;
    problem.active = next;
    if (settled) break;
    problem.huber = false;
    run = runLm(problem, &x);
    out.iterations += run.iterations;
  }
  out.termination = run.termination;
  out.converged = converged(run.termination);
  out.sensor = sensorOf(problem, x);
  out.sensor.mirrorRadius = nominal_.mirrorRadius;
  out.sensor.mirrorHeight = nominal_.mirrorHeight;

  // Residuals of every point at the solution, statistics and covariance over the inliers.
  std::vector<std::vector<bool>> inlier = problem.active;
  for (auto& a : problem.active) std::fill(a.begin(), a.end(), true);
  evaluate(problem, x, false, &ev);
  problem.active = inlier;
  Evaluation fin;
  evaluate(problem, x, true, &fin);
  double s2 = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    ImageCalibration ic;
    ic.pose = poseOf(x, i);
    ic.residual = ev.residual[i];
    ic.inlier.assign(images[i].points.size(), false);
    double si = 0;
    for (size_t p = 0; p < images[i].points.size(); ++p) {
      ic.inlier[p] = inlier[i][p] && fin.seenPoint[i][p];
      if (!ev.seenPoint[i][p])
        ic.residual[p] = Vec2<double>::Constant(std::numeric_limits<double>::infinity());
      out.points += 1;
      if (!ic.inlier[p]) continue;
      ++ic.inliers;
      si += ic.residual[p].squaredNorm();
    }
    ic.rmsPx = ic.inliers ? std::sqrt(si / ic.inliers) : 0;
    s2 += si;
    out.inliers += ic.inliers;
    out.images.push_back(std::move(ic));
  }
  out.rmsPx = out.inliers ? std::sqrt(s2 / out.inliers) : 0;
  const int dof = 2 * out.inliers - problem.freeCount;
  out.sigmaPx = dof > 0 ? std::sqrt(s2 / dof) : 0;

  const MatX& a = fin.normal;
  const VecX d = a.diagonal();
  if ((d.array() > 0).all()) {
    const VecX is = d.cwiseSqrt().cwiseInverse();
    const MatX scaled = is.asDiagonal() * a * is.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<MatX> eig(scaled);
    if (eig.info() == Eigen::Success && eig.eigenvalues().maxCoeff() > 0) {
      out.reciprocalCondition = eig.eigenvalues().minCoeff() / eig.eigenvalues().maxCoeff();
      const VecX v = eig.eigenvectors().col(0);
      out.weakestDirection.assign(problem.column.size(), 0);
      for (size_t k = 0; k < problem.column.size(); ++k)
        if (problem.column[k] >= 0) out.weakestDirection[k] = v[problem.column[k]];
    }
    const Eigen::LLT<MatX> llt(a);
    if (llt.info() == Eigen::Success) {
      const MatX inv = llt.solve(MatX::Identity(a.rows(), a.cols()));
      const double sig2 = out.sigmaPx * out.sigmaPx;
      for (int r = 0; r < kSensorParams; ++r)
        for (int c = 0; c < kSensorParams; ++c)
          if (problem.column[size_t(r)] >= 0 && problem.column[size_t(c)] >= 0)
            out.covariance(r, c) = sig2 * inv(problem.column[size_t(r)], problem.column[size_t(c)]);
      for (size_t i = 0; i < images.size(); ++i)
        for (int r = 0; r < kPerImage; ++r)
          for (int c = 0; c < kPerImage; ++c)
            out.images[i].poseCovariance(r, c) =
                sig2 * inv(problem.column[size_t(kSensorParams + kPerImage * int(i) + r)],
                           problem.column[size_t(kSensorParams + kPerImage * int(i) + c)]);
    }
  }
  out.sigma = out.covariance.diagonal().cwiseMax(0).cwiseSqrt();
  return out;
}

CalibrationStudy calibrateStudy(const Calibrator& calibrator,
                                std::span<const CalibrationImage> images) {
  CalibrationStudy st;
  for (size_t i = 0; i < images.size(); ++i)
    st.perImage.push_back(calibrator.solve(images.subspan(i, 1)));
  for (const CalibrationResult& r : st.perImage) {
    if (!r.converged) continue;
    st.mean += r.sensor.calibVector();
    ++st.averaged;
  }
  if (st.averaged > 0) st.mean /= st.averaged;
  if (st.averaged > 1) {
    for (const CalibrationResult& r : st.perImage)
      if (r.converged) st.spread += (r.sensor.calibVector() - st.mean).cwiseAbs2();
    st.spread = (st.spread / (st.averaged - 1)).cwiseSqrt();
  }
  st.joint = calibrator.solve(images);
  return st;
}

}  // namespace syclop
