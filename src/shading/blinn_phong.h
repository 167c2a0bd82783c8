// Per-pixel Blinn-Phong as the lecture writes it, summed over lights (docs/SHADING.md):
//
//   c = M_E + Σ_ambient I_A·M_A
//         + Σ_lights (I_D·M_D·(n·l)₊ + I_S·M_S·(n·h)₊^shininess) · att(d) · spot
//   att(d) = 1 / (k_c + k_l·d + k_q·d²),   spot = (−l·s)₊^exponent inside the cutoff, else 0
//   (glTF lights: spot also × t² from the inner cone out, att × clamp(1 − (d/range)⁴, 0, 1))
//
// Templated on the scalar so that the same arithmetic runs in float (renders) and double (the
// precision reference of tests/extreme). shading/shade_batch.cpp evaluates the same sum in lane
// form for SIMD, operation for operation: change one, change the other (ShadeBatch.* tests the
// two give the same bits). Singularities and how they are handled:
//   d → 0 (a point light on the surface): l is undefined; l := n (light head-on), and the
//     attenuation denominator is bounded below by kMinAttenuationDenominator.
//   h = 0 (l = −v, light exactly opposite the viewer): no half vector; the specular term is 0,
//     its limit from the side the viewer sees.
//   x^0 with x = 0: pow(0, 0) = 1, so shininess 0 gives a constant term (continuous), and any
//     positive exponent of 0 gives 0. Huge exponents underflow to 0 without overflow since
//     the base is clamped to [0, 1].
#pragma once
#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "scene/scene.h"

