#include "shading/interpolation_planes.h"

#include <algorithm>

#include "core/lanes.h"

namespace glint {

namespace {
// The snapped setup triangle's planes (the integer edge functions over twice the area, times
// 1/w_i), carried over to the original corners: the fallback for a triangle whose unsnapped
// homogeneous vertices are degenerate. A clipped triangle's setup vertex i is Σ_k bary_i[k]·corner
// k, so corner k's plane is Σ_i bary_i[k]·plane_i.
BarycentricPlanes snappedPlanes(const TriangleBins& bins, uint32_t id, int originX, int originY) {
  const SetupTriangle& t = bins.triangle(id);
  const double area2 = double(int64_t(t.x[1]) - t.x[0]) * double(int64_t(t.y[2]) - t.y[0]) - double(int64_t(t.x[2]) - t.x[0]) * double(int64_t(t.y[1]) - t.y[0]);
  const double ox = double(sampleCoord(originX)), oy = double(sampleCoord(originY));
  BarycentricPlanes p{};
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    const double dx = double(t.x[k]) - t.x[j], dy = double(t.y[k]) - t.y[j];
    // E(sx, sy) = dx·(sy − y_j) − dy·(sx − x_j), one pixel = kSubpixelOne sample units; area2 > 0 after setup.
    const double scale = t.invW[i] / area2;
    const double a = -dy * kSubpixelOne * scale, b = dx * kSubpixelOne * scale, c = (dx * (oy - t.y[j]) - dy * (ox - t.x[j])) * scale;
    DVec3 bary(0.0);
    if (t.clip == kNotClipped) bary[t.corner[i]] = 1.0;
    else bary = DVec3(bins.clipRecord(id, t.clip).bary[i]);
    for (int corner = 0; corner < 3; ++corner) {
      p.a[corner] += bary[corner] * a;
      p.b[corner] += bary[corner] * b;
      p.c[corner] += bary[corner] * c;
    }
  }
  return p;
}

// Per lane, the triangle's corners in object space (the mesh's floats, exact in double) and the
// rows of its instance's clipFromObject that give clip x, y and w (z is not needed).
struct CornerLanes {
  static constexpr int kLanes = BarycentricPlanesLanes::kLanes;
  alignas(64) double p[3][3][kLanes];  // corner, coordinate
  alignas(64) double m[4][3][kLanes];  // column, row (0, 1, 3)
};

// Clip coordinates C = M·(p, 1), the row's sum in glm's order (m[0]·x + m[1]·y + m[2]·z + m[3]),
// for whole vectors of 8 lanes. (File-local: see shade_batch.cpp on target_clones.)
GLINT_LANE_CLONES void clipCornersLoop(int m, const CornerLanes& in, BarycentricPlanesLanes& out) {
  constexpr int L = CornerLanes::kLanes;
  const double* __restrict p = &in.p[0][0][0];
  const double* __restrict mat = &in.m[0][0][0];
  double* __restrict h = &out.hom[0][0][0];
  for (int k = 0; k < 3; ++k)
    for (int r = 0; r < 3; ++r)
      for (int j = 0; j < m; ++j)
        h[(3 * k + r) * L + j] = mat[(0 * 3 + r) * L + j] * p[(3 * k + 0) * L + j] + mat[(1 * 3 + r) * L + j] * p[(3 * k + 1) * L + j] +
                                 mat[(2 * 3 + r) * L + j] * p[(3 * k + 2) * L + j] + mat[(3 * 3 + r) * L + j];
}
}  // namespace

void interpolationPlanesLanes(const ShadeContext& ctx, const TriangleBins& bins, const uint32_t* ids, int n, int originX, int originY,
                              BarycentricPlanesLanes& lanes) {
  CornerLanes in;
  for (int j = 0; j < n; ++j) {
    const SetupTriangle& t = bins.triangle(ids[j]);
    const InstanceShading& d = ctx.instances[ctx.drawInstance[t.draw]];
    const uint32_t* tri = &d.mesh->indices[3 * size_t(t.primitive)];
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) in.p[k][c][j] = d.mesh->positions[tri[k]][c];
    for (int col = 0; col < 4; ++col) {
      in.m[col][0][j] = d.clipFromObject[col][0];
      in.m[col][1][j] = d.clipFromObject[col][1];
      in.m[col][2][j] = d.clipFromObject[col][3];
    }
  }
  // Whole vectors: lanes n … m − 1 repeat the last triangle (computed, not read), copied rather
  // than gathered again (one triangle on its own is most of the calls outside the shade pass).
  const int m = (n + 7) & ~7;
  for (int j = n; j < m; ++j)
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) in.p[k][c][j] = in.p[k][c][n - 1];
      for (int col = 0; col < 4; ++col) in.m[col][k][j] = in.m[col][k][n - 1];
    }
  clipCornersLoop(m, in, lanes);
  barycentricPlanesLanes(n, bins.grid.width, bins.grid.height, originX, originY, lanes);
  for (int j = 0; j < n; ++j) {
    if (lanes.ok[j]) continue;
    const BarycentricPlanes p = snappedPlanes(bins, ids[j], originX, originY);
    for (int k = 0; k < 3; ++k) {
      lanes.a[k][j] = p.a[k];
      lanes.b[k][j] = p.b[k];
      lanes.c[k][j] = p.c[k];
    }
  }
}

BarycentricPlanes interpolationPlanes(const ShadeContext& ctx, const TriangleBins& bins, uint32_t id, int originX, int originY) {
  BarycentricPlanesLanes lanes;
  interpolationPlanesLanes(ctx, bins, &id, 1, originX, originY, lanes);
  BarycentricPlanes planes;
  for (int k = 0; k < 3; ++k) {
    planes.a[k] = lanes.a[k][0];
    planes.b[k] = lanes.b[k][0];
    planes.c[k] = lanes.c[k][0];
  }
  return planes;
}

DVec3 originalBarycentricsDouble(const ShadeContext& ctx, const TriangleBins& bins, uint32_t id, int px, int py) {
  return interpolationPlanes(ctx, bins, id, px, py).at(px, py, px, py);
}

}  // namespace glint
