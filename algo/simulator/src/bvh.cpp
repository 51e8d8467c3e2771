// BVH construction (binned surface-area heuristic) and nearest-hit traversal.
#include "syclop/algo/simulator/bvh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace syclop {

namespace {

constexpr int kBins = 16;
constexpr std::uint32_t kMaxLeaf = 8;
constexpr int kMaxDepth = 60;  // traversal stack is 64; SAH trees of real maps stay near 25
constexpr float kTraversalCost = 1.0f;
constexpr float kTriangleCost = 1.5f;

struct Box {
  float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                 std::numeric_limits<float>::max()};
  float hi[3] = {-std::numeric_limits<float>::max(), -std::numeric_limits<float>::max(),
                 -std::numeric_limits<float>::max()};

  void grow(const float p[3]) {
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], p[k]), hi[k] = std::max(hi[k], p[k]);
  }
  void grow(const Box& b) {
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], b.lo[k]), hi[k] = std::max(hi[k], b.hi[k]);
  }
  bool valid() const { return lo[0] <= hi[0]; }
  float area() const {
    if (!valid()) return 0;
    const float dx = hi[0] - lo[0];
    const float dy = hi[1] - lo[1];
    const float dz = hi[2] - lo[2];
    return 2 * (dx * dy + dy * dz + dz * dx);
  }
};

struct BuildItem {
  Box box;
  float centre[3];
  std::uint32_t tri;
};

}  // namespace

Bvh::Bvh(const Scene& scene) {
  build(scene);
}

void Bvh::build(const Scene& scene) {
  const size_t n = scene.triangles.size();
  std::vector<BuildItem> items(n);
  for (size_t i = 0; i < n; ++i) {
    BuildItem& it = items[i];
    for (int c = 0; c < 3; ++c) {
      const Vec3<float> p = scene.vertices[scene.triangles[i].v[c]].cast<float>();
      const float q[3] = {p.x(), p.y(), p.z()};
      it.box.grow(q);
    }
    for (int k = 0; k < 3; ++k) it.centre[k] = 0.5f * (it.box.lo[k] + it.box.hi[k]);
    it.tri = std::uint32_t(i);
  }
  nodes_.clear();
  nodes_.reserve(2 * n + 1);
  nodes_.push_back({});
  depth_ = 0;
  if (n == 0) return;

  // Each entry: node to fill and its range of items; children are appended as a pair.
  struct Task {
    std::uint32_t node, begin, end;
    int depth;
  };
  std::vector<Task> tasks{{0, 0, std::uint32_t(n), 1}};
  while (!tasks.empty()) {
    const Task task = tasks.back();
    tasks.pop_back();
    depth_ = std::max(depth_, task.depth);
    Box bounds, centres;
    for (std::uint32_t i = task.begin; i < task.end; ++i) {
      bounds.grow(items[i].box);
      centres.grow(items[i].centre);
    }
    Node& node = nodes_[task.node];
    for (int k = 0; k < 3; ++k) node.lo[k] = bounds.lo[k], node.hi[k] = bounds.hi[k];
    const std::uint32_t count = task.end - task.begin;

    // Best binned SAH split over the three axes.
    int bestAxis = -1;
    int bestBin = 0;
    float bestCost = std::numeric_limits<float>::max();
    for (int axis = 0; axis < 3 && count > 1; ++axis) {
      const float extent = centres.hi[axis] - centres.lo[axis];
      if (!(extent > 0)) continue;
      Box binBox[kBins];
      std::uint32_t binCount[kBins] = {};
      const float scale = kBins / extent;
      for (std::uint32_t i = task.begin; i < task.end; ++i) {
        const int b = std::min(kBins - 1, int((items[i].centre[axis] - centres.lo[axis]) * scale));
        binBox[b].grow(items[i].box);
        ++binCount[b];
      }
      float rightArea[kBins];
      std::uint32_t rightCount[kBins];
      Box acc;
      std::uint32_t c = 0;
      for (int b = kBins - 1; b > 0; --b) {
        acc.grow(binBox[b]);
        c += binCount[b];
        rightArea[b] = acc.area();
        rightCount[b] = c;
      }
      acc = Box{};
      c = 0;
      for (int b = 0; b < kBins - 1; ++b) {
        acc.grow(binBox[b]);
        c += binCount[b];
        if (c == 0 || rightCount[b + 1] == 0) continue;
        const float cost = acc.area() * float(c) + rightArea[b + 1] * float(rightCount[b + 1]);
        if (cost < bestCost) bestCost = cost, bestAxis = axis, bestBin = b;
      }
    }
    const float leafCost = kTriangleCost * float(count);
    const float splitCost =
        kTraversalCost + kTriangleCost * bestCost / std::max(bounds.area(), 1e-30f);
    const bool forceSplit = count > kMaxLeaf;
    if (task.depth >= kMaxDepth || count <= 1 || (!forceSplit && splitCost >= leafCost) ||
        (bestAxis < 0 && !forceSplit)) {
      node.first = task.begin;
      node.count = count;
      continue;
    }

    std::uint32_t mid;
    if (bestAxis >= 0) {
      const float extent = centres.hi[bestAxis] - centres.lo[bestAxis];
      const float scale = kBins / extent;
      const auto goesLeft = [&](const BuildItem& it) {
        return std::min(kBins - 1, int((it.centre[bestAxis] - centres.lo[bestAxis]) * scale)) <=
               bestBin;
      };
      mid = std::uint32_t(
          std::partition(items.begin() + task.begin, items.begin() + task.end, goesLeft) -
          items.begin());
    } else {
      mid = task.begin + count / 2;  // all centres coincide: any split is as good
    }
    const std::uint32_t left = std::uint32_t(nodes_.size());
    nodes_.push_back({});
    nodes_.push_back({});
    nodes_[task.node].first = left;
    nodes_[task.node].count = 0;
    tasks.push_back({left, task.begin, mid, task.depth + 1});
    tasks.push_back({left + 1, mid, task.end, task.depth + 1});
  }

  // Leaves refer to ranges of items; store the triangles in that order.
  tris_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const SceneTriangle& st = scene.triangles[items[i].tri];
    const Vec3<double>& a = scene.vertices[st.v[0]];
    const Vec3<double> e1 = scene.vertices[st.v[1]] - a;
    const Vec3<double> e2 = scene.vertices[st.v[2]] - a;
    Tri& t = tris_[i];
    for (int k = 0; k < 3; ++k)
      t.v0[k] = float(a[k]), t.e1[k] = float(e1[k]), t.e2[k] = float(e2[k]);
    t.albedo = scene.materials[st.material].albedo;
    t.index = items[i].tri;
  }
}

