// Bounding-volume hierarchy over a scene's triangles: nearest-hit ray queries for the renderer.
#pragma once

#include <cstdint>
#include <vector>

#include "syclop/algo/core/scene.hpp"

namespace syclop {

// What a ray meets first.
struct RayHit {
  float t = 0;                               // along the ray, in units of the direction's length
  std::uint32_t triangle = 0;                // index into Scene::triangles
  float albedo = 0;                          // of the triangle's material, 0..1
  Vec3<float> normal = Vec3<float>::Zero();  // of the triangle (not unit, either side)
};

// Up to kPacketSize rays traced together. Coherent rays (the samples of one pixel) visit nearly
// the same nodes, so a packet pays for each node once, and the per-lane loops vectorise.
inline constexpr int kPacketSize = 16;

struct RayPacket {
  // Origins and directions, mm, world frame, one lane per ray; lanes >= count are ignored.
  alignas(64) float ox[kPacketSize], oy[kPacketSize], oz[kPacketSize];
  alignas(64) float dx[kPacketSize], dy[kPacketSize], dz[kPacketSize];
  alignas(64) float tMax[kPacketSize];  // each lane looks for hits with tMin < t < tMax
  int count = 0;
};

struct PacketHits {
  float albedo[kPacketSize];  // of the nearest hit; 0 where a lane hits nothing
  bool hit[kPacketSize];
};

// A binary BVH built with the surface-area heuristic over binned centroids. Queries run in
// float: scene coordinates are a few metres and rays leave the mirror, so float's 1e-7 relative
// precision is well below a hundredth of a pixel. Immutable once built; queries are const and
// safe from many threads.
class Bvh {
 public:
  Bvh() = default;
  explicit Bvh(const Scene& scene);

  // The nearest triangle hit with tMin < t < tMax (origin and direction in mm, world frame);
  // false when there is none. Triangles are two-sided; a ray through a shared edge hits one of
  // the two triangles (the barycentric test is widened by 1e-6 for that).
  bool intersect(const Vec3<float>& origin, const Vec3<float>& dir, float tMin, float tMax,
                 RayHit* hit) const;

  // The same query for every lane of a packet; the result of a lane is the one the single-ray
  // query gives, up to which of two triangles at exactly the same distance wins.
  // tHit, if given, receives each hit lane's distance (in units of its direction's length).
  void intersect(const RayPacket& packet, float tMin, PacketHits* hits,
                 float* tHit = nullptr) const;

  bool empty() const { return tris_.empty(); }
  int nodeCount() const { return int(nodes_.size()); }
  int depth() const { return depth_; }

 private:
  // 32 bytes: an inner node has count == 0 and its children at first and first + 1.
  struct Node {
    float lo[3];
    std::uint32_t first;
    float hi[3];
    std::uint32_t count;
  };
  // Triangle ready for the Moller-Trumbore test: one vertex and two edges.
  struct Tri {
    float v0[3], e1[3], e2[3];
    float albedo;
    std::uint32_t index;
  };

  void build(const Scene& scene);
  static void packetTriangle(const RayPacket& packet, const Tri& tri, std::uint32_t index,
                             float tMin, float* best, std::uint32_t* bestTri);

  std::vector<Node> nodes_;
  std::vector<Tri> tris_;
  int depth_ = 0;
};

}  // namespace syclop
