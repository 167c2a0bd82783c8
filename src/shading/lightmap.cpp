#include "shading/lightmap.h"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>

namespace glint {

namespace {
constexpr int kGutter = 1;  // texels around each chart: what a bilinear tap at the border reads

struct ChartShape {
  Vec2 corner[3];  // in scene units, longest edge from corner[a] along +u
  float width = 0.0f, height = 0.0f;
};

ChartShape chartShape(const Vec3 p[3]) {
  ChartShape s;
  int base = 0;
  float longest = -1.0f;
  for (int k = 0; k < 3; ++k) {
    float len = glm::length(p[(k + 1) % 3] - p[k]);
    if (len > longest) { longest = len; base = k; }
  }
  const Vec3 a = p[base], b = p[(base + 1) % 3], c = p[(base + 2) % 3];
  const float len = glm::length(b - a);
  if (!(len > 0.0f) || !std::isfinite(len)) return s;  // degenerate: an empty chart
  const Vec3 u = (b - a) / len;
  const float cx = glm::dot(c - a, u);
  const float cy = glm::length(glm::cross(c - a, u));
  s.corner[base] = Vec2(0.0f);
  s.corner[(base + 1) % 3] = Vec2(len, 0.0f);
  s.corner[(base + 2) % 3] = Vec2(std::clamp(cx, 0.0f, len), std::isfinite(cy) ? cy : 0.0f);  // the apex lies over the longest edge
  s.width = len;
  s.height = s.corner[(base + 2) % 3].y;
  return s;
}
}  // namespace

Lightmap makeLightmapAtlas(const Mesh& mesh, const Mat4& renderFromObject, float density, int maxSize, const std::string& objectName) {
  Lightmap lm;
  const size_t n = mesh.triangleCount();
  std::vector<ChartShape> shapes(n);
  for (size_t t = 0; t < n; ++t) {
    Vec3 p[3];
    for (int k = 0; k < 3; ++k) p[k] = Vec3(renderFromObject * Vec4(mesh.positions[mesh.indices[3 * t + k]], 1.0f));
    shapes[t] = chartShape(p);
  }
  // Cell size at a density, gutter included; at least one texel inside.
  auto cellW = [&](const ChartShape& s, float d) { return int(std::ceil(std::min(s.width * d, 65536.0f))) + 1 + 2 * kGutter; };
  auto cellH = [&](const ChartShape& s, float d) { return int(std::ceil(std::min(s.height * d, 65536.0f))) + 1 + 2 * kGutter; };
  const double budget = double(maxSize) * double(maxSize);
  auto texelsAt = [&](float d) {
    double total = 0.0;
    for (const ChartShape& s : shapes) total += double(cellW(s, d)) * double(cellH(s, d));
    return total;
  };
  if (texelsAt(0.0f) > budget)
    throw InputError(fmt::format("the light map of {} needs at least {:.0f} texels for its {} triangles, more than max_size² = {}²: raise max_size or bake fewer objects",
                                 objectName, texelsAt(0.0f), n, maxSize));
  // The largest density ≤ the requested one whose atlas fits (texelsAt grows with d; bisection,
  // so that even an absurd density such as 1e30 settles in a few dozen steps).
  float d = density;
  if (!(texelsAt(d) <= budget)) {
    float lo = 0.0f, hi = std::min(density, 1e20f);
    for (int iter = 0; iter < 80; ++iter) {
      const float mid = 0.5f * (lo + hi);
      (texelsAt(mid) <= budget ? lo : hi) = mid;
    }
    d = lo;
  }
  lm.density = d;

  // Shelf packing, tallest cells first (ties by index: deterministic).
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return cellH(shapes[a], d) > cellH(shapes[b], d); });
  int widest = 1;
  for (const ChartShape& s : shapes) widest = std::max(widest, cellW(s, d));
  const int width = std::max(widest, int(std::ceil(std::sqrt(texelsAt(d) * 1.1))));
  lm.charts.resize(n);
  int x = 0, y = 0, shelf = 0;
  for (uint32_t t : order) {
    const int w = cellW(shapes[t], d), h = cellH(shapes[t], d);
    if (x + w > width) { x = 0; y += shelf; shelf = 0; }
    LightmapChart& c = lm.charts[t];
    c.x0 = x; c.y0 = y; c.x1 = x + w; c.y1 = y + h;
    for (int k = 0; k < 3; ++k) c.corner[k] = Vec2(float(x + kGutter) + 0.5f, float(y + kGutter) + 0.5f) + shapes[t].corner[k] * d;
    x += w;
    shelf = std::max(shelf, h);
  }
  lm.width = width;
  lm.height = std::max(1, y + shelf);
  lm.texels.assign(size_t(lm.width) * lm.height, Vec4(0.0f));
  return lm;
}