namespace {

inline void cross(const float a[3], const float b[3], float out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}
inline float dot(const float a[3], const float b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// Depth-first traversal, nearer child first, for one ray or a packet. slab(node, &entry): whether
// the ray(s) enter the node's box before their best hit, and where; leaf(node): tests its
// triangles; cull(): the distance beyond which a pending node is hidden by the hits so far. The
// farther child waits on a stack with its entry distance, so that a pop can skip a node that a
// hit found since then already hides.
template <class Nodes, class Slab, class Leaf, class Cull>
void traverseNearFirst(const Nodes& nodes, Slab&& slab, Leaf&& leaf, Cull&& cull) {
  std::uint32_t stack[64];
  float stackT[64];
  int top = 0;
  std::uint32_t current = 0;
  float entry;
  if (!slab(nodes[0], &entry)) return;  // also the single-leaf tree's only test
  for (;;) {
    const auto& nd = nodes[current];
    if (nd.count > 0) {
      leaf(nd);
    } else {
      float ta, tb;
      const bool ha = slab(nodes[nd.first], &ta);
      const bool hb = slab(nodes[nd.first + 1], &tb);
      if (ha && hb) {
        // Nearer child first; the farther one is often culled by then.
        const bool aFirst = ta <= tb;
        stackT[top] = aFirst ? tb : ta;
        stack[top++] = aFirst ? nd.first + 1 : nd.first;
        current = aFirst ? nd.first : nd.first + 1;
        continue;
      }
      if (ha || hb) {
        current = ha ? nd.first : nd.first + 1;
        continue;
      }
    }
    // Pop, skipping nodes that the hits so far now hide.
    const float hidden = cull();
    bool found = false;
    while (top > 0) {
      --top;
      if (stackT[top] <= hidden) {
        current = stack[top];
        found = true;
        break;
      }
    }
    if (!found) return;
  }
}

}  // namespace

bool Bvh::intersect(const Vec3<float>& origin, const Vec3<float>& dir, float tMin, float tMax,
                    RayHit* hit) const {
  if (tris_.empty()) return false;
  const float o[3] = {origin.x(), origin.y(), origin.z()};
  const float d[3] = {dir.x(), dir.y(), dir.z()};
  float inv[3];
  for (int k = 0; k < 3; ++k) {
    // A zero component would make (lo - o) * inf a NaN on the slab plane; a huge finite
    // reciprocal keeps the slab test ordered.
    const float dk = std::abs(d[k]) < 1e-30f ? std::copysign(1e-30f, d[k]) : d[k];
    inv[k] = 1.0f / dk;
  }
  constexpr float kEdge = 1e-6f;

  float best = tMax;
  std::uint32_t bestTri = std::numeric_limits<std::uint32_t>::max();
  const auto slab = [&](const Node& nd, float* tEnter) {
    float t0 = tMin;
    float t1 = best;
    for (int k = 0; k < 3; ++k) {
      float a = (nd.lo[k] - o[k]) * inv[k];
      float b = (nd.hi[k] - o[k]) * inv[k];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
    }
    *tEnter = t0;
    return t0 <= t1;
  };

  const auto leaf = [&](const Node& nd) {
    for (std::uint32_t i = nd.first; i < nd.first + nd.count; ++i) {
      const Tri& tr = tris_[i];
      float p[3];
      cross(d, tr.e2, p);
      const float det = dot(tr.e1, p);
      if (std::abs(det) < 1e-20f) continue;
      const float invDet = 1.0f / det;
      const float s[3] = {o[0] - tr.v0[0], o[1] - tr.v0[1], o[2] - tr.v0[2]};
      const float u = dot(s, p) * invDet;
      if (u < -kEdge || u > 1 + kEdge) continue;
      float q[3];
      cross(s, tr.e1, q);
      const float v = dot(d, q) * invDet;
      if (v < -kEdge || u + v > 1 + kEdge) continue;
      const float t = dot(tr.e2, q) * invDet;
      if (t > tMin && t < best) best = t, bestTri = i;
    }
  };
  traverseNearFirst(nodes_, slab, leaf, [&] { return best; });
  if (bestTri == std::numeric_limits<std::uint32_t>::max()) return false;
  hit->t = best;
  hit->triangle = tris_[bestTri].index;
  hit->albedo = tris_[bestTri].albedo;
  const Tri& t = tris_[bestTri];
  hit->normal =
      Vec3<float>(t.e1[1] * t.e2[2] - t.e1[2] * t.e2[1], t.e1[2] * t.e2[0] - t.e1[0] * t.e2[2],
                  t.e1[0] * t.e2[1] - t.e1[1] * t.e2[0]);
  return true;
}

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
inline float minOf(float a, float b) {
  return b < a ? b : a;
}
inline float maxOf(float a, float b) {
  return a < b ? b : a;
}

}  // namespace

