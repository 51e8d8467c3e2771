// The one Levenberg-Marquardt minimizer of the method: the pose solver (6 unknowns, fixed-size,
// no heap), the calibrator (10 + 6 per image) and the landmark survey (6 per frame + 3 per
// landmark) differ only in how they evaluate their residuals.
//
// Cost F(x) = 1/2 sum_i rho(|r_i(x)|^2). Each evaluation linearizes with the IRLS weights
// w_i = rho'(|r_i|^2): gradient g = J^T W r and A = J^T W J (rho'' dropped, so A stays positive
// semi-definite). The step solves (A + mu D) h = -g with D = diag(A), kept at its running maximum
// (Marquardt's scaling, Moré 1978); mu follows Nielsen's rule on the gain ratio
//   gain = (F(x) - F(x + h)) / (L(0) - L(h)),  L(0) - L(h) = 1/2 h^T (mu D h - g)
// (Madsen, Nielsen & Tingleff, "Methods for non-linear least squares problems", 2004, §3.2).
#pragma once

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <type_traits>
#include <utility>

#include "syclop/algo/solving/pose_solver.hpp"

namespace syclop {

struct LmSettings {
  int maxIterations = 50;        // trial steps (evaluations), accepted or not
  double initialDamping = 1e-4;  // mu_0, relative to D
  // Stops, the first two in pixels so that millimetres and radians need no relative weights:
  // the gradient scaled by D^-1/2, and the change |W^1/2 J h| a step predicts in the residuals.
  double gradientTolerance = 1e-9;
  double stepTolerance = 1e-9;
  // Relative: the cost decrease the next step predicts, over the problem's tolerance cost.
  double costTolerance = 1e-8;
};

struct LmRun {
  Termination termination = Termination::kMaxIterations;
  int iterations = 0;
};

// Nielsen's damping rule: shrink mu after a step that kept its promise, grow it geometrically
// (nu doubling) after one that did not.
class LmDamping {
 public:
  static constexpr double kMax = 1e32;

  explicit LmDamping(double initial) : mu_(initial) {}

  double mu() const { return mu_; }

  void accept(double gain) {
    const double g = 2 * gain - 1;
    mu_ *= std::max(1.0 / 3.0, 1 - g * g * g);
    nu_ = 2;
  }

  // False once mu has grown without bound: no descent step can be found.
  bool reject() {
    mu_ *= nu_;
    nu_ *= 2;
    return mu_ < kMax;
  }

 private:
  double mu_;
  double nu_ = 2;
};

// Minimizes from *x. `Problem` provides
//   using Point = ...;  the unknowns (a pose, a vector)
//   void linearize(const Point& x, Lin* out) const;   fills out->cost, ->gradient, ->normal
//   Point moved(const Point& x, const Vector& h) const;  x + h
//   bool admissible(const Point& x) const;  false rejects the step without evaluating it
//   double toleranceCost(const Lin& lin) const;  what costTolerance is relative to
// *cur must hold the linearization at *x on entry and holds the one at the returned *x; *spare
// is scratch (the two are swapped on each accepted step, so neither is copied).
template <class Problem, class Lin>
LmRun minimizeLm(const Problem& problem, const LmSettings& settings, typename Problem::Point* x,
                 Lin** cur, Lin** spare) {
  using Vector = std::decay_t<decltype((*cur)->gradient)>;
  using Matrix = std::decay_t<decltype((*cur)->normal)>;
  Vector scale = (*cur)->normal.diagonal();
  LmDamping damping(settings.initialDamping);
  int it = 0;
  while (it < settings.maxIterations) {
    const Lin& c = **cur;
    // An unknown no residual depends on keeps a zero column; the floor lets the damping still
    // make the system solvable (the callers' conditioning checks report the geometry).
    const double floor = 1e-12 * std::max(scale.maxCoeff(), 1e-300);
    scale = scale.cwiseMax(floor);
    const Vector sqrtScale = scale.cwiseSqrt();
    if (c.gradient.cwiseQuotient(sqrtScale).template lpNorm<Eigen::Infinity>() <=
        settings.gradientTolerance)
      return {Termination::kGradient, it};

    Matrix damped = c.normal;
    damped.diagonal() += damping.mu() * scale;
    const Eigen::LLT<Matrix> llt(damped);
    if (llt.info() != Eigen::Success) {
      // A is positive semi-definite, so only round-off gets here; more damping cures it.
      ++it;
      if (!damping.reject()) return {Termination::kSingular, it};
      continue;
    }
    const Vector h = llt.solve(-c.gradient);
    if (!h.allFinite()) return {Termination::kSingular, it};
    const double predictedChange = std::sqrt(std::max(0.0, h.dot(c.normal * h)));  // |W^½ J h|
    if (predictedChange <= settings.stepTolerance) return {Termination::kStep, it};

    // L(0) - L(h): what the weighted linear model promises. Near a minimum with residuals left
    // (noise, model error) Gauss-Newton converges only linearly; once the promise is a negligible
    // part of the cost, further steps move the unknowns by nothing that matters (and soon fall
    // into round-off, where the gain ratio is noise). A zero-residual problem never stops here:
    // there L(0) - L(h) ~ F, and the gradient test ends it at full precision.
    const double predicted = 0.5 * h.dot(damping.mu() * scale.cwiseProduct(h) - c.gradient);
    if (predicted <= settings.costTolerance * problem.toleranceCost(c))
      return {Termination::kCost, it};

    ++it;
    typename Problem::Point trial = problem.moved(*x, h);
    if (!problem.admissible(trial)) {
      if (!damping.reject()) return {Termination::kNoProgress, it};
      continue;
    }
    problem.linearize(trial, *spare);
    const Lin& t = **spare;
    const double gain = (c.cost - t.cost) / predicted;
    if (std::isfinite(t.cost) && predicted > 0 && gain > 0) {
      *x = std::move(trial);
      std::swap(*cur, *spare);
      scale = scale.cwiseMax((*cur)->normal.diagonal());
      damping.accept(gain);
    } else if (!damping.reject()) {
      return {Termination::kNoProgress, it};
    }
  }
  return {Termination::kMaxIterations, it};
}

// The settings of an options struct that names them as the calibrator and the survey do
// (maxIterations, initialDamping, gradientTolerance, stepTolerancePx, costTolerance).
template <class Options>
LmSettings lmSettingsOf(const Options& o) {
  LmSettings s;
  s.maxIterations = o.maxIterations;
  s.initialDamping = o.initialDamping;
  s.gradientTolerance = o.gradientTolerance;
  s.stepTolerance = o.stepTolerancePx;
  s.costTolerance = o.costTolerance;
  return s;
}

// minimizeLm holding its two linearizations itself (dynamic-size problems): linearizes at *x,
// and stops with kTooFewObservations unless enough(linearization) says the observations can
// determine the unknowns.
template <class Lin, class Problem, class Enough>
LmRun minimizeLmFrom(const Problem& problem, const LmSettings& settings, typename Problem::Point* x,
                     Enough&& enough) {
  Lin first;
  Lin second;
  Lin* cur = &first;
  Lin* spare = &second;
  problem.linearize(*x, cur);
  if (!enough(*cur)) return {Termination::kTooFewObservations, 0};
  return minimizeLm(problem, settings, x, &cur, &spare);
}

}  // namespace syclop
