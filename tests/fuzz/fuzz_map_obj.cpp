// Fuzz target: an OBJ map's scene, scene.obj and its material file. The input is the OBJ text,
// a NUL byte, then the MTL text (no NUL: the material file is missing). A refusal is one line
// naming the file; an accepted scene keeps the Scene invariant with every vertex inside the
// map's coordinate range, and a BVH can be built over it (a vertex beyond float's range once
// made that build write out of bounds).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_contract.hpp"
#include "syclop/algo/simulator/bvh.hpp"
#include "syclop/formats/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using syclop::fuzz::require;
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::size_t split = input.find('\0');
  const std::string objText = input.substr(0, split);
  const auto readMtl = [&](const std::string& mtllib) -> syclop::Result<std::string> {
    if (split == std::string::npos) return syclop::Error{"fuzz/" + mtllib + ": cannot open"};
    return input.substr(split + 1);
  };
  const syclop::Result<syclop::Scene> scene =
      syclop::parseSceneObj(objText, "fuzz/scene.obj", readMtl);
  if (!scene) {
    syclop::fuzz::requireOneLineError(scene.error(), "fuzz/");
    return 0;
  }
  require(!scene->triangles.empty());
  syclop::fuzz::requireValidScene(*scene, syclop::kMaxMapCoordinateMm);
  const syclop::Bvh bvh(*scene);
  return 0;
}
