// Exact reflection on the cone mirror (SPEC §4).
#include "syclop/algo/sensor/exact_model.hpp"

#include <limits>

#include "syclop/algo/sensor/camera.hpp"

namespace syclop {

template <typename T>
bool backProjectCone(const SensorModel<T>& m, const Vec2<T>& px, Ray<T>* ray) {
  Vec3<T> rk;
  if (!unprojectPinhole(m.params(), px, &rk)) return false;
  const Vec3<T> d = (m.camRotation().transpose() * rk).normalized();
  const Vec3<T>& o = m.camCentre();
  const T k = m.params().mirrorRadius / m.params().mirrorHeight;
  const T k2 = k * k;
  // Cone x^2 + y^2 = k^2 z^2 along o + s d: A s^2 + B s + C = 0.
  const T qa = d.x() * d.x() + d.y() * d.y() - k2 * d.z() * d.z();
  const T qb = T(2) * (o.x() * d.x() + o.y() * d.y() - k2 * o.z() * d.z());
  const T qc = o.x() * o.x() + o.y() * o.y() - k2 * o.z() * o.z();
  T roots[2];
  int n = 0;
  if (qa == T(0)) {
    if (qb == T(0)) return false;
    roots[n++] = -qc / qb;
  } else {
    const T disc = qb * qb - T(4) * qa * qc;
    if (disc < T(0)) return false;
    // Numerically stable pair of roots.
    const T q = T(-0.5) * (qb + std::copysign(std::sqrt(disc), qb));
    roots[n++] = q / qa;
    if (q != T(0)) roots[n++] = qc / q;
    if (n == 2 && roots[1] < roots[0]) std::swap(roots[0], roots[1]);
  }
  const T height = m.params().mirrorHeight;
  for (int i = 0; i < n; ++i) {
    if (!(roots[i] > T(0))) continue;
    const Vec3<T> hit = o + roots[i] * d;
    if (!(hit.z() > T(0) && hit.z() <= height)) continue;  // other nappe, or past the rim
    const Vec3<T> normal = Vec3<T>(hit.x(), hit.y(), -k2 * hit.z()).normalized();
    ray->origin = hit;
    ray->dir = (d - T(2) * d.dot(normal) * normal).normalized();
    return true;
  }
  return false;
}

template <typename T>
bool backProject(const SensorModel<T>& m, const PoseTransform<T>& pose, const Vec2<T>& px,
                 Ray<T>* ray) {
  Ray<T> rc;
  if (!backProjectCone(m, px, &rc)) return false;
  ray->origin = pose.pointToWorld(rc.origin);
  ray->dir = pose.directionToWorld(rc.dir);
  return true;
}

// The reflection law, solved over the azimuth phi of the mirror point. The tangent plane of
// azimuth phi (normal n, containing the apex and the generatrix, t = dn/dphi / cos a) mirrors P
// to P' = P - 2 (P.n) n; the segment from the camera centre c to P' crosses it at
// X = c + lambda (P' - c), lambda = c.n / s, s = c.n + P.n, and the law holds iff X lies on the
// generatrix: X . t = 0. With n.t = 0, X . t = c.t + lambda (P.t - c.t), so (X . t) s = g with
//   g(phi) = (c.t)(P.n) + (c.n)(P.t)
//          = cos a (A sin 2phi + B cos 2phi) - sin a (E cos phi - C sin phi),
//   A = c_y P_y - c_x P_x, B = c_x P_y + c_y P_x, C = P_z c_x + c_z P_x, E = P_z c_y + c_z P_y
// (cone frame, SPEC §4), where both P and c are in front of the plane (s > 0): same roots, no
// division. Newton runs on the unit vector e = (cos phi, sin phi) from P's own azimuth (exact
// when the camera is on the axis), a step d rotating e by atan(d) (normalizing e + d t);
// atan(d) - d = O(d^3) stays below Newton's own O(d^2) error, and no trigonometric function is
// evaluated. Validity is checked on every iterate. tests/algo/solver/test_exact_jacobians.cpp
// checks it against the tangent-plane solve written directly (with trigonometry).
//
// The Jacobian follows from g(phi(P), P) = 0: dg/dP = (c.t) n^T + (c.n) t^T, so
// dphi/dP = -(dg/dP) / (dg/dphi); at fixed phi, dpn/dP = n^T, dP'/dP = I - 2 n n^T and
// dlambda/dP = -cn / s^2 n^T give dX/dP|phi, and dX/dP = dX/dP|phi + dX/dphi dphi/dP.
template <typename T>
Visibility projectExactCone(const SensorModel<T>& m, const Vec3<T>& pc, Vec2<T>* px,
                            Vec3<T>* mirrorPoint, Mat<T, 2, 3>* jCone) {
  const T sa = m.sinAlpha();
  const T ca = m.cosAlpha();
  const T rho = std::sqrt(pc.x() * pc.x() + pc.y() * pc.y());
  if (!(rho * ca - pc.z() * sa > T(0))) return Visibility::kBehindMirror;
  if (!(rho > T(0))) return Visibility::kOnAxis;

  const Vec3<T>& c = m.camCentre();
  const T ga = c.y() * pc.y() - c.x() * pc.x();
  const T gb = c.x() * pc.y() + c.y() * pc.x();
  const T gc = pc.z() * c.x() + c.z() * pc.x();
  const T ge = pc.z() * c.y() + c.z() * pc.y();
  const T irho = T(1) / rho;
  T cp = pc.x() * irho;
  T sp = pc.y() * irho;
  const T tol = T(64) * std::numeric_limits<T>::epsilon();
  bool converged = false;
  for (int it = 0; it < 30 && !converged; ++it) {
    const T pn = ca * (pc.x() * cp + pc.y() * sp) - sa * pc.z();
    const T cn = ca * (c.x() * cp + c.y() * sp) - sa * c.z();
    if (!(pn > T(0) && cn > T(0))) return Visibility::kNoSolution;
    const T s2 = T(2) * sp * cp;
    const T c2 = cp * cp - sp * sp;
    const T g = ca * (ga * s2 + gb * c2) - sa * (ge * cp - gc * sp);
    const T dg = T(2) * ca * (ga * c2 - gb * s2) + sa * (ge * sp + gc * cp);
    if (dg == T(0)) return Visibility::kNoSolution;
    const T d = -g / dg;
    // 1 / sqrt(1 + d^2); past the first step d is tiny and three terms of the series are exact
    // to below 1e-18 for |d| <= 1e-3, which keeps a square root and a division off the chain.
    const T d2 = d * d;
    const T norm =
        std::abs(d) <= T(1e-3) ? T(1) - d2 * (T(0.5) - T(0.375) * d2) : T(1) / std::sqrt(T(1) + d2);
    const T ncp = (cp - d * sp) * norm;
    sp = (sp + d * cp) * norm;
    cp = ncp;
    converged = std::abs(d) <= tol;
  }
  if (!converged) return Visibility::kNoSolution;

  const Vec3<T> n(ca * cp, ca * sp, -sa), t(-sp, cp, T(0));
  const T pn = pc.dot(n);
  const T cn = c.dot(n);
  if (!(pn > T(0) && cn > T(0))) return Visibility::kNoSolution;
  const T s = cn + pn;
  const T lambda = cn / s;
  const Vec3<T> pm = pc - T(2) * pn * n;
  const Vec3<T> x = c + lambda * (pm - c);
  if (!(x.z() > T(0) && x.z() <= m.params().mirrorHeight)) return Visibility::kOffMirror;
  Mat<T, 2, 3> jK;
  if (!projectPinhole(m.params(), m.coneToCamera(x), px, jCone != nullptr ? &jK : nullptr))
    return Visibility::kBehindCamera;
  if (mirrorPoint != nullptr) *mirrorPoint = x;
  if (jCone == nullptr) return Visibility::kSeen;

  const T pt = pc.dot(t);
  const T ct = c.dot(t);
  const T s2 = T(2) * sp * cp;
  const T c2 = cp * cp - sp * sp;
  const T dg = T(2) * ca * (ga * c2 - gb * s2) + sa * (ge * sp + gc * cp);
  const Mat<T, 1, 3> dphi = (ct * n.transpose() + cn * t.transpose()) / (-dg);
  // dX/dphi at fixed P, with dn/dphi = cos a t.
  const T dpn = ca * pt;
  const T dcn = ca * ct;
  const Vec3<T> dpm = T(-2) * (dpn * n + pn * ca * t);
  const T is2 = T(1) / (s * s);
  const Vec3<T> dxPhi = ((dcn * pn - cn * dpn) * is2) * (pm - c) + lambda * dpm;
  // d(pixel)/d(X_C) times dX/dP, the outer products kept as 2-vectors times rows.
  const Mat<T, 2, 3> jx = jK * m.camRotation();
  const Vec2<T> jq = jx * (pm - c);
  const Vec2<T> jn = jx * n;
  const Vec2<T> jphi = jx * dxPhi;
  *jCone = lambda * jx + (-cn * is2 * jq - T(2) * lambda * jn) * n.transpose() + jphi * dphi;
  return Visibility::kSeen;
}

template <typename T>
Visibility projectExact(const SensorModel<T>& m, const PoseTransform<T>& pose, const Vec3<T>& pw,
                        Vec2<T>* px, Mat<T, 2, 3>* jPoint, Mat<T, 2, kPoseParams>* jPose) {
  Mat<T, 2, 3> jc;
  const bool wantCone = jPoint != nullptr || jPose != nullptr;
  const Visibility vis =
      projectExactCone<T>(m, pose.toCone(pw), px, nullptr, wantCone ? &jc : nullptr);
  if (vis != Visibility::kSeen) return vis;
  if (jPoint != nullptr) *jPoint = jc * pose.rotationT();
  if (jPose != nullptr) *jPose = jc * pose.coneJacobianPose(pw);
  return vis;
}

template <typename T>
Visibility projectExactCone(const SensorModel<T>& m, const Vec3<T>& pc, Vec2<T>* px,
                            Vec3<T>* mirrorPoint) {
  return projectExactCone<T>(m, pc, px, mirrorPoint, nullptr);
}

template <typename T>
Visibility projectExact(const SensorModel<T>& m, const PoseTransform<T>& pose, const Vec3<T>& pw,
                        Vec2<T>* px) {
  return projectExact<T>(m, pose, pw, px, nullptr, nullptr);
}

#define SYCLOP_INSTANTIATE(T)                                                                  \
  template bool backProjectCone<T>(const SensorModel<T>&, const Vec2<T>&, Ray<T>*);            \
  template bool backProject<T>(const SensorModel<T>&, const PoseTransform<T>&, const Vec2<T>&, \
                               Ray<T>*);                                                       \
  template Visibility projectExactCone<T>(const SensorModel<T>&, const Vec3<T>&, Vec2<T>*,     \
                                          Vec3<T>*);                                           \
  template Visibility projectExact<T>(const SensorModel<T>&, const PoseTransform<T>&,          \
                                      const Vec3<T>&, Vec2<T>*);                               \
  template Visibility projectExactCone<T>(const SensorModel<T>&, const Vec3<T>&, Vec2<T>*,     \
                                          Vec3<T>*, Mat<T, 2, 3>*);                            \
  template Visibility projectExact<T>(const SensorModel<T>&, const PoseTransform<T>&,          \
                                      const Vec3<T>&, Vec2<T>*, Mat<T, 2, 3>*,                 \
                                      Mat<T, 2, kPoseParams>*);
SYCLOP_INSTANTIATE(double)
SYCLOP_INSTANTIATE(float)
#undef SYCLOP_INSTANTIATE

}  // namespace syclop
