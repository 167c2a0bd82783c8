// Batched Blinn-Phong for the shade pass's common case: pixels of one untextured, non-reflective
// material, lit by lights that need no visibility lookup (no shadow technique in the frame).
// The per-pixel kernel of `shadeSurface` is then the same arithmetic for every pixel of a run,
// so it is laid out as structure-of-arrays loops over up to 64 pixels that the compiler turns
// into SIMD code (an AVX2 clone picked at run time, SSE2 otherwise; docs/PERFORMANCE.md).
//
// The result is bit-identical to `shadeSurface` + `writeShadedPixel` for the same points: every
// lane performs the same IEEE operations in the same order (no reassociation, and no FMA — the
// AVX2 clone does not enable it, so nothing is contracted), and fog's exp stays per pixel.
// tests/unit/test_shade_batch.cpp renders scenes both ways and compares the bits.
#pragma once
#include <cstddef>
#include <cstdint>

#include "film/film.h"
#include "shading/surface_shader.h"

namespace glint {

struct ShadeCounts;

struct ShadeBatch {
  static constexpr int kMax = 64;  // one tile row
  const Material* material = nullptr;
  int count = 0;
  // Render-space position and unit shading normal (already facing the viewer's side).
  float px[kMax], py[kMax], pz[kMax];
  float nx[kMax], ny[kMax], nz[kMax];
  size_t pixel[kMax];  // film index

  bool full() const { return count == kMax; }
  void push(const Vec3& p, const Vec3& n, size_t filmIndex) {
    px[count] = p.x; py[count] = p.y; pz[count] = p.z;
    nx[count] = n.x; ny[count] = n.y; nz[count] = n.z;
    pixel[count] = filmIndex;
    ++count;
  }
};

// True when `m`'s pixels can go through a ShadeBatch in this frame.
bool batchShadable(const ShadeContext& ctx, const Material& m);

// Shades the batch, applies fog, writes colour and AOVs like writeShadedPixel, counts, and
// empties the batch.
void flushShadeBatch(const ShadeContext& ctx, ShadeBatch& batch, Film& film, ShadeCounts& counts);

}  // namespace glint
