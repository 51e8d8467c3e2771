// The camera's sensor and electronics: the image irradiance left by the optics turned into 8-bit
// grey levels, deterministically per (seed, pixel).
#pragma once

#include <cstdint>

#include "syclop/algo/core/image.hpp"
#include "syclop/algo/simulator/renderer.hpp"

namespace syclop {

// Applies, per pixel, in the order a camera does (g in grey levels of the linear signal):
//  1. exposure gain      g = gain * irradiance      (the light collected: time, aperture)
//  2. shot noise         g += sqrt(g / shotNoise) * N1   (photon noise of g * shotNoise
//                        electrons, Gaussian approximation of Poisson; g < 0 counts as 0)
//  3. read noise         g += noiseSigma * N0
//  4. black level        g += blackLevel
//  5. saturation         g = clamp(g, 0, whiteLevel)
//  6. gamma encoding     g = 255 (g / 255)^gamma
//  7. quantisation       round to the nearest integer, 0..255
// N0, N1 are standard normal deviates from a counter-based hash of (seed, pixel index, stream),
// so the result depends neither on the thread count nor on the order of work. A step at its
// default (gain 1, shotNoise 0, noiseSigma 0, blackLevel 0, whiteLevel 255, gamma 1) is
// skipped or exact, which keeps the frames recorded before these options byte for byte.
// Requires validateRenderOptions(o) to pass; uses only the sensor options and the seed.
Image applySensorResponse(const GreyImage& irradiance, const RenderOptions& o);

}  // namespace syclop
