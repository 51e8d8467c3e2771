// The sensor's response: gain, photon and read noise, black level, saturation, gamma, 8 bits.
#include "syclop/algo/simulator/sensor_response.hpp"

#include <algorithm>
#include <cmath>

namespace syclop {

namespace {

// splitmix64 (Steele, Lea, Flood 2014): a bijective 64-bit mixer; hashing a counter gives
// independent-looking streams with no state to share between threads.
std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// The noise sources, each its own stream of deviates. Read noise keeps the stream the renderer
// has always drawn (the seed as is), so frames without the other sources do not change.
enum class NoiseStream : std::uint64_t {
  kRead = 0,
  kShot = 0xD6E8FEB86659FD93ull,  // any odd constant far from small seeds
};

// A standard normal deviate for pixel `index` of a stream (Box-Muller on two uniforms).
double gaussianAt(std::uint64_t seed, NoiseStream stream, std::uint64_t index) {
  const std::uint64_t h1 = splitmix64(splitmix64(seed ^ std::uint64_t(stream)) ^ index);
  const std::uint64_t h2 = splitmix64(h1);
  const double u1 = (double(h1 >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]: log is finite
  const double u2 = double(h2 >> 11) * 0x1.0p-53;
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi<double> * u2);
}

}  // namespace

Image applySensorResponse(const GreyImage& irradiance, const RenderOptions& o) {
  const int w = irradiance.width;
  const int h = irradiance.height;
  Image img(w, h);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      const std::uint64_t index = std::uint64_t(j) * std::uint64_t(w) + std::uint64_t(i);
      double g = o.gain * double(irradiance.pixels[index]);
      if (o.shotNoise > 0)
        g += std::sqrt(std::max(g, 0.0) / o.shotNoise) *
             gaussianAt(o.seed, NoiseStream::kShot, index);
      if (o.noiseSigma > 0) g += o.noiseSigma * gaussianAt(o.seed, NoiseStream::kRead, index);
      g = std::clamp(g + o.blackLevel, 0.0, o.whiteLevel);
      if (o.gamma != 1) g = 255 * std::pow(g / 255, o.gamma);
      img.at(i, j) = std::uint8_t(std::clamp(std::floor(g + 0.5), 0.0, 255.0));
    }
  return img;
}

}  // namespace syclop
