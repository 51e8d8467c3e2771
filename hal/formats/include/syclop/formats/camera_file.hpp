// The camera file (TOML) and the built-in camera profiles: the optics, sensor and exposure
// options of `syclop render` (board/cameras/README.md). Motion is per frame, not in here.
#pragma once

#include <string>
#include <vector>

#include "syclop/algo/core/result.hpp"
#include "syclop/algo/simulator/renderer.hpp"

namespace syclop {

// Parses camera-file text over `base`: every key is optional and sets one option (the others
// keep their values in base); unknown keys are refused. Keys are the command-line options'
// names without "--" and with '_' for '-' (black_level for --black-level). A wrong type or an
// out-of-range value gives one line naming the file, line, key and value, e.g.
// `cam.toml:3: key 'gain' = 20: must be 0.01..10`; `name` stands for the file.
Result<RenderOptions> parseCameraFile(const std::string& text, const std::string& name,
                                      const RenderOptions& base = {});

// Reads and parses a camera file.
Result<RenderOptions> loadCameraFile(const std::string& path, const RenderOptions& base = {});

// The names of the built-in profiles, whose values are compiled in; board/cameras/NAME.toml
// holds the same values (a test checks that they agree).
std::vector<std::string> cameraProfileNames();

// `--camera ARG`: a built-in profile when ARG has no '/' and does not end in ".toml", else a
// camera file; applied over `base` like parseCameraFile.
Result<RenderOptions> loadCamera(const std::string& fileOrProfile, const RenderOptions& base = {});

}  // namespace syclop
