// The BVH answers nearest-hit queries exactly as a loop over every triangle would, one ray at a
// time and in packets.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Geometry>

#include "syclop/algo/simulator/bvh.hpp"

namespace syclop {
namespace {

// A soup of random triangles in a 4 m cube, with one material per triangle (albedo = index).
Scene randomSoup(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> pos(0, 4000), size(-150, 150);
  Scene s;
  for (int i = 0; i < n; ++i) {
    const Vec3<double> c(pos(rng), pos(rng), pos(rng));
    for (int k = 0; k < 3; ++k)
      s.vertices.push_back(c + Vec3<double>(size(rng), size(rng), size(rng)));
    s.materials.push_back({std::to_string(i), float(i) / float(n)});
    s.triangles.push_back(
        {{std::uint32_t(3 * i), std::uint32_t(3 * i + 1), std::uint32_t(3 * i + 2)},
         std::uint32_t(i)});
  }
  return s;
}

// Nearest hit by brute force (double precision Moller-Trumbore); -1 when none.
int bruteForce(const Scene& s, const Vec3<double>& o, const Vec3<double>& d, double* tBest) {
  int best = -1;
  *tBest = 1e300;
  for (size_t i = 0; i < s.triangles.size(); ++i) {
    const Vec3<double> a = s.vertices[s.triangles[i].v[0]];
    const Vec3<double> e1 = s.vertices[s.triangles[i].v[1]] - a,
                       e2 = s.vertices[s.triangles[i].v[2]] - a;
    const Vec3<double> p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-12) continue;
    const Vec3<double> tv = o - a;
    const double u = tv.dot(p) / det;
    const Vec3<double> q = tv.cross(e1);
    const double v = d.dot(q) / det;
    const double t = e2.dot(q) / det;
    if (u < 0 || u > 1 || v < 0 || u + v > 1 || t <= 1e-3 || t >= *tBest) continue;
    *tBest = t, best = int(i);
  }
  return best;
}

// Property: on 2,000 triangles and 3,000 random rays, the BVH finds the brute-force nearest
// triangle (the same one, or one at the same distance within 1e-3 mm) and misses when it misses.
TEST(Bvh, NearestHitMatchesBruteForce) {
  std::mt19937 rng(5);
  const Scene s = randomSoup(2000, rng);
  const Bvh bvh(s);
  EXPECT_GT(bvh.depth(), 5);
  std::uniform_real_distribution<double> pos(-500, 4500), dir(-1, 1);
  int hits = 0;
  for (int r = 0; r < 3000; ++r) {
    const Vec3<double> o(pos(rng), pos(rng), pos(rng));
    const Vec3<double> d = Vec3<double>(dir(rng), dir(rng), dir(rng)).normalized();
    double t;
    const int want = bruteForce(s, o, d, &t);
    RayHit hit;
    const bool got = bvh.intersect(o.cast<float>(), d.cast<float>(), 1e-3f,
                                   std::numeric_limits<float>::infinity(), &hit);
    ASSERT_EQ(got, want >= 0) << "ray " << r;
    if (!got) continue;
    ++hits;
    EXPECT_NEAR(hit.t, t, 1e-3 * std::max(1.0, t)) << "ray " << r;
    EXPECT_EQ(hit.albedo, s.materials[s.triangles[hit.triangle].material].albedo);
  }
  EXPECT_GT(hits, 300);
}

// Property: a packet's lanes get what the single-ray query gives, for coherent bundles (like a
// pixel's samples) and for scattered rays, with partly filled packets too.
TEST(Bvh, PacketMatchesSingleRays) {
  std::mt19937 rng(8);
  const Scene s = randomSoup(3000, rng);
  const Bvh bvh(s);
  std::uniform_real_distribution<double> pos(0, 4000), dir(-1, 1), jitter(-0.01, 0.01);
  int compared = 0;
  int hits = 0;
  for (int p = 0; p < 400; ++p) {
    const bool coherent = p % 2 == 0;
    const Vec3<double> o0(pos(rng), pos(rng), pos(rng));
    const Vec3<double> d0 = Vec3<double>(dir(rng), dir(rng), dir(rng)).normalized();
    RayPacket pk;
    pk.count = p % 5 == 0 ? 1 + p % kPacketSize : kPacketSize;
    for (int k = 0; k < pk.count; ++k) {
      const Vec3<double> o = coherent ? o0 : Vec3<double>(pos(rng), pos(rng), pos(rng));
      const Vec3<double> d =
          coherent ? (d0 + Vec3<double>(jitter(rng), jitter(rng), jitter(rng))).normalized()
                   : Vec3<double>(dir(rng), dir(rng), dir(rng)).normalized();
      pk.ox[k] = float(o.x());
      pk.oy[k] = float(o.y());
      pk.oz[k] = float(o.z());
      pk.dx[k] = float(d.x());
      pk.dy[k] = float(d.y());
      pk.dz[k] = float(d.z());
      pk.tMax[k] = std::numeric_limits<float>::infinity();
    }
    PacketHits ph;
    bvh.intersect(pk, 1e-3f, &ph);
    for (int k = 0; k < pk.count; ++k) {
      RayHit hit;
      const bool single = bvh.intersect(Vec3<float>(pk.ox[k], pk.oy[k], pk.oz[k]),
                                        Vec3<float>(pk.dx[k], pk.dy[k], pk.dz[k]), 1e-3f,
                                        std::numeric_limits<float>::infinity(), &hit);
      ASSERT_EQ(ph.hit[k], single) << "packet " << p << " lane " << k;
      if (single) {
        EXPECT_EQ(ph.albedo[k], hit.albedo) << "packet " << p << " lane " << k;
      }
      hits += single;
      ++compared;
    }
  }
  EXPECT_GT(compared, 5000);
  EXPECT_GT(hits, 500);
}

// Property: an empty scene is hit by nothing.
TEST(Bvh, EmptySceneIsNeverHit) {
  const Bvh bvh(Scene{});
  RayHit hit;
  EXPECT_FALSE(bvh.intersect(Vec3<float>(0, 0, 0), Vec3<float>(1, 0, 0), 0, 1e30f, &hit));
  RayPacket pk;
  pk.count = 1;
  pk.ox[0] = pk.oy[0] = pk.oz[0] = 0;
  pk.dx[0] = 1;
  pk.dy[0] = pk.dz[0] = 0;
  pk.tMax[0] = 1e30f;
  PacketHits ph;
  bvh.intersect(pk, 0, &ph);
  EXPECT_FALSE(ph.hit[0]);
}

}  // namespace
}  // namespace syclop