Lightmap makeLightmapFromTexcoord1(const Mesh& mesh, const Mat4& renderFromObject, float density, int maxSize) {
  Lightmap lm;
  lm.fromTexcoord1 = true;
  const size_t n = mesh.triangleCount();
  double worldArea = 0.0, uvArea = 0.0;
  for (size_t t = 0; t < n; ++t) {
    const uint32_t* v = &mesh.indices[3 * t];
    const Vec3 a(renderFromObject * Vec4(mesh.positions[v[0]], 1.0f)), b(renderFromObject * Vec4(mesh.positions[v[1]], 1.0f)),
        c(renderFromObject * Vec4(mesh.positions[v[2]], 1.0f));
    worldArea += 0.5 * glm::length(glm::cross(DVec3(b - a), DVec3(c - a)));
    const Vec2 e1 = mesh.lightmapUvs[v[1]] - mesh.lightmapUvs[v[0]], e2 = mesh.lightmapUvs[v[2]] - mesh.lightmapUvs[v[0]];
    uvArea += 0.5 * std::abs(double(e1.x) * e2.y - double(e2.x) * e1.y);
  }
  // S² · uvArea texels cover worldArea · density² texels' worth of surface. An unwrap with no
  // area maps nothing: one texel.
  const double side = uvArea > 0.0 && std::isfinite(worldArea) ? double(density) * std::sqrt(worldArea / uvArea) : 1.0;
  const int size = static_cast<int>(std::clamp(std::ceil(side), 1.0, double(maxSize)));
  lm.width = lm.height = size;
  lm.density = float(double(size) / std::max(side, 1e-30) * density);
  lm.texels.assign(size_t(size) * size, Vec4(0.0f));
  lm.owner.assign(size_t(size) * size, -1);
  lm.charts.resize(n);
  for (size_t t = 0; t < n; ++t) {
    LightmapChart& c = lm.charts[t];
    c.x0 = c.y0 = 0;
    c.x1 = c.y1 = size;
    for (int k = 0; k < 3; ++k) {
      const Vec2 uv = mesh.lightmapUvs[mesh.indices[3 * t + k]];
      if (uv.x < -1e-4f || uv.y < -1e-4f || uv.x > 1.0001f || uv.y > 1.0001f) lm.outsideUnitSquare = true;
      c.corner[k] = uv * float(size);
    }
    // Owner of each texel whose centre lies inside (edges inclusive), first triangle wins.
    const float minX = std::min({c.corner[0].x, c.corner[1].x, c.corner[2].x}), maxX = std::max({c.corner[0].x, c.corner[1].x, c.corner[2].x});
    const float minY = std::min({c.corner[0].y, c.corner[1].y, c.corner[2].y}), maxY = std::max({c.corner[0].y, c.corner[1].y, c.corner[2].y});
    const int x0 = std::max(0, int(std::floor(minX))), x1 = std::min(size - 1, int(std::ceil(maxX)));
    const int y0 = std::max(0, int(std::floor(minY))), y1 = std::min(size - 1, int(std::ceil(maxY)));
    const Vec2 e1 = c.corner[1] - c.corner[0], e2 = c.corner[2] - c.corner[0];
    const float det = e1.x * e2.y - e2.x * e1.y;
    if (!(std::abs(det) > 0.0f) || !std::isfinite(det)) continue;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const Vec2 r = Vec2(float(x) + 0.5f, float(y) + 0.5f) - c.corner[0];
        const float b1 = (r.x * e2.y - e2.x * r.y) / det, b2 = (e1.x * r.y - r.x * e1.y) / det;
        if (b1 < -1e-6f || b2 < -1e-6f || b1 + b2 > 1.0f + 1e-6f) continue;
        int32_t& o = lm.owner[size_t(y) * size + x];
        if (o < 0) { o = int32_t(t); ++lm.claimedTexels; }
        else if (b1 > 1e-3f && b2 > 1e-3f && b1 + b2 < 1.0f - 1e-3f) ++lm.overlappingTexels;  // strictly inside: not a shared edge
      }
  }
  return lm;
}

