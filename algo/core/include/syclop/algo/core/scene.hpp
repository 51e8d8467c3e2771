// A 3-D scene as the renderer sees it: triangles in world millimetres, each with a grey albedo.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "syclop/algo/core/types.hpp"

namespace syclop {

// A surface's material: its name in the map and its albedo, 0 (black) to 1 (white); the grey
// level it renders as is 255 * albedo (SPEC §4).
struct Material {
  std::string name;
  float albedo = 0;
};

struct SceneTriangle {
  std::array<std::uint32_t, 3> v;  // indices into Scene::vertices
  std::uint32_t material;          // index into Scene::materials
};

// Invariant (checked by the map loader, assumed by the BVH): every index is in range and every
// vertex is finite.
struct Scene {
  std::vector<Vec3<double>> vertices;  // mm, world frame
  std::vector<SceneTriangle> triangles;
  std::vector<Material> materials;
};

}  // namespace syclop
