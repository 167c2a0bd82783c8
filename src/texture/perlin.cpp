#include "texture/perlin.h"

#include <cmath>
#include <numeric>

namespace glint {

namespace {

float fade(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }
float lerp(float t, float a, float b) { return a + t * (b - a); }

// Gradients: 1D ±1…±8 scaled to [−1, 1]; 2D the 8 unit directions; 3D the 12 cube-edge
// midpoints of improved noise (length √2, normalised so that |gradient| = 1).
float grad1(int h, float x) {
  const float g = float((h & 7) + 1) / 8.0f;
  return (h & 8 ? -g : g) * x;
}
float grad2(int h, float x, float y) {
  constexpr float k = 0.70710678f;
  switch (h & 7) {
    case 0: return x;
    case 1: return -x;
    case 2: return y;
    case 3: return -y;
    case 4: return k * (x + y);
    case 5: return k * (x - y);
    case 6: return k * (-x + y);
    default: return k * (-x - y);
  }
}
float grad3(int h, float x, float y, float z) {
  constexpr float k = 0.70710678f;
  switch (h % 12) {
    case 0: return k * (x + y);
    case 1: return k * (-x + y);
    case 2: return k * (x - y);
    case 3: return k * (-x - y);
    case 4: return k * (x + z);
    case 5: return k * (-x + z);
    case 6: return k * (x - z);
    case 7: return k * (-x - z);
    case 8: return k * (y + z);
    case 9: return k * (-y + z);
    case 10: return k * (y - z);
    default: return k * (-y - z);
  }
}

// Lattice cell of a coordinate. Coordinates beyond 2^24 have no fraction left in float: the
// noise is 0 there (every point is a lattice point), and the cell index wraps harmlessly.
struct Cell {
  int i;
  float f;
};
Cell cell(float x) {
  if (!std::isfinite(x) || std::abs(x) >= 16777216.0f) return {0, 0.0f};
  const float fl = std::floor(x);
  return {int(int64_t(fl) & 0xffff), x - fl};
}

}  // namespace

PerlinNoise::PerlinNoise(uint32_t seed) {
  std::iota(perm_.begin(), perm_.end(), 0);
  // Fisher–Yates with a 32-bit xorshift: deterministic for a seed on every platform (unlike
  // std::shuffle, whose algorithm the standard leaves open).
  uint32_t s = seed * 2654435761u + 0x9e3779b9u;
  if (s == 0) s = 1;
  for (int i = 255; i > 0; --i) {
    s ^= s << 13; s ^= s >> 17; s ^= s << 5;
    std::swap(perm_[size_t(i)], perm_[size_t(s % uint32_t(i + 1))]);
  }
}

float PerlinNoise::noise1(float x) const {
  const Cell c = cell(x);
  const float u = fade(c.f);
  return lerp(u, grad1(hash(c.i), c.f), grad1(hash(c.i + 1), c.f - 1.0f));
}

float PerlinNoise::noise2(float x, float y) const {
  const Cell cx = cell(x), cy = cell(y);
  const float u = fade(cx.f), v = fade(cy.f);
  const int a = hash(cx.i) + cy.i, b = hash(cx.i + 1) + cy.i;
  const float x0 = cx.f, y0 = cy.f, x1 = x0 - 1.0f, y1 = y0 - 1.0f;
  return lerp(v, lerp(u, grad2(hash(a), x0, y0), grad2(hash(b), x1, y0)),
              lerp(u, grad2(hash(a + 1), x0, y1), grad2(hash(b + 1), x1, y1)));
}

float PerlinNoise::noise3(float x, float y, float z) const {
  const Cell cx = cell(x), cy = cell(y), cz = cell(z);
  const float u = fade(cx.f), v = fade(cy.f), w = fade(cz.f);
  const int a = hash(cx.i) + cy.i, aa = hash(a) + cz.i, ab = hash(a + 1) + cz.i;
  const int b = hash(cx.i + 1) + cy.i, ba = hash(b) + cz.i, bb = hash(b + 1) + cz.i;
  const float x0 = cx.f, y0 = cy.f, z0 = cz.f, x1 = x0 - 1.0f, y1 = y0 - 1.0f, z1 = z0 - 1.0f;
  return lerp(w,
              lerp(v, lerp(u, grad3(hash(aa), x0, y0, z0), grad3(hash(ba), x1, y0, z0)),
                   lerp(u, grad3(hash(ab), x0, y1, z0), grad3(hash(bb), x1, y1, z0))),
              lerp(v, lerp(u, grad3(hash(aa + 1), x0, y0, z1), grad3(hash(ba + 1), x1, y0, z1)),
                   lerp(u, grad3(hash(ab + 1), x0, y1, z1), grad3(hash(bb + 1), x1, y1, z1))));
}

float PerlinNoise::noise(const Vec3& p, int dimensions) const {
  switch (dimensions) {
    case 1: return noise1(p.x);
    case 2: return noise2(p.x, p.y);
    default: return noise3(p.x, p.y, p.z);
  }
}

float FractalNoise::bound() const {
  float sum = 0.0f;
  for (const NoiseOctave& o : octaves) sum += std::abs(o.weight);
  return sum * std::sqrt(float(dimensions)) * 0.5f;
}

}  // namespace glint
