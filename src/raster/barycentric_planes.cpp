#include "raster/barycentric_planes.h"

#include <algorithm>
#include <cmath>

namespace glint {

DVec3 BarycentricPlanes::at(int x, int y, int originX, int originY) const {
  const double fx = double(x - originX), fy = double(y - originY);
  double q[3];
  for (int k = 0; k < 3; ++k) q[k] = std::max(0.0, a[k] * fx + b[k] * fy + c[k]);  // pixels owned by the snapped edge may lie a hair outside
  const double sum = q[0] + q[1] + q[2];
  if (!(sum > 0.0)) return DVec3(1.0 / 3.0);  // only on a sliver thinner than the snap: any interior point will do
  return DVec3(q[0] / sum, q[1] / sum, q[2] / sum);
}

bool barycentricPlanes(const DVec3 h[3], int width, int height, int originX, int originY, BarycentricPlanes& out) {
  DVec3 r[3];
  for (int k = 0; k < 3; ++k) r[k] = glm::cross(h[(k + 1) % 3], h[(k + 2) % 3]);
  // det = C_0 · (C_1 × C_2): zero when the points are dependent — the triangle's plane contains
  // the eye (seen edge-on) — where no pixel has a defined point; the sign orients the planes.
  const double det = glm::dot(h[0], r[0]);
  if (!(std::abs(det) > 0.0) || !std::isfinite(det)) return false;
  // Pixel (x, y)'s centre in NDC: x_ndc = 2(x + ½)/W − 1, y_ndc = 1 − 2(y + ½)/H (y down).
  const double sx = 2.0 / width, sy = 2.0 / height;
  const double nx0 = sx * (originX + 0.5) - 1.0, ny0 = 1.0 - sy * (originY + 0.5);
  double largest = 0.0;
  for (int k = 0; k < 3; ++k) {
    out.a[k] = r[k].x * sx;
    out.b[k] = -r[k].y * sy;
    out.c[k] = r[k].x * nx0 + r[k].y * ny0 + r[k].z;
    largest = std::max({largest, std::abs(out.a[k]), std::abs(out.b[k]), std::abs(out.c[k])});
  }
  // Scaled by sign(det) / largest rather than 1 / det: the same ratios, and no overflow or
  // underflow when stored as float, however large or small the clip coordinates.
  if (!(largest > 0.0) || !std::isfinite(largest)) return false;
  const double scale = (det > 0.0 ? 1.0 : -1.0) / largest;
  for (int k = 0; k < 3; ++k) {
    out.a[k] *= scale;
    out.b[k] *= scale;
    out.c[k] *= scale;
  }
  return true;
}

}  // namespace glint
