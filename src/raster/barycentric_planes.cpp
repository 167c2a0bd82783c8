#include "raster/barycentric_planes.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/lanes.h"

namespace glint {

DVec3 BarycentricPlanes::at(int x, int y, int originX, int originY) const {
  const double fx = double(x - originX), fy = double(y - originY);
  double q[3];
  for (int k = 0; k < 3; ++k) q[k] = std::max(0.0, a[k] * fx + b[k] * fy + c[k]);  // pixels owned by the snapped edge may lie a hair outside
  const double sum = q[0] + q[1] + q[2];
  if (!(sum > 0.0)) return DVec3(1.0 / 3.0);  // only on a sliver thinner than the snap: any interior point will do
  return DVec3(q[0] / sum, q[1] / sum, q[2] / sum);
}

namespace {
// barycentricPlanes' arithmetic lane-wise, written for the vectoriser: picks for the conditions
// (core/lanes.h) and every lane computed, ok[j] saying which results stand. Whole vectors of 8
// lanes: lanes n … m−1 hold what the caller put there (barycentricPlanesLanes) and are not read.
// (File-local: see shade_batch.cpp on target_clones.)
GLINT_LANE_CLONES void planesLoop(int n, double sx, double sy, double nx0, double ny0, BarycentricPlanesLanes& lanes) {
  const double* __restrict h = &lanes.hom[0][0][0];
  double* __restrict a = &lanes.a[0][0];
  double* __restrict b = &lanes.b[0][0];
  double* __restrict c = &lanes.c[0][0];
  uint32_t* __restrict ok = lanes.ok;
  constexpr int L = BarycentricPlanesLanes::kLanes;
  constexpr double kMax = std::numeric_limits<double>::max();
  const int m = (n + 7) & ~7;
  for (int j = 0; j < m; ++j) {
    double x[3], y[3], w[3];
    for (int k = 0; k < 3; ++k) {
      x[k] = h[(3 * k + 0) * L + j];
      y[k] = h[(3 * k + 1) * L + j];
      w[k] = h[(3 * k + 2) * L + j];
    }
    // r_k = C_i × C_j (i, j the corners after k), as glm::cross orders it.
    double rx[3], ry[3], rz[3];
    for (int k = 0; k < 3; ++k) {
      const int p = (k + 1) % 3, q = (k + 2) % 3;
      rx[k] = y[p] * w[q] - y[q] * w[p];
      ry[k] = w[p] * x[q] - w[q] * x[p];
      rz[k] = x[p] * y[q] - x[q] * y[p];
    }
    // det = C_0 · r_0 (glm::dot's order): zero when the points are dependent — the triangle's
    // plane contains the eye (seen edge-on) — where no pixel has a defined point; the sign
    // orients the planes. |det| ≤ DBL_MAX is std::isfinite.
    const double det = x[0] * rx[0] + y[0] * ry[0] + w[0] * rz[0], absDet = std::abs(det);
    const bool detOk = (absDet > 0.0) & (absDet <= kMax);
    double largest = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double ak = rx[k] * sx, bk = -ry[k] * sy, ck = rx[k] * nx0 + ry[k] * ny0 + rz[k];
      a[k * L + j] = ak;
      b[k * L + j] = bk;
      c[k * L + j] = ck;
      // std::max({largest, |a|, |b|, |c|}): the first of the largest, NaN never taken.
      largest = pick(largest < std::abs(ak), std::abs(ak), largest);
      largest = pick(largest < std::abs(bk), std::abs(bk), largest);
      largest = pick(largest < std::abs(ck), std::abs(ck), largest);
    }
    // Scaled by sign(det) / largest rather than 1 / det: the same ratios, and no overflow or
    // underflow when stored as float, however large or small the clip coordinates. A lane whose
    // largest is 0 or not finite divides to a value nobody reads (ok = 0).
    const bool largestOk = (largest > 0.0) & (largest <= kMax);
    const double scale = pick(det > 0.0, 1.0, -1.0) / largest;
    for (int k = 0; k < 3; ++k) {
      a[k * L + j] *= scale;
      b[k * L + j] *= scale;
      c[k * L + j] *= scale;
    }
    ok[j] = uint32_t(detOk & largestOk);
  }
}
}  // namespace

void barycentricPlanesLanes(int n, int width, int height, int originX, int originY, BarycentricPlanesLanes& lanes) {
  // Pixel (x, y)'s centre in NDC: x_ndc = 2(x + ½)/W − 1, y_ndc = 1 − 2(y + ½)/H (y down).
  const double sx = 2.0 / width, sy = 2.0 / height;
  const double nx0 = sx * (originX + 0.5) - 1.0, ny0 = 1.0 - sy * (originY + 0.5);
  planesLoop(n, sx, sy, nx0, ny0, lanes);
}

bool barycentricPlanes(const DVec3 h[3], int width, int height, int originX, int originY, BarycentricPlanes& out) {
  BarycentricPlanesLanes lanes;
  for (int j = 0; j < 8; ++j)  // a whole vector of lanes, all this triangle
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) lanes.hom[k][c][j] = h[k][c];
  barycentricPlanesLanes(1, width, height, originX, originY, lanes);
  if (!lanes.ok[0]) return false;
  for (int k = 0; k < 3; ++k) {
    out.a[k] = lanes.a[k][0];
    out.b[k] = lanes.b[k][0];
    out.c[k] = lanes.c[k][0];
  }
  return true;
}

}  // namespace glint
