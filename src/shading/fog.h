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

#include "core/lanes.h"
#include "core/libm_lanes.h"
#include "scene/scene.h"

namespace glint {

// The factor clamped to [0, 1] (a NaN passes through, as std::clamp lets it) and flushed to 0 below
// 1e−30; as picks, for fogFactorLanes' vector loop too.
template <class T>
inline T fogClampAndFlush(T f) {
  f = pick(f < T(0), T(0), f);
  f = pick(T(1) < f, T(1), f);
  return pick(f < T(1e-30), T(0), f);
}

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
  return fogClampAndFlush(f);
}

// fogFactor of n float depths (f[k] of z[k]), the same bits: the exponential's argument in one loop,
// exp for all lanes at once (expLanes: libm's bits), then fogFactor's clamp and flush.
inline void fogFactorLanes(const Fog& fog, int n, const float* z, float* f) {
  if (fog.mode != FogMode::Exp && fog.mode != FogMode::Exp2) {
    for (int k = 0; k < n; ++k) f[k] = fogFactor(fog, z[k]);
    return;
  }
  const float density = fog.density;
  if (fog.mode == FogMode::Exp) {
    for (int k = 0; k < n; ++k) f[k] = -density * std::abs(z[k]);
  } else {
    for (int k = 0; k < n; ++k) {
      const float a = density * std::abs(z[k]);
      f[k] = -a * a;
    }
  }
// f[k] is written above for every k < n, which GCC's flow analysis cannot follow into the call.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
  expLanes(n, f, f);
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
  for (int k = 0; k < n; ++k) f[k] = fogClampAndFlush(f[k]);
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
