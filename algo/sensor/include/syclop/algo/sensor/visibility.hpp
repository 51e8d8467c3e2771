// Why a point does or does not reach the image (SPEC §3 steps 3, 5, 6).
#pragma once

#include <cstdint>

namespace syclop {

enum class Visibility : std::uint8_t {
  kSeen,
  kOnAxis,        // on the cone axis: no radial half-plane, no single image point
  kBehindMirror,  // not in front of the mirror surface (step 3), e.g. inside the cone
  kOffMirror,     // the ray meets the generatrix below the apex or above the rim (step 5)
  kBehindCamera,  // behind the image plane (step 6)
  kNoSolution,    // exact model only: no mirror point satisfies the reflection law
};

constexpr const char* visibilityName(Visibility v) {
  switch (v) {
    case Visibility::kSeen:
      return "seen";
    case Visibility::kOnAxis:
      return "on the mirror axis";
    case Visibility::kBehindMirror:
      return "behind the mirror surface";
    case Visibility::kOffMirror:
      return "reflection off the mirror";
    case Visibility::kBehindCamera:
      return "behind the camera";
    case Visibility::kNoSolution:
      return "no reflection point";
  }
  return "?";
}

}  // namespace syclop
