#include "technique/primary_pass.h"

#include <array>

#include "shading/surface_aovs.h"

namespace glint {

namespace {

// Ray differentials (Igehy 1999, as pbrt): the rays through the neighbouring pixel centres meet
// the hit triangle's plane at p + ∂p/∂x and p + ∂p/∂y; expressing those offsets in the
// triangle's (∂p/∂u, ∂p/∂v) frame gives the UV derivatives the rasterizer computes from its
// planes, so both paths filter textures alike. A ray parallel to the plane, or a triangle
// without a UV frame, gives zero derivatives (the finest level).
UvDerivatives primaryUvDerivatives(const ShadeContext& ctx, const SurfaceSample& s, int px, int py, int w, int h) {
  const Vec3 n = s.geometricNormal;
  const float d = glm::dot(n, s.position);
  auto onPlane = [&](int x, int y, Vec3& out) {
    const CameraRay r = cameraRay(ctx, x, y, w, h);
    const float denom = glm::dot(n, r.dir);
    if (!(std::abs(denom) > 1e-12f)) return false;
    out = r.origin + r.dir * ((d - glm::dot(n, r.origin)) / denom);
    return isFinite(out);
  };
  Vec3 px1, py1;
  const Vec3 a = s.frame.dpdu, b = s.frame.dpdv;
  if (a == Vec3(0.0f) || !onPlane(px + 1, py, px1) || !onPlane(px, py + 1, py1)) return {};
  // Least squares in the plane: [a b] (du, dv)ᵀ = dp, via the 2×2 normal equations.
  const float aa = glm::dot(a, a), ab = glm::dot(a, b), bb = glm::dot(b, b);
  const float det = aa * bb - ab * ab;
  if (!(std::abs(det) > 1e-30f)) return {};
  auto solve = [&](const Vec3& dp) {
    const float ra = glm::dot(a, dp), rb = glm::dot(b, dp);
    return Vec2((bb * ra - ab * rb) / det, (aa * rb - ab * ra) / det);
  };
  UvDerivatives out{solve(px1 - s.position), solve(py1 - s.position)};
  return isFinite(out.dx) && isFinite(out.dy) ? out : UvDerivatives{};
}

// The surface camera ray `ray` sees, as the rasterizer would draw it: back faces of one-sided
// materials are passed through (at most 64 of them; each step restarts just past the surface),
// nothing beyond the far plane. False: the ray sees the background.
bool traceVisibleSurface(const ShadeContext& ctx, const CameraRay& ray, SurfaceSample& s, ShadeCounts& counts) {
  const View& view = *ctx.view;
  RayHit hit;
  Vec3 o = ray.origin + ray.dir * ray.tMin;
  // No tracer means no geometry (the plan builds no BVH for an empty scene): every ray misses.
  for (int step = 0; ctx.tracer && step < 64; ++step) {
    ++counts.rays.primaryRays;
    if (!ctx.tracer->intersect(o, ray.dir, hit)) return false;
    s = surfaceFromHit(ctx, hit, ray.dir);
    if (glm::dot(s.position, view.forward) > view.far) return false;
    if (s.backFace && !s.material->twoSided) {
      o = offsetRayOrigin(s.position, -s.geometricNormal, s.scale);  // −ng points along the ray here
      continue;
    }
    return true;
  }
  return false;
}

// Shades visible surface `s` of pixel (px, py) into the film with its AOVs.
void writePrimaryPixel(const ShadeContext& ctx, SurfaceSample& s, int px, int py, Film& film, ShadeCounts& counts) {
  const size_t i = film.index(px, py);
  if (s.material->textured()) s.texture.duv = primaryUvDerivatives(ctx, s, px, py, film.width, film.height);
  writeShadedPixel(ctx, s, i, film, counts);
  if (film.hasSurfaceAovs()) film.writeSurfaceAovs(i, surfaceAovs(ctx, s.instance, s.primitive, DVec3(s.bary), s.texture.duv));
  if (film.hasVisibility()) writeVisibilityAovs(ctx, s, film, i, counts.rays);
}

void writeBackgroundPixel(const ShadeContext& ctx, const Vec3& dir, size_t i, Film& film) {
  film.setColor(i, ctx.environment ? lookupEnvironment(*ctx.environment, dir) : ctx.scene->film.background);
  if (!film.depth.empty()) film.depth[i] = ctx.view->far;
  if (!film.normal.empty()) film.normal[i] = Vec3(0.0f);
  film.setAlpha(i, 0.0f);
  film.clearSurfaceAovs(i, 1);
}

// Where camera ray `ray` meets the plane of triangle `primitive` of `instance`, as a hit with the
// weights clamped to the triangle (what the rasterizer's clamped planes give a point a fragment's
// centroid puts just outside its triangle). False where the ray is parallel to the plane.
bool hitOnTrianglePlane(const ShadeContext& ctx, uint32_t instance, uint32_t primitive, const CameraRay& ray, RayHit& hit) {
  const InstanceShading& inst = ctx.instances[instance];
  const uint32_t* tri = &inst.mesh->indices[3 * size_t(primitive)];
  Vec3 p[3];
  for (int k = 0; k < 3; ++k) p[k] = Vec3(inst.renderFromObject * Vec4(inst.mesh->positions[tri[k]], 1.0f));
  // Möller–Trumbore without its bounds tests.
  const Vec3 e1 = p[1] - p[0], e2 = p[2] - p[0], q = glm::cross(ray.dir, e2);
  const float det = glm::dot(e1, q);
  if (!(std::abs(det) > 0.0f)) return false;
  const Vec3 o = ray.origin - p[0];
  float u = glm::dot(o, q) / det, v = glm::dot(ray.dir, glm::cross(o, e1)) / det;
  float w = 1.0f - u - v;
  if (!std::isfinite(u) || !std::isfinite(v)) return false;
  u = std::max(0.0f, u), v = std::max(0.0f, v), w = std::max(0.0f, w);
  const float sum = u + v + w;  // > 0: at most two of three weights summing to 1 are clamped to 0
  hit.instance = instance;
  hit.primitive = primitive;
  hit.u = u / sum;
  hit.v = v / sum;
  return true;
}

// Multisampled (render.msaa): a ray through each of the pattern's positions, the samples grouped
// by the triangle they see, each group shaded once at the point where the ray through its
// samples' centroid meets its triangle, the pixel the groups' box-weighted sum: the rasterizer's
// resolve (raster/multisample.h), so the two still differ only in how visibility is found.
// AOVs are the surface most samples see. The hard traced lights' shadows (their screen slots,
// technique/raytraced_shadows.cpp) are a ray per sample from the sample's own point, and split the
// groups as they split the rasterizer's fragments; `lit` is scratch of count × slots.
void tracePrimaryPixelSamples(const ShadeContext& ctx, int px, int py, int slots, std::vector<uint8_t>& lit, Film& film, ShadeCounts& counts) {
  const SamplePattern& pattern = ctx.samplePattern;
  struct Group { bool surface; uint32_t instance, primitive; int samples, firstSample; float x, y; SurfaceSample first; };
  std::array<Group, SamplePattern::kMaxSamples> groups;
  int count = 0;
  auto sameLit = [&](int a, int b) { return std::equal(lit.begin() + a * slots, lit.begin() + (a + 1) * slots, lit.begin() + b * slots); };
  for (int k = 0; k < pattern.count; ++k) {
    const float x = float(px) + float(pattern.at[size_t(k)].x) / float(kSubpixelOne), y = float(py) + float(pattern.at[size_t(k)].y) / float(kSubpixelOne);
    SurfaceSample s;
    const bool surface = traceVisibleSurface(ctx, cameraRayAt(ctx, x, y, film.width, film.height), s, counts);
    for (size_t light = 0; surface && light < ctx.screenShadowSlot.size(); ++light)
      if (const int slot = ctx.screenShadowSlot[light]; slot >= 0) lit[size_t(k * slots + slot)] = surfaceLightVisibility(ctx, s, light, counts.rays) > 0.5f ? 1 : 0;
    int g = 0;
    auto same = [&](const Group& o) {
      if (o.surface != surface) return false;
      return !surface || (o.instance == s.instance && o.primitive == s.primitive && sameLit(o.firstSample, k));
    };
    while (g < count && !same(groups[size_t(g)])) ++g;
    if (g == count) groups[size_t(count++)] = Group{surface, s.instance, s.primitive, 0, k, 0.0f, 0.0f, s};
    Group& group = groups[size_t(g)];
    ++group.samples;
    group.x += x - float(px);  // offsets on the 1/16-pixel grid: exact sums
    group.y += y - float(py);
  }
  const size_t i = film.index(px, py);
  const float perSample = 1.0f / float(pattern.count);
  counts.edgePixels += count > 1 ? 1 : 0;
  const Group* named = nullptr;  // the AOVs' surface: most samples, ties the first
  for (int g = 0; g < count; ++g)
    if (groups[size_t(g)].surface && (!named || groups[size_t(g)].samples > named->samples)) named = &groups[size_t(g)];
  Rgb sum(0.0f);
  int covered = 0;
  for (int g = 0; g < count; ++g) {
    const Group& group = groups[size_t(g)];
    const float w = float(group.samples) * perSample;
    const CameraRay ray = cameraRayAt(ctx, float(px) + group.x / float(group.samples), float(py) + group.y / float(group.samples), film.width, film.height);
    if (!group.surface) {
      sum += w * (ctx.environment ? lookupEnvironment(*ctx.environment, cameraRay(ctx, px, py, film.width, film.height).dir) : ctx.scene->film.background);
      continue;
    }
    RayHit hit;
    SurfaceSample s = hitOnTrianglePlane(ctx, group.instance, group.primitive, ray, hit) ? surfaceFromHit(ctx, hit, ray.dir) : group.first;
    if (slots) {
      s.screenLit = lit.data() + size_t(group.firstSample * slots);
      s.screenStride = 1;
    }
    if (s.material->textured()) s.texture.duv = primaryUvDerivatives(ctx, s, px, py, film.width, film.height);
    float z = 0.0f;
    sum += w * shadedColor(ctx, s, counts, z);
    ++counts.shaded;
    covered += group.samples;
    if (&group != named) continue;
    if (!film.depth.empty()) film.depth[i] = z;
    if (!film.normal.empty()) film.normal[i] = s.normal;
    if (film.hasSurfaceAovs()) film.writeSurfaceAovs(i, surfaceAovs(ctx, s.instance, s.primitive, DVec3(s.bary), s.texture.duv));
    if (film.hasVisibility()) writeVisibilityAovs(ctx, s, film, i, counts.rays);
  }
  if (!named) return writeBackgroundPixel(ctx, cameraRay(ctx, px, py, film.width, film.height).dir, i, film);
  film.setColor(i, sum);
  film.setAlpha(i, float(covered) * perSample);
}

}  // namespace

ShadeCounts tracePrimaryTile(const ShadeContext& ctx, const TileRect& rect, Film& film) {
  ShadeCounts counts;
  int slots = 0;
  for (int slot : ctx.screenShadowSlot) slots = std::max(slots, slot + 1);
  std::vector<uint8_t> lit(size_t(ctx.samplePattern.count * slots));
  for (int py = rect.y0; py < rect.y1; ++py)
    for (int px = rect.x0; px < rect.x1; ++px) {
      if (ctx.samplePattern.count > 1) {
        tracePrimaryPixelSamples(ctx, px, py, slots, lit, film, counts);
        continue;
      }
      const CameraRay ray = cameraRay(ctx, px, py, film.width, film.height);
      SurfaceSample s;
      if (traceVisibleSurface(ctx, ray, s, counts)) writePrimaryPixel(ctx, s, px, py, film, counts);
      else writeBackgroundPixel(ctx, ray.dir, film.index(px, py), film);
    }
  return counts;
}

}  // namespace glint
