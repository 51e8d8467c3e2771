// Fuzz target: floor-plan parsing (floorplan.txt). Whatever the input, parsing must not crash;
// a refusal is one line naming the file; an accepted plan gives a scene that keeps the Scene
// invariant (every index in range, every vertex finite) and landmarks that are finite, on
// targets of a valid size.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "syclop/formats/floorplan_file.hpp"
#include "syclop/formats/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const syclop::Result<syclop::Map> map = syclop::parseFloorPlan(text, "fuzz");
  if (!map) {
    const std::string& message = map.error().message;
    if (message.rfind("fuzz", 0) != 0 || message.find('\n') != std::string::npos) std::abort();
    return 0;
  }
  const syclop::Scene& scene = map->scene;
  for (const syclop::Vec3<double>& v : scene.vertices)
    if (!v.allFinite()) std::abort();
  for (const syclop::SceneTriangle& t : scene.triangles) {
    if (t.material >= scene.materials.size()) std::abort();
    for (const std::uint32_t i : t.v)
      if (i >= scene.vertices.size()) std::abort();
  }
  if (map->landmarks.empty()) std::abort();
  for (const syclop::Landmark& l : map->landmarks) {
    if (!l.position.allFinite()) std::abort();
    if (!(l.squareWidthMm >= syclop::kMinSquareMm && l.squareWidthMm <= syclop::kMaxSquareMm))
      std::abort();
    if (!(l.squareHeightMm >= syclop::kMinSquareMm && l.squareHeightMm <= syclop::kMaxSquareMm))
      std::abort();
  }
  return 0;
}
