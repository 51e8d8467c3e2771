// Fuzz target: the camera file (TOML render options). A refusal is one line naming the file; an
// accepted file gives options that pass the renderer's own validation, and parsing the same
// text over those options changes nothing (every key sets its option, whatever the base).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_contract.hpp"
#include "syclop/formats/camera_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using syclop::fuzz::require;
  const auto parse = [](const std::string& file, const std::string& name) {
    return syclop::parseCameraFile(file, name);
  };
  const auto options = syclop::fuzz::acceptedOrRefused(data, size, "fuzz", parse);
  if (!options) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  require(!syclop::validateRenderOptions(*options));
  const syclop::Result<syclop::RenderOptions> again =
      syclop::parseCameraFile(text, "again", *options);
  require(again.ok() && !syclop::validateRenderOptions(*again));
  require(again->gain == options->gain && again->gamma == options->gamma);
  require(again->motion.subposes == options->motion.subposes);
  return 0;
}
