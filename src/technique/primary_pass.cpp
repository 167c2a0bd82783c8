#include "technique/primary_pass.h"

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

}  // namespace

ShadeCounts tracePrimaryTile(const ShadeContext& ctx, const TileRect& rect, Film& film) {
  const View& view = *ctx.view;
  ShadeCounts counts;
  for (int py = rect.y0; py < rect.y1; ++py)
    for (int px = rect.x0; px < rect.x1; ++px) {
      const size_t i = film.index(px, py);
      const CameraRay ray = cameraRay(ctx, px, py, film.width, film.height);
      const Vec3 origin = ray.origin, dir = ray.dir;
      const float tMin = ray.tMin;
      // Like the rasterizer, which culls them, a ray passes through back faces of one-sided
      // materials (at most 64 of them; each step restarts just past the surface).
      RayHit hit;
      Vec3 o = origin + dir * tMin;
      bool shaded = false;
      // No tracer means no geometry (the plan builds no BVH for an empty scene): every ray misses.
      for (int step = 0; ctx.tracer && step < 64; ++step) {
        ++counts.rays.primaryRays;
        if (!ctx.tracer->intersect(o, dir, hit)) break;
        SurfaceSample s = surfaceFromHit(ctx, hit, dir);
        if (glm::dot(s.position, view.forward) > view.far) break;
        if (s.backFace && !s.material->twoSided) {
          o = offsetRayOrigin(s.position, -s.geometricNormal, s.scale);  // −ng points along the ray here
          continue;
        }
        if (s.material->textured()) s.texture.duv = primaryUvDerivatives(ctx, s, px, py, film.width, film.height);
        writeShadedPixel(ctx, s, i, film, counts);
        if (film.hasSurfaceAovs()) film.writeSurfaceAovs(i, surfaceAovs(ctx, s.instance, s.primitive, DVec3(s.bary), s.texture.duv));
        if (film.hasVisibility()) writeVisibilityAovs(ctx, s, film, i, counts.rays);
        shaded = true;
        break;
      }
      if (shaded) continue;
      film.color[i] = ctx.environment ? lookupEnvironment(*ctx.environment, dir) : ctx.scene->film.background;
      if (!film.depth.empty()) film.depth[i] = view.far;
      if (!film.normal.empty()) film.normal[i] = Vec3(0.0f);
      if (!film.alpha.empty()) film.alpha[i] = 0.0f;
      film.clearSurfaceAovs(i, 1);
    }
  return counts;
}

}  // namespace glint
