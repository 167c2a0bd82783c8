#include "shading/area_light.h"

#include <bit>
#include <cmath>

#include "core/hash.h"

namespace glint {

namespace {

// Unit vector perpendicular to unit n: n × Y, or n × Z when n is (nearly) parallel to Y.
Vec3 widthAxis(const Vec3& n) {
  const Vec3 a = std::abs(n.y) < 0.999f ? glm::cross(n, Vec3(0, 1, 0)) : glm::cross(n, Vec3(0, 0, 1));
  return glm::normalize(a);
}


}  // namespace

AreaFrame areaFrame(const AreaLight& a, const Vec3& centre, const Vec3& toLight) {
  AreaFrame f;
  f.centre = centre;
  const Vec3 n = a.shape == AreaLight::Shape::Sphere ? -toLight : a.normal;
  const Vec3 u = widthAxis(n), v = glm::cross(n, u);
  if (a.shape == AreaLight::Shape::Rect) {
    f.round = false;
    f.axisU = u * (0.5f * a.width);
    f.axisV = v * (0.5f * a.height);
  } else {
    f.axisU = u * a.radius;
    f.axisV = v * a.radius;
  }
  return f;
}

Vec3 areaPoint(const AreaFrame& f, float u, float v) {
  float a = 2.0f * u - 1.0f, b = 2.0f * v - 1.0f;
  if (f.round && (a != 0.0f || b != 0.0f)) {
    // Concentric map of the square onto the disk: r = max(|a|, |b|), the angle along the square's
    // edge. Singular only at the centre (a = b = 0), which maps to itself (the guard above).
    constexpr float kQuarterPi = 0.78539816f;
    float r, phi;
    if (std::abs(a) > std::abs(b)) {
      r = a;
      phi = kQuarterPi * (b / a);
    } else {
      r = b;
      phi = 2.0f * kQuarterPi - kQuarterPi * (a / b);
    }
    a = r * std::cos(phi);
    b = r * std::sin(phi);
  }
  return f.centre + a * f.axisU + b * f.axisV;
}

StratumJitter::StratumJitter(const Vec3& p, uint32_t light, uint32_t seed)
    : state(pcgHash(std::bit_cast<uint32_t>(p.x) ^ pcgHash(std::bit_cast<uint32_t>(p.y) ^ pcgHash(std::bit_cast<uint32_t>(p.z) ^ pcgHash(light ^ pcgHash(seed)))))) {}

float StratumJitter::next() {
  state = pcgHash(state);
  return float(state >> 8) * (1.0f / 16777216.0f);  // 24 bits: exactly representable, < 1
}

}  // namespace glint
