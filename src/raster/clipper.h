// Homogeneous clipping (Sutherland–Hodgman in clip space, double precision so that vertices
// as far as 1e30 stay finite). Clipped vertices carry barycentric coordinates with respect to
// the original triangle, so attributes are always interpolated from the original vertices.
#pragma once
#include <array>

#include "core/math.h"

namespace glint {

struct ClipVertex {
  DVec4 clip;   // x, y, z, w
  DVec3 bary;   // weights of the original triangle's corners
  int corner;   // 0, 1, 2 for an original vertex, −1 for one made by clipping
};

// A convex polygon: a triangle clipped by at most 6 planes has at most 9 vertices.
struct ClipPolygon {
  std::array<ClipVertex, 12> v;
  int count = 0;
};

// Clip planes, each as a·(x,y,z,w) ≥ 0. Reversed-Z clip space: near is z ≤ w, far is z ≥ 0;
// x and y are clipped against a guard band |x| ≤ gx·w, |y| ≤ gy·w, far outside the viewport,
// so that only triangles that would overflow fixed point are clipped there.
struct ClipPlanes {
  double guardX = 1.0, guardY = 1.0;
  bool far = true;  // false for passes without far clipping: only near and the guard band clip
};

// Out-code bits of a vertex against the view frustum proper (not the guard band): left, right,
// bottom, top, near (16: nearer than the near plane), far (32: beyond it). Branch-free, so that
// the vertex stage's lane loop over these vectorises.
inline uint32_t frustumOutcode(float x, float y, float z, float w) {
  return uint32_t(x < -w) | uint32_t(x > w) << 1 | uint32_t(y < -w) << 2 | uint32_t(y > w) << 3 | uint32_t(z > w) << 4 | uint32_t(z < 0.0f) << 5;
}
inline uint32_t frustumOutcode(const Vec4& c) { return frustumOutcode(c.x, c.y, c.z, c.w); }
// Out-code bits against near, far (when clipped) and the guard band ±g·w, plus 64 for a vertex
// behind the eye (or NaN): a triangle with none needs no clipping.
inline uint32_t clipOutcode(float x, float y, float z, float w, float gx, float gy, bool far) {
  return uint32_t(x < -gx * w) | uint32_t(x > gx * w) << 1 | uint32_t(y < -gy * w) << 2 | uint32_t(y > gy * w) << 3 | uint32_t(z > w) << 4 |
         (uint32_t(far) & uint32_t(z < 0.0f)) << 5 | uint32_t(!(w > 0.0f)) << 6;
}
inline uint32_t clipOutcode(const Vec4& c, const ClipPlanes& p) {
  return clipOutcode(c.x, c.y, c.z, c.w, static_cast<float>(p.guardX), static_cast<float>(p.guardY), p.far);
}

// Clips triangle (a, b, c) against near, far and the guard band.
ClipPolygon clipTriangle(const DVec4& a, const DVec4& b, const DVec4& c, const ClipPlanes& planes);

}  // namespace glint
