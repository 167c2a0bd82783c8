// The film: linear RGB radiance per pixel plus the AOVs a scene asked for.
#pragma once
#include <vector>

#include "core/large_buffer.h"
#include "core/math.h"
#include "scene/scene.h"

namespace glint {

struct Film {
  int width = 0, height = 0;
  // Every pixel is written by the shade pass (background included); storage starts uninitialised.
  FrameVector<Rgb> color;
  FrameVector<float> depth;    // empty unless the depth AOV is on
  FrameVector<Vec3> normal;    // empty unless the normal AOV is on
  FrameVector<float> alpha;    // coverage; empty when film.alpha is off
  uint64_t nonFiniteRepaired = 0;  // pixels whose shading produced NaN/Inf, written as 0

  Film() = default;
  Film(const FilmSettings& s);
  size_t index(int x, int y) const { return static_cast<size_t>(y) * width + x; }
};

}  // namespace glint
