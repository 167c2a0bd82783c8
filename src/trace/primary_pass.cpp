#include "trace/primary_pass.h"

namespace glint {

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
        writeShadedPixel(ctx, s, i, film, counts);
        shaded = true;
        break;
      }
      if (shaded) continue;
      film.color[i] = ctx.environment ? lookupEnvironment(*ctx.environment, dir) : ctx.scene->film.background;
      if (!film.depth.empty()) film.depth[i] = view.far;
      if (!film.normal.empty()) film.normal[i] = Vec3(0.0f);
    }
  return counts;
}

}  // namespace glint