// Moller-Trumbore for every lane of a packet against one triangle, keeping the nearer hit.
// `&`, not `&&`, and selects: no branch in the lane loop, which then vectorises.
void Bvh::packetTriangle(const RayPacket& pk, const Tri& tr, std::uint32_t index, float tMin,
                         float* best, std::uint32_t* bestTri) {
  constexpr float kEdge = 1e-6f;
  for (int k = 0; k < kPacketSize; ++k) {
    const float px = pk.dy[k] * tr.e2[2] - pk.dz[k] * tr.e2[1];
    const float py = pk.dz[k] * tr.e2[0] - pk.dx[k] * tr.e2[2];
    const float pz = pk.dx[k] * tr.e2[1] - pk.dy[k] * tr.e2[0];
    const float det = tr.e1[0] * px + tr.e1[1] * py + tr.e1[2] * pz;
    const float invDet = 1.0f / det;
    const float sx = pk.ox[k] - tr.v0[0];
    const float sy = pk.oy[k] - tr.v0[1];
    const float sz = pk.oz[k] - tr.v0[2];
    const float u = (sx * px + sy * py + sz * pz) * invDet;
    const float qx = sy * tr.e1[2] - sz * tr.e1[1];
    const float qy = sz * tr.e1[0] - sx * tr.e1[2];
    const float qz = sx * tr.e1[1] - sy * tr.e1[0];
    const float v = (pk.dx[k] * qx + pk.dy[k] * qy + pk.dz[k] * qz) * invDet;
    const float t = (tr.e2[0] * qx + tr.e2[1] * qy + tr.e2[2] * qz) * invDet;
    const bool h = (std::abs(det) >= 1e-20f) & (u >= -kEdge) & (u <= 1 + kEdge) & (v >= -kEdge) &
                   (u + v <= 1 + kEdge) & (t > tMin) & (t < best[k]);
    best[k] = h ? t : best[k];
    bestTri[k] = h ? index : bestTri[k];
  }
}

