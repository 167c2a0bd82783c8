// Perlin gradient noise (Perlin 1985/2002) in 1, 2 and 3 dimensions, and fractal sums of it, as
// the lecture builds them: a pseudo-random gradient at every integer lattice point, the linear
// function with that gradient through the point, and a blend of the 2^n surrounding functions
// with the fade curve t³(6t² − 15t + 10) (C² continuous, so shading normals from it are smooth).
//
// Properties the tests check: noise is exactly 0 at every lattice point; it is continuous; its
// range is bounded (|p| ≤ √n / 2 for n dimensions); the same seed gives the same noise.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "core/math.h"

namespace glint {

class PerlinNoise {
 public:
  explicit PerlinNoise(uint32_t seed = 0);

  float noise1(float x) const;
  float noise2(float x, float y) const;
  float noise3(float x, float y, float z) const;
  float noise(const Vec3& p, int dimensions) const;  // dimensions 1, 2 or 3 (uses p.x, p.xy, p)

 private:
  int hash(int i) const { return perm_[size_t(i & 255)]; }
  std::array<uint8_t, 256> perm_;
};

// One octave of a fractal sum: weight · noise(frequency · p). The lecture's example
// 2.0·p(0.3x) + 1.0·p(x) + 0.3·p(2x) + 0.1·p(4x) is four octaves with these (frequency, weight).
struct NoiseOctave {
  float frequency = 1.0f;
  float weight = 1.0f;
};

struct FractalNoise {
  PerlinNoise noise;
  int dimensions = 3;
  std::vector<NoiseOctave> octaves{{1.0f, 1.0f}};

  float operator()(const Vec3& p) const {
    float sum = 0.0f;
    for (const NoiseOctave& o : octaves) sum += o.weight * noise.noise(o.frequency * p, dimensions);
    return sum;
  }
  // Bound on |sum|: Σ |weight| · √n / 2.
  float bound() const;
};

}  // namespace glint
