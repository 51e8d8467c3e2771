// Exact reflection on the cone mirror (SPEC §4).
#include "syclop/algo/exact_model.hpp"

#include <limits>

#include "syclop/algo/camera.hpp"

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

namespace {

// For a tangent plane of azimuth phi (normal n, containing the apex and the generatrix g):
// P' = P mirrored in it, X = where the segment camera centre -> P' crosses it. The reflection
// law holds iff X lies on the generatrix, i.e. its component along t = dn/dphi / cos a is 0.
template <typename T>
struct TangentPlaneCrossing {
  T f, df;     // X . t and its derivative in phi
  Vec3<T> x;   // the crossing, cone frame
  bool valid;  // P and the camera both strictly in front of the plane
};

template <typename T>
TangentPlaneCrossing<T> crossTangentPlane(const SensorModel<T>& m, const Vec3<T>& p,
                                          const Vec3<T>& c, T phi) {
  const T sa = m.sinAlpha(), ca = m.cosAlpha();
  const T cp = std::cos(phi), sp = std::sin(phi);
  const Vec3<T> n(ca * cp, ca * sp, -sa), t(-sp, cp, T(0)), dt(-cp, -sp, T(0));
  const T pn = p.dot(n), cn = c.dot(n);
  TangentPlaneCrossing<T> r;
  r.valid = pn > T(0) && cn > T(0);
  const T dpn = ca * p.dot(t), dcn = ca * c.dot(t);  // dn/dphi = cos a * t
  const Vec3<T> pm = p - T(2) * pn * n;
  const Vec3<T> dpm = T(-2) * (dpn * n + pn * ca * t);
  const T s = cn + pn;
  const T lambda = cn / s;
  const T dlambda = (dcn * pn - cn * dpn) / (s * s);
  r.x = c + lambda * (pm - c);
  const Vec3<T> dx = dlambda * (pm - c) + lambda * dpm;
  r.f = r.x.dot(t);
  r.df = dx.dot(t) + r.x.dot(dt);
  return r;
}

}  // namespace

template <typename T>
Visibility projectExactCone(const SensorModel<T>& m, const Vec3<T>& pc, Vec2<T>* px,
                            Vec3<T>* mirrorPoint) {
  const T sa = m.sinAlpha(), ca = m.cosAlpha();
  const T rho = std::sqrt(pc.x() * pc.x() + pc.y() * pc.y());
  if (!(rho * ca - pc.z() * sa > T(0))) return Visibility::kBehindMirror;
  if (!(rho > T(0))) return Visibility::kOnAxis;

  // Newton on the azimuth from the point's own azimuth, exact when the camera is on the axis.
  const Vec3<T>& c = m.camCentre();
  T phi = std::atan2(pc.y(), pc.x());
  const T tol = T(64) * std::numeric_limits<T>::epsilon();
  TangentPlaneCrossing<T> r{};
  bool converged = false;
  for (int it = 0; it < 30 && !converged; ++it) {
    r = crossTangentPlane(m, pc, c, phi);
    if (!r.valid || r.df == T(0)) return Visibility::kNoSolution;
    const T step = r.f / r.df;
    phi -= step;
    converged = std::abs(step) <= tol;
  }
  if (!converged) return Visibility::kNoSolution;
  r = crossTangentPlane(m, pc, c, phi);
  if (!r.valid) return Visibility::kNoSolution;
  if (!(r.x.z() > T(0) && r.x.z() <= m.params().mirrorHeight)) return Visibility::kOffMirror;
  if (!projectPinhole(m.params(), m.coneToCamera(r.x), px)) return Visibility::kBehindCamera;
  if (mirrorPoint != nullptr) *mirrorPoint = r.x;
  return Visibility::kSeen;
}

template <typename T>
Visibility projectExact(const SensorModel<T>& m, const PoseTransform<T>& pose, const Vec3<T>& pw,
                        Vec2<T>* px) {
  return projectExactCone(m, pose.toCone(pw), px);
}

#define SYCLOP_INSTANTIATE(T)                                                                  \
  template bool backProjectCone<T>(const SensorModel<T>&, const Vec2<T>&, Ray<T>*);            \
  template bool backProject<T>(const SensorModel<T>&, const PoseTransform<T>&, const Vec2<T>&, \
                               Ray<T>*);                                                       \
  template Visibility projectExactCone<T>(const SensorModel<T>&, const Vec3<T>&, Vec2<T>*,     \
                                          Vec3<T>*);                                           \
  template Visibility projectExact<T>(const SensorModel<T>&, const PoseTransform<T>&,          \
                                      const Vec3<T>&, Vec2<T>*);
SYCLOP_INSTANTIATE(double)
SYCLOP_INSTANTIATE(float)
#undef SYCLOP_INSTANTIATE

}  // namespace syclop
