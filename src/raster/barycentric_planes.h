// Interpolation set-up from the unsnapped vertices (as llvmpipe's setup computes its attribute
// planes from the float vertex positions): coverage and depth testing use the vertices snapped
// to 1/256 pixel (exact, watertight), but what a pixel's surface point *is* comes from the
// original triangle's clip-space vertices in double. Snapped barycentrics moved every position
// by up to 1/512 pixel, about 100× the float rounding of the attributes themselves.
//
// Homogeneous barycentrics (Olano & Greer): with C_k = (X_k, Y_k, W_k) the clip coordinates of
// corner k, the surface point Σ λ_k P_k projects to Σ λ_k C_k = w·(x_ndc, y_ndc, 1), so
//   λ_k ∝ (C_i × C_j) · (x_ndc, y_ndc, 1)       (i, j the corners after k, cyclically)
// — an affine function of the pixel position per corner, exactly perspective-correct, and valid
// for triangles crossing the near plane (no clip records needed: the visible part of the
// original triangle is interpolated directly).
#pragma once
#include <cstdint>

#include "core/math.h"

namespace glint {

// q_k(x, y) = a_k·(x − originX) + b_k·(y − originY) + c_k for pixel (x, y) (its centre), with
// the original triangle's perspective-correct barycentrics λ_k = q_k / Σ q. The common scale is
// arbitrary (only the ratios matter); the sign makes every q_k > 0 inside the visible triangle.
struct BarycentricPlanes {
  double a[3], b[3], c[3];
  DVec3 at(int x, int y, int originX, int originY) const;  // λ, clamped to ≥ 0 and renormalised
};

// The planes of the triangle whose corners have clip coordinates (x, y, w) = `hom` on a viewport
// of width × height pixels, relative to pixel (originX, originY). False when the three
// homogeneous points are linearly dependent (the triangle's plane passes through the eye, or
// non-finite input): the caller falls back to the snapped triangle's planes.
bool barycentricPlanes(const DVec3 hom[3], int width, int height, int originX, int originY, BarycentricPlanes& out);

// The same for up to kLanes triangles at once (the shade pass sets up a tile's triangles so), lane
// j of each array being triangle j: the same operations in the same order, so the same bits
// (barycentricPlanes is this with one lane). hom[k][c] is corner k's clip coordinate c (x, y, w).
struct BarycentricPlanesLanes {
  static constexpr int kLanes = 16;
  alignas(64) double hom[3][3][kLanes];
  alignas(64) double a[3][kLanes], b[3][kLanes], c[3][kLanes];
  alignas(64) uint32_t ok[kLanes];  // 1 where barycentricPlanes would return true, else 0 (and a, b, c unset)
};
// 1 ≤ n ≤ kLanes. The lanes are computed in whole vectors of 8: hom's lanes n … ((n + 7) & ~7) − 1
// must hold a triangle too (callers repeat the last one); their results are not read.
void barycentricPlanesLanes(int n, int width, int height, int originX, int originY, BarycentricPlanesLanes& lanes);

}  // namespace glint
