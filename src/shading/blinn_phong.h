// Per-pixel Blinn-Phong as the lecture writes it, summed over lights (docs/SHADING.md):
//
//   c = M_E + Σ_ambient I_A·M_A
//         + Σ_lights (I_D·M_D·(n·l)₊ + I_S·M_S·(n·h)₊^shininess) · att(d) · spot
//   att(d) = 1 / (k_c + k_l·d + k_q·d²),   spot = (−l·s)₊^exponent inside the cutoff, else 0
//
// Templated on the scalar so that the same arithmetic runs in float (renders) and double (the
// precision reference of tests/extreme). Singularities and how they are handled:
//   d → 0 (a point light on the surface): l is undefined; l := n (light head-on), and the
//     attenuation denominator is bounded below by kMinAttenuationDenominator.
//   h = 0 (l = −v, light exactly opposite the viewer): no half vector; the specular term is 0,
//     its limit from the side the viewer sees.
//   x^0 with x = 0: pow(0, 0) = 1, so shininess 0 gives a constant term (continuous), and any
//     positive exponent of 0 gives 0. Huge exponents underflow to 0 without overflow since
//     the base is clamped to [0, 1].
#pragma once
#include <glm/glm.hpp>

#include "scene/scene.h"

namespace glint {

template <class T>
using TVec3 = glm::vec<3, T, glm::defaultp>;

// Attenuation denominators below this are treated as this: keeps 1/denominator finite in
// float (1/1e-30 = 1e30 < FLT_MAX) for any light intensity up to ~1e8.
constexpr double kMinAttenuationDenominator = 1e-30;

template <class T>
struct SurfacePoint {
  TVec3<T> position;
  TVec3<T> normal;    // unit, facing the viewer side for two-sided surfaces
  TVec3<T> toViewer;  // unit
};

template <class T>
inline T clampedPow(T base, T exponent) {
  // base ∈ [0, 1]; std::pow(0, 0) = 1 by IEEE/C. Exponent ≥ 0 by schema.
  return std::pow(std::clamp(base, T(0), T(1)), exponent);
}

// Distance attenuation; d ≥ 0.
template <class T>
inline T attenuation(const Attenuation& a, T d) {
  T denom = T(a.constant) + T(a.linear) * d + T(a.quadratic) * d * d;
  return T(1) / std::max(denom, T(kMinAttenuationDenominator));
}

// Spot factor for the unit direction l from the surface to the light.
template <class T>
inline T spotFactor(const Light& light, const TVec3<T>& l) {
  if (light.type != LightType::Spot) return T(1);
  T cosAngle = -glm::dot(l, TVec3<T>(light.direction));
  T cosCutoff = std::cos(glm::radians(T(light.cutoffDegrees)));
  if (cosAngle < cosCutoff) return T(0);
  return clampedPow(cosAngle, T(light.spotExponent));
}

// Direction to the light (unit) and the attenuation·spot weight; weight 0 means unlit.
template <class T>
inline T lightDirection(const Light& light, const SurfacePoint<T>& s, TVec3<T>& l) {
  if (light.type == LightType::Directional) {
    l = -TVec3<T>(light.direction);
    return T(1);
  }
  TVec3<T> toLight = TVec3<T>(light.position) - s.position;
  T d = glm::length(toLight);
  // Singular at d = 0 (see top of file). The threshold is relative to the position's
  // magnitude, so it scales with the scene.
  T tiny = std::numeric_limits<T>::epsilon() * std::max(T(1), glm::length(s.position));
  l = d > tiny ? toLight / d : s.normal;
  return attenuation(light.attenuation, d) * spotFactor(light, l);
}

template <class T>
inline TVec3<T> shadeBlinnPhong(const Material& m, const std::vector<Light>& lights, const SurfacePoint<T>& s) {
  TVec3<T> c = TVec3<T>(m.emission);
  for (const Light& light : lights) {
    if (light.type == LightType::Ambient) {
      c += TVec3<T>(light.diffuse) * TVec3<T>(m.ambient);
      continue;
    }
    TVec3<T> l;
    T weight = lightDirection(light, s, l);
    if (!(weight > T(0))) continue;
    T nl = std::max(T(0), glm::dot(s.normal, l));
    TVec3<T> hv = l + s.toViewer;
    T hlen = glm::length(hv);
    T spec = T(0);
    if (hlen > std::numeric_limits<T>::epsilon()) spec = clampedPow(glm::dot(s.normal, hv / hlen), T(m.shininess));
    c += (TVec3<T>(light.diffuse) * TVec3<T>(m.diffuse) * nl + TVec3<T>(light.specular) * TVec3<T>(m.specular) * spec) * weight;
  }
  return c;
}

}  // namespace glint
