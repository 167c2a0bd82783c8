#include "raster/clipper.h"

#include <tuple>

namespace glint {

namespace {
// Signed distance of v to plane i (≥ 0 is inside).
double planeDistance(int i, const DVec4& v, const ClipPlanes& p) {
  switch (i) {
    case 0: return v.w - v.z;          // near
    case 1: return v.z;                // far
    case 2: return p.guardX * v.w + v.x;
    case 3: return p.guardX * v.w - v.x;
    case 4: return p.guardY * v.w + v.y;
    default: return p.guardY * v.w - v.y;
  }
}
void snapToPlane(int i, DVec4& v, const ClipPlanes& p) {
  switch (i) {
    case 0: v.z = v.w; break;
    case 1: v.z = 0.0; break;
    case 2: v.x = -p.guardX * v.w; break;
    case 3: v.x = p.guardX * v.w; break;
    case 4: v.y = -p.guardY * v.w; break;
    default: v.y = p.guardY * v.w; break;
  }
}
}  // namespace

ClipPolygon clipTriangle(const DVec4& a, const DVec4& b, const DVec4& c, const ClipPlanes& planes) {
  ClipPolygon poly;
  poly.v[0] = {a, DVec3(1, 0, 0), 0};
  poly.v[1] = {b, DVec3(0, 1, 0), 1};
  poly.v[2] = {c, DVec3(0, 0, 1), 2};
  poly.count = 3;
  for (int plane = 0; plane < 6 && poly.count > 0; ++plane) {
    if (plane == 1 && !planes.far) continue;
    ClipPolygon out;
    for (int i = 0; i < poly.count; ++i) {
      const ClipVertex& p = poly.v[i];
      const ClipVertex& q = poly.v[(i + 1) % poly.count];
      double dp = planeDistance(plane, p.clip, planes), dq = planeDistance(plane, q.clip, planes);
      if (dp >= 0.0 && out.count < 12) out.v[out.count++] = p;
      if ((dp >= 0.0) != (dq >= 0.0) && out.count < 12) {
        // dp and dq have opposite signs, so the denominator is non-zero and t ∈ [0, 1]. The
        // point is interpolated from the endpoint nearer the plane (accurate even when the
        // other one is at 1e30), and that choice does not depend on which way the polygon
        // walks the edge, so the neighbour sharing it gets a bit-identical vertex (no cracks).
        bool fromP = std::abs(dp) != std::abs(dq)
                         ? std::abs(dp) < std::abs(dq)
                         : std::tie(p.clip.x, p.clip.y, p.clip.z, p.clip.w) < std::tie(q.clip.x, q.clip.y, q.clip.z, q.clip.w);
        const ClipVertex& s = fromP ? p : q;
        const ClipVertex& e = fromP ? q : p;
        double ds = fromP ? dp : dq, de = fromP ? dq : dp;
        double t = ds / (ds - de);
        ClipVertex nv{s.clip + t * (e.clip - s.clip), s.bary + t * (e.bary - s.bary), -1};
        // Put the new vertex exactly on the plane. With far-away endpoints (1e30) the
        // interpolation cancels catastrophically (an absolute error of ~1e14) and would land
        // the point anywhere, even inside the other planes' half-spaces.
        snapToPlane(plane, nv.clip, planes);
        out.v[out.count++] = nv;
      }
    }
    poly = out;
  }
  if (poly.count < 3) poly.count = 0;
  return poly;
}

}  // namespace glint