void dilateLightmap(Lightmap& lm, int passes) {
  if (lm.owner.empty()) return;
  std::vector<char> valid(lm.owner.size());
  for (size_t i = 0; i < valid.size(); ++i) valid[i] = lm.owner[i] >= 0;
  for (int pass = 0; pass < passes; ++pass) {
    std::vector<char> next = valid;
    std::vector<Vec4> out = lm.texels;
    for (int y = 0; y < lm.height; ++y)
      for (int x = 0; x < lm.width; ++x) {
        const size_t i = size_t(y) * lm.width + x;
        if (valid[i]) continue;
        Vec4 sum(0.0f);
        int count = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= lm.width || yy >= lm.height) continue;
            const size_t j = size_t(yy) * lm.width + xx;
            if (valid[j]) { sum += lm.texels[j]; ++count; }
          }
        if (count) { out[i] = sum / float(count); next[i] = 1; }
      }
    lm.texels.swap(out);
    valid.swap(next);
  }
}

Vec3 chartBarycentrics(const LightmapChart& c, const Vec2& q) {
  const Vec2 e1 = c.corner[1] - c.corner[0], e2 = c.corner[2] - c.corner[0], r = q - c.corner[0];
  const float det = e1.x * e2.y - e2.x * e1.y;
  if (!(std::abs(det) > 0.0f)) return Vec3(1.0f / 3.0f);  // a degenerate chart: its centroid
  float b1 = (r.x * e2.y - e2.x * r.y) / det, b2 = (e1.x * r.y - r.x * e1.y) / det;
  float b0 = 1.0f - b1 - b2;
  // Outside: clamp onto the triangle (negative weights to 0, renormalised). Not the exact
  // nearest point, but continuous across the border and inside the triangle.
  b0 = std::max(b0, 0.0f); b1 = std::max(b1, 0.0f); b2 = std::max(b2, 0.0f);
  const float sum = b0 + b1 + b2;
  return sum > 0.0f ? Vec3(b0, b1, b2) / sum : Vec3(1.0f / 3.0f);
}

Vec4 Lightmap::sample(uint32_t primitive, const Vec3& b) const {
  if (primitive >= charts.size() || texels.empty()) return Vec4(0.0f, 0.0f, 0.0f, 1.0f);
  const LightmapChart& c = charts[primitive];
  const Vec2 q = b.x * c.corner[0] + b.y * c.corner[1] + b.z * c.corner[2];
  // Bilinear between texel centres, taps clamped to the chart's cell (its gutter holds the border).
  const float fx = std::clamp(q.x - 0.5f, float(c.x0), float(c.x1 - 1)), fy = std::clamp(q.y - 0.5f, float(c.y0), float(c.y1 - 1));
  const int ix = std::min(int(fx), c.x1 - 1), iy = std::min(int(fy), c.y1 - 1);
  const int jx = std::min(ix + 1, c.x1 - 1), jy = std::min(iy + 1, c.y1 - 1);
  const float tx = fx - float(ix), ty = fy - float(iy);
  auto at = [&](int xx, int yy) { return texels[size_t(yy) * width + xx]; };
  return (1.0f - ty) * ((1.0f - tx) * at(ix, iy) + tx * at(jx, iy)) + ty * ((1.0f - tx) * at(ix, jy) + tx * at(jx, jy));
}

}  // namespace glint