void Bvh::intersect(const RayPacket& pk, float tMin, PacketHits* hits, float* tHit) const {
  constexpr int kN = kPacketSize;
  alignas(64) float ix[kN], iy[kN], iz[kN], best[kN];
  std::uint32_t bestTri[kN];
  const auto reciprocal = [](float d) {
    return 1.0f / (std::abs(d) < 1e-30f ? std::copysign(1e-30f, d) : d);
  };
  for (int k = 0; k < kN; ++k) {
    ix[k] = reciprocal(pk.dx[k]);
    iy[k] = reciprocal(pk.dy[k]);
    iz[k] = reciprocal(pk.dz[k]);
    // An unused lane gets an empty interval, so no box and no triangle ever counts for it.
    best[k] = k < pk.count ? pk.tMax[k] : -1.0f;
    bestTri[k] = std::numeric_limits<std::uint32_t>::max();
  }
  for (int k = 0; k < kN; ++k) hits->albedo[k] = 0, hits->hit[k] = false;
  if (tris_.empty() || pk.count <= 0) return;

  // Whether any lane enters the box before its best hit; *entry: the earliest such entry.
  // Written as selects and by-value min/max so that the lane loops vectorise.
  const auto slab = [&](const Node& nd, float* entry) {
    alignas(64) float enter[kN];
    for (int k = 0; k < kN; ++k) {
      const float ax = (nd.lo[0] - pk.ox[k]) * ix[k];
      const float bx = (nd.hi[0] - pk.ox[k]) * ix[k];
      const float ay = (nd.lo[1] - pk.oy[k]) * iy[k];
      const float by = (nd.hi[1] - pk.oy[k]) * iy[k];
      const float az = (nd.lo[2] - pk.oz[k]) * iz[k];
      const float bz = (nd.hi[2] - pk.oz[k]) * iz[k];
      const float t0 = maxOf(maxOf(maxOf(tMin, minOf(ax, bx)), minOf(ay, by)), minOf(az, bz));
      const float t1 = minOf(minOf(minOf(best[k], maxOf(ax, bx)), maxOf(ay, by)), maxOf(az, bz));
      enter[k] = t0 <= t1 ? t0 : kInf;
    }
    float first = kInf;
    for (int k = 0; k < kN; ++k) first = minOf(first, enter[k]);
    *entry = first;
    return first < kInf;
  };
  const auto latestBest = [&] {
    float m = -1.0f;
    for (int k = 0; k < kN; ++k) m = maxOf(m, best[k]);
    return m;
  };

  // A node is hidden only when every lane's best hit hides it.
  float worstBest = std::numeric_limits<float>::infinity();
  const auto leaf = [&](const Node& nd) {
    for (std::uint32_t i = nd.first; i < nd.first + nd.count; ++i)
      packetTriangle(pk, tris_[i], i, tMin, best, bestTri);
    worstBest = latestBest();
  };
  traverseNearFirst(nodes_, slab, leaf, [&] { return worstBest; });
  for (int k = 0; k < pk.count; ++k) {
    if (bestTri[k] == std::numeric_limits<std::uint32_t>::max()) continue;
    hits->albedo[k] = tris_[bestTri[k]].albedo;
    hits->hit[k] = true;
    if (tHit != nullptr) tHit[k] = best[k];
  }
}

}  // namespace syclop
