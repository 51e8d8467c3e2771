// Analytic Jacobians of the exact forward projection (SPEC §4) against central differences, and
// its division-free solve against the reflection law solved directly, in this file.
#include <gtest/gtest.h>

#include <limits>

#include "../model_fixtures.hpp"
#include "syclop/algo/sensor/camera.hpp"
#include "syclop/algo/sensor/virtual_model.hpp"

namespace syclop {
namespace {

constexpr int kSamples = 1000;
constexpr double kMaxRelError = 1e-6;

// The reference: the reflection law solved as stated, with trigonometry. For the tangent plane
// of azimuth phi (normal n, containing the apex and the generatrix), P' = P mirrored in it and X =
// where the segment camera centre -> P' crosses it; the law holds iff X lies on the generatrix,
// i.e. its component along t = dn/dphi / cos a is 0. Newton on that component, with its
// derivative, from the point's own azimuth.
struct Crossing {
  // X . t and its derivative in phi
  double f = 0;
  double df = 0;
  Vec3<double> x;      // the crossing, cone frame
  bool valid = false;  // P and the camera both strictly in front of the plane
};

Crossing crossTangentPlane(const SensorModel<double>& m, const Vec3<double>& p,
                           const Vec3<double>& c, double phi) {
  const double sa = m.sinAlpha();
  const double ca = m.cosAlpha();
  const double cp = std::cos(phi);
  const double sp = std::sin(phi);
  const Vec3<double> n(ca * cp, ca * sp, -sa), t(-sp, cp, 0), dt(-cp, -sp, 0);
  const double pn = p.dot(n);
  const double cn = c.dot(n);
  // dn/dphi = cos a * t
  const double dpn = ca * p.dot(t);
  const double dcn = ca * c.dot(t);
  const Vec3<double> pm = p - 2 * pn * n;
  const Vec3<double> dpm = -2 * (dpn * n + pn * ca * t);
  const double s = cn + pn;
  const double lambda = cn / s;
  const double dlambda = (dcn * pn - cn * dpn) / (s * s);
  Crossing r;
  r.valid = pn > 0 && cn > 0;
  r.x = c + lambda * (pm - c);
  r.f = r.x.dot(t);
  r.df = (dlambda * (pm - c) + lambda * dpm).dot(t) + r.x.dot(dt);
  return r;
}

Visibility referenceProjectCone(const SensorModel<double>& m, const Vec3<double>& pc,
                                Vec2<double>* px, Vec3<double>* mirrorPoint) {
  const double rho = std::hypot(pc.x(), pc.y());
  if (!(rho * m.cosAlpha() - pc.z() * m.sinAlpha() > 0)) return Visibility::kBehindMirror;
  if (!(rho > 0)) return Visibility::kOnAxis;
  const Vec3<double>& c = m.camCentre();
  double phi = std::atan2(pc.y(), pc.x());
  const double tol = 64 * std::numeric_limits<double>::epsilon();
  bool converged = false;
  for (int it = 0; it < 30 && !converged; ++it) {
    const Crossing r = crossTangentPlane(m, pc, c, phi);
    if (!r.valid || r.df == 0) return Visibility::kNoSolution;
    const double step = r.f / r.df;
    phi -= step;
    converged = std::abs(step) <= tol;
  }
  if (!converged) return Visibility::kNoSolution;
  const Crossing r = crossTangentPlane(m, pc, c, phi);
  if (!r.valid) return Visibility::kNoSolution;
  if (!(r.x.z() > 0 && r.x.z() <= m.params().mirrorHeight)) return Visibility::kOffMirror;
  if (!projectPinhole(m.params(), m.coneToCamera(r.x), px)) return Visibility::kBehindCamera;
  *mirrorPoint = r.x;
  return Visibility::kSeen;
}

// The pixel by the reference, so that the differences check the solve's Jacobian against an
// independent implementation.
Vec2<double> pixelOf(const SensorModel<double>& m, const Pose<double>& pose,
                     const Vec3<double>& pw) {
  Vec2<double> px;
  Vec3<double> mirror;
  EXPECT_EQ(referenceProjectCone(m, PoseTransform<double>(pose).toCone(pw), &px, &mirror),
            Visibility::kSeen);
  return px;
}

SensorParams<double> offAxisSensor() {
  SensorParams<double> p = test::paperSensor();
  // camera centre ~3.5 mm off the cone axis
  p.ct.x() += 3.0;
  p.ct.y() -= 1.8;
  return p;
}

// Property: over 1,000 random poses and seen points (fixed seed), for the paper's sensor and one
// 3.5 mm off the axis, d(pixel)/d(world point) and d(pixel)/d(pose) of the exact model match
// central differences to a relative error below 1e-6.
TEST(ExactJacobians, MatchCentralDifferences) {
  for (const SensorParams<double>& sp : {test::paperSensor(), offAxisSensor()}) {
    std::mt19937 rng(20261213);
    const SensorModel<double> model(sp);
    double worstPoint = 0;
    double worstPose = 0;
    int done = 0;
    while (done < kSamples) {
      const Pose<double> pose = test::randomPose(rng);
      const PoseTransform<double> tf(pose);
      // Keep clear of the rim, where a difference step can leave the mirror.
      const Vec3<double> pw = test::randomSeenPoint(model, tf, rng);
      Vec3<double> mirror;
      Vec2<double> px;
      if (projectExactCone(model, tf.toCone(pw), &px, &mirror) != Visibility::kSeen ||
          mirror.z() > sp.mirrorHeight - 0.1)
        continue;
      Mat<double, 2, 3> jPoint;
      Mat<double, 2, 6> jPose;
      ASSERT_EQ(projectExact(model, tf, pw, &px, &jPoint, &jPose), Visibility::kSeen);
      ++done;

      // Steps of 1e-2 mm: moving along the viewing ray changes the pixel by only ~0.005 px/mm,
      // so a smaller step lets the solve's round-off (~1e-12 px) dominate that column.
      const auto pixelAt = [&](const Pose<double>& p, const Vec3<double>& w) {
        return pixelOf(model, p, w);
      };
      const Mat<double, 2, 3> nPoint = test::pointDifferences(pixelAt, pose, pw, 1e-2);
      const Mat<double, 2, 6> nPose = test::poseDifferences(pixelAt, pose, pw, 1e-2, 1e-6);
      worstPoint = std::max(worstPoint, test::relError(jPoint, nPoint));
      worstPose = std::max(worstPose, test::relError(jPose, nPose));
    }
    std::printf(
        "exact model, centre %.2f mm off axis: worst relative Jacobian error point %.2e, "
        "pose %.2e\n",
        model.camCentre().head<2>().norm(), worstPoint, worstPose);
    EXPECT_LT(worstPoint, kMaxRelError);
    EXPECT_LT(worstPose, kMaxRelError);
  }
}

// Property: the exact projection and the reference solve agree on every point: same
// visibility, pixels within 1e-9 px, mirror points within 1e-9 mm; over 20,000 random world
// points around random poses (seen and unseen alike), for both sensors.
TEST(ExactJacobians, SolveAgreesWithTangentPlaneSolve) {
  for (const SensorParams<double>& sp : {test::paperSensor(), offAxisSensor()}) {
    const SensorModel<double> model(sp);
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> offset(-3000, 3000), height(-1000, 1000);
    double worstPx = 0;
    double worstMirror = 0;
    int seen = 0;
    for (int i = 0; i < 20000; ++i) {
      const PoseTransform<double> tf(test::randomPose(rng));
      const Vec3<double> anywhere = tf.pointToWorld(Vec3<double>::Zero()) +
                                    Vec3<double>(offset(rng), offset(rng), height(rng));
      const Vec3<double> pw = i % 2 == 0 ? test::randomSeenPoint(model, tf, rng) : anywhere;
      const Vec3<double> pc = tf.toCone(pw);
      Vec2<double> a, b;
      Vec3<double> ma, mb;
      Mat<double, 2, 3> j;
      const Visibility va = referenceProjectCone(model, pc, &a, &ma);
      const Visibility vb = projectExactCone<double>(model, pc, &b, &mb, &j);
      ASSERT_EQ(va, vb) << "point " << pc.transpose();
      if (va != Visibility::kSeen) continue;
      ++seen;
      worstPx = std::max(worstPx, (a - b).norm());
      worstMirror = std::max(worstMirror, (ma - mb).norm());
    }
    std::printf("solves agree on %d seen points: worst %.1e px, mirror point %.1e mm\n", seen,
                worstPx, worstMirror);
    EXPECT_GT(seen, 10000);
    EXPECT_LT(worstPx, 1e-9);
    EXPECT_LT(worstMirror, 1e-9);
  }
}

// Property: with the camera centre on the cone axis the exact model is the virtual-point model
// (SPEC §3), and so are their pose Jacobians, to 1e-6 relative, on 1,000 random seen points.
TEST(ExactJacobians, EqualVirtualJacobiansWhenCameraOnAxis) {
  const SensorModel<double> model(test::alignedSensor());
  std::mt19937 rng(23);
  double worst = 0;
  for (int done = 0; done < kSamples;) {
    const PoseTransform<double> tf(test::randomPose(rng));
    const Vec3<double> pw = test::randomSeenPoint(model, tf, rng);
    Vec2<double> a, b;
    Mat<double, 2, 6> ja, jb;
    if (projectVirtual<double>(model, tf, pw, &a, nullptr, &ja) != Visibility::kSeen) continue;
    ASSERT_EQ(projectExact<double>(model, tf, pw, &b, nullptr, &jb), Visibility::kSeen);
    worst = std::max(worst, test::relError(jb, ja));
    ++done;
  }
  EXPECT_LT(worst, kMaxRelError);
}

}  // namespace
}  // namespace syclop
