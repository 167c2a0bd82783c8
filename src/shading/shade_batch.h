// Batched Blinn-Phong for the shade pass's common case: pixels of one material whose textures (if
// any) only scale its colour terms — no normal, height or shininess map, not reflective — in
// frames without light maps. Shadows are looked up lane by lane (shadow maps, screen-space masks,
// shadow rays) between the vectorised steps; image textures through sampleTextureLanes (their
// gathers per lane, their filter arithmetic vectorised), tables and noise lane by lane.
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

// What the batch needs of a triangle to interpolate its pixels (shadeTile's per-triangle setup):
// the 1/w-premultiplied barycentric planes λ_i = a_i·x + b_i·y + c_i in tile-relative pixels,
// and the attributes at its three (setup) vertices.
struct BatchTriangle {
  float a[3], b[3], c[3];
  Vec3 position[3], normal[3];
  Vec3 geometricNormal;
  bool backFacing;
  float scale;  // largest coordinate magnitude of the original triangle (shadow-ray offsets)
  // Textured materials only: UV and object position at the corners, and for the exact
  // perspective UV derivatives Σ a_i uv_i, Σ b_i uv_i, Σ a_i and Σ b_i (shadeTile's formula).
  Vec2 uv[3];
  Vec3 objectPosition[3];
  Vec2 uvA, uvB;
  float sumA, sumB;
};

struct alignas(64) ShadeBatch {
  static constexpr int kMax = 64;  // one tile row
  // Lane arrays hold kLanes ≥ kMax + 8 entries: pushRun interpolates whole vectors of 8 lanes
  // (runs are 1–5 pixels on fine meshes, which would leave the loop in its scalar remainder);
  // lanes past the run are scratch that the next run overwrites, and only `count` are shaded.
  // kMax + 16: each array a whole number of 64-byte lines, each on a line of its own (alignas):
  // where the batch fell on the stack otherwise moved a frame by 4 % (docs/PERFORMANCE.md, stop 41).
  static constexpr int kLanes = kMax + 16;
  const Material* material = nullptr;
  int count = 0;
  // Render-space position; the interpolated (not yet unit) shading normal, the unit geometric
  // normal it falls back to when it vanishes, and whether the surface is seen from behind (both
  // then flip) — normalised in the batch as shadeTile does per pixel.
  alignas(64) float px[kLanes], py[kLanes], pz[kLanes];
  alignas(64) float nx[kLanes], ny[kLanes], nz[kLanes];
  alignas(64) float gx[kLanes], gy[kLanes], gz[kLanes];
  alignas(64) uint32_t back[kLanes];  // 0 or 1 (32-bit: a bool lane beside float lanes keeps GCC from vectorising)
  alignas(64) float scale[kLanes];
  // Textured materials: UV, its screen derivatives and, where a texture reads it (objectSpace),
  // the object-space position (solid textures, object coordinates).
  bool textured = false, objectSpace = false;
  alignas(64) float u[kLanes], v[kLanes], dudx[kLanes], dvdx[kLanes], dudy[kLanes], dvdy[kLanes];
  alignas(64) float ox[kLanes], oy[kLanes], oz[kLanes];
  alignas(64) size_t pixel[kLanes];       // film index
  // Where each lane's screen-space shadow masks are: screenLit + litOffset[k], one slot every
  // TileTarget::kPixels. A pixel's index in the tile (TileTarget layout), or for a multisample
  // fragment its sample's masks (MultisampleTile::lit).
  alignas(64) uint32_t litOffset[kLanes];
  const uint8_t* screenLit = nullptr;  // the tile's masks (shadeTile's screenLit), null without
  // Multisample fragments (pushFragment): each lane's colour goes to fragmentColor[fragment[k]]
  // (the resolve sums a pixel's fragments in their order, whichever path shaded them); depth and
  // normal are written to the film only where names[k] (the pixel's named surface).
  bool fragments = false;
  Rgb* fragmentColor = nullptr;
  alignas(64) uint32_t fragment[kLanes];
  alignas(64) uint8_t names[kLanes];

  bool full() const { return count == kMax; }
  int room() const { return kMax - count; }
  // Interpolates `n` ≤ room() consecutive pixels of a row of `t` (tile-relative x from fx, row fy)
  // exactly as shadeTile does one, and appends them; pixel film indices firstPixel, firstPixel + 1, …
  // The batch's `textured` says whether the texture coordinates are interpolated too.
  void pushRun(const BatchTriangle& t, int fx, int fy, int n, size_t firstPixel);
  // Appends one point at tile-relative (fx, fy), interpolated exactly as shadeTile's per-pixel
  // path does it, for film index `pixel` and screen-space mask offset `litOffset` (pushRun's
  // run of one pixel).
  void pushPoint(const BatchTriangle& t, float fx, float fy, size_t pixel, uint32_t litOffset);
  // pushPoint for a multisample fragment at the centroid of its samples; a `fragments` batch only.
  void pushFragment(const BatchTriangle& t, float fx, float fy, size_t pixel, uint32_t litOffset, uint32_t fragment, bool names);
};

// Fills ctx.materialShading for every material of the scene: whether its pixels can go through a
// ShadeBatch in this frame. Call when ctx's passes (light maps, batchedShading) are final; the
// shade pass reads the decisions.
void decideMaterialShading(ShadeContext& ctx);

// Shades the batch, applies fog, writes colour and AOVs like writeShadedPixel, counts, and
// empties the batch.
void flushShadeBatch(const ShadeContext& ctx, ShadeBatch& batch, Film& film, ShadeCounts& counts);

}  // namespace glint