namespace glint {

template <class T>
using TVec3 = glm::vec<3, T, glm::defaultp>;

// Attenuation denominators below this are treated as this: keeps 1/denominator finite in
// float (1/1e-30 = 1e30 < FLT_MAX) for any light intensity up to ~1e8.
constexpr double kMinAttenuationDenominator = 1e-30;

// A light with the constants the shading loop needs, computed once per frame.
struct ShadingLight {
  Light light;
  DVec3 position{0.0};      // point, spot: in render space
  double cosCutoff = -1.0;  // spot: cos(cutoff); −1 otherwise
  // spot with a smooth falloff: 1 / max(0.001, cos inner − cos cutoff), KHR_lights_punctual's
  // lightAngleScale (the guard keeps it finite when the cones coincide); 0: a hard cutoff.
  double falloffScale = 0.0;
  bool hasSpecular = true;  // I_S ≠ 0
  // A smooth spot falloff or a range window: shade_batch.cpp does not evaluate these, so frames
  // with such a light shade per pixel (decideMaterialShading).
  bool smooth() const { return falloffScale > 0.0 || light.range > 0.0f; }
};

inline std::vector<ShadingLight> prepareLights(const std::vector<Light>& lights, const DMat4& renderFromWorld = DMat4(1.0)) {
  std::vector<ShadingLight> out;
  out.reserve(lights.size());
  for (const Light& l : lights) {
    ShadingLight s;
    s.light = l;
    s.position = DVec3(renderFromWorld * DVec4(l.position, 1.0));
    if (l.type == LightType::Spot) s.cosCutoff = std::cos(glm::radians(static_cast<double>(l.cutoffDegrees)));
    if (l.type == LightType::Spot && l.innerCutoffDegrees >= 0.0f)
      s.falloffScale = 1.0 / std::max(0.001, std::cos(glm::radians(static_cast<double>(l.innerCutoffDegrees))) - s.cosCutoff);
    s.hasSpecular = l.specular != Rgb(0.0f);
    out.push_back(s);
  }
  return out;
}

template <class T>
struct SurfacePoint {
  TVec3<T> position;
  TVec3<T> normal;    // unit, facing the viewer side for two-sided surfaces
  TVec3<T> toViewer;  // unit
};

template <class T>
inline T clampedPow(T base, T exponent) {
  // base ∈ [0, 1]; pow(0, 0) = 1 as in IEEE/C. Exponent ≥ 0 by schema. Integer exponents up to
  // 2^20 (the usual shininess and spot exponents) use binary exponentiation, several times
  // faster than libm's pow and within a few ulps of it; products of numbers in [0, 1] can only
  // underflow, never overflow.
  base = std::clamp(base, T(0), T(1));
  if (exponent <= T(1 << 20) && exponent == std::floor(exponent)) {
    uint32_t e = static_cast<uint32_t>(exponent);
    T result = T(1);
    while (e) {
      if (e & 1u) result *= base;
      base *= base;
      e >>= 1;
    }
    return result;
  }
  return std::pow(base, exponent);
}

// Distance attenuation; d ≥ 0.
template <class T>
inline T attenuation(const Attenuation& a, T d) {
  T denom = T(a.constant) + T(a.linear) * d + T(a.quadratic) * d * d;
  return T(1) / std::max(denom, T(kMinAttenuationDenominator));
}

// Spot factor for the unit direction l from the surface to the light.
template <class T>
inline T spotFactor(const ShadingLight& sl, const TVec3<T>& l) {
  const Light& light = sl.light;
  if (light.type != LightType::Spot) return T(1);
  T cosAngle = -glm::dot(l, TVec3<T>(light.direction));
  if (cosAngle < T(sl.cosCutoff)) return T(0);
  T f = light.spotExponent == 0.0f ? T(1) : clampedPow(cosAngle, T(light.spotExponent));
  if (sl.falloffScale > 0.0) {  // KHR_lights_punctual: saturate((cos θ − cos outer)·scale)²
    const T t = std::clamp((cosAngle - T(sl.cosCutoff)) * T(sl.falloffScale), T(0), T(1));
    f *= t * t;
  }
  return f;
}

// KHR_lights_punctual's range window: clamp(1 − (d/range)⁴, 0, 1); 1 without a range.
template <class T>
inline T rangeWindow(const Light& light, T d) {
  if (!(light.range > 0.0f)) return T(1);
  const T x = d / T(light.range), x2 = x * x;
  return std::clamp(T(1) - x2 * x2, T(0), T(1));
}

// Direction to the light (unit) and the attenuation·spot weight; weight 0 means unlit.
template <class T>
inline T lightDirection(const ShadingLight& sl, const SurfacePoint<T>& s, TVec3<T>& l, T& d) {
  const Light& light = sl.light;
  if (light.type == LightType::Directional) {
    l = -TVec3<T>(light.direction);
    d = std::numeric_limits<T>::infinity();
    return T(1);
  }
  TVec3<T> toLight = TVec3<T>(sl.position) - s.position;
  d = glm::length(toLight);
  // Singular at d = 0 (see top of file). The threshold is relative to the position's
  // magnitude, so it scales with the scene.
  T tiny = std::numeric_limits<T>::epsilon() * std::max(T(1), glm::length(s.position));
  l = d > tiny ? toLight / d : s.normal;
  const T w = attenuation(light.attenuation, d) * spotFactor(sl, l);
  return light.range > 0.0f ? w * rangeWindow(light, d) : w;
}

// Blinn's specular term (n·h)^shininess with h the unit half vector of l and the view direction;
// 0 when l and the view direction are opposite (h undefined).
template <class T>
inline T blinnSpecular(const SurfacePoint<T>& s, const TVec3<T>& l, T shininess) {
  const TVec3<T> hv = l + s.toViewer;
  const T hlen = glm::length(hv);
  return hlen > std::numeric_limits<T>::epsilon() ? clampedPow(glm::dot(s.normal, hv / hlen), shininess) : T(0);
}

// Visibility of light i from the surface: 1 lit, 0 shadowed. `visibility(i, l, distance)` is
// called only for lights that contribute (weight > 0); the default sees every light.
struct AllLightsVisible {
  template <class T>
  T operator()(size_t, const TVec3<T>&, T) const { return T(1); }
};

// M is a Material or any struct with its terms (ambient, diffuse, specular, shininess, emission),
// such as a textured material evaluated at the point.
template <class T, class M, class Visibility = AllLightsVisible>
inline TVec3<T> shadeBlinnPhong(const M& m, const std::vector<ShadingLight>& lights, const SurfacePoint<T>& s,
                                const Visibility& visibility = {}) {
  TVec3<T> c = TVec3<T>(m.emission);
  const bool materialSpecular = m.specular != Rgb(0.0f);
  for (size_t li = 0; li < lights.size(); ++li) {
    const ShadingLight& sl = lights[li];
    const Light& light = sl.light;
    if (light.type == LightType::Ambient) {
      c += TVec3<T>(light.diffuse) * TVec3<T>(m.ambient);
      continue;
    }
    TVec3<T> l;
    T distance;
    T weight = lightDirection(sl, s, l, distance);
    if constexpr (requires(TVec3<T>& e, T& v) { visibility.baked(li, e, v); }) {
      // A light map holds this light's diffuse term (I_D · weight · max(n·l, 0) · visibility,
      // per texel) and its visibility; the specular term stays per pixel.
      TVec3<T> irradiance;
      T bakedVisibility;
      if (visibility.baked(li, irradiance, bakedVisibility)) {
        c += irradiance * TVec3<T>(m.diffuse);
        if (materialSpecular && sl.hasSpecular && weight > T(0) && bakedVisibility > T(0)) {
          c += TVec3<T>(light.specular) * TVec3<T>(m.specular) * blinnSpecular(s, l, T(m.shininess)) * weight * bakedVisibility;
        }
        continue;
      }
    }
    if (!(weight > T(0))) continue;
    weight *= visibility(li, l, distance);
    if (!(weight > T(0))) continue;
    T nl = std::max(T(0), glm::dot(s.normal, l));
    T spec = T(0);
    if (materialSpecular && sl.hasSpecular) {  // the pow is the costliest term: skip it when it is multiplied by 0
      spec = blinnSpecular(s, l, T(m.shininess));
    }
    c += (TVec3<T>(light.diffuse) * TVec3<T>(m.diffuse) * nl + TVec3<T>(light.specular) * TVec3<T>(m.specular) * spec) * weight;
  }
  return c;
}

// Convenience for tests and one-off evaluations: prepares the lights first.
template <class T>
inline TVec3<T> shadeBlinnPhong(const Material& m, const std::vector<Light>& lights, const SurfacePoint<T>& s) {
  return shadeBlinnPhong(m, prepareLights(lights), s);
}

}  // namespace glint
