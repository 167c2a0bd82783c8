// Fog as OpenGL defines it: c' = f·c + (1 − f)·fog_color with, for z the eye-space depth
// along the view axis (|z_eye|, not the Euclidean distance):
//   linear: f = (end − z) / (end − start), clamped to [0, 1]
//   exp:    f = exp(−density·z)
//   exp2:   f = exp(−(density·z)²)
// exp() of a large negative argument underflows to exactly 0 and of −0 is exactly 1, so the
// extremes (density 1e3 or 1e−9) are exact: no denormal noise is left, because f is flushed
// to 0 below 1e−30.
#pragma once
#include <cmath>

#include "scene/scene.h"

namespace glint {

template <class T>
inline T fogFactor(const Fog& fog, T z) {
  z = std::abs(z);
  T f = T(1);
  switch (fog.mode) {
    case FogMode::None: return T(1);
    case FogMode::Linear: f = (T(fog.end) - z) / (T(fog.end) - T(fog.start)); break;  // end > start (parser)
    case FogMode::Exp: f = std::exp(-T(fog.density) * z); break;
    case FogMode::Exp2: { T a = T(fog.density) * z; f = std::exp(-a * a); break; }
  }
  f = std::clamp(f, T(0), T(1));
  return f < T(1e-30) ? T(0) : f;
}

// c' = f·c + (1 − f)·fog_color, per channel (V a colour, or one channel of it).
template <class T, class V>
inline V fogBlend(const V& color, const V& fogColor, T f) {
  return color * f + fogColor * (T(1) - f);
}

template <class T, class V>
inline V applyFog(const Fog& fog, T z, const V& color) {
  if (fog.mode == FogMode::None) return color;
  return fogBlend(color, V(fog.color), fogFactor(fog, z));
}

}  // namespace glint
