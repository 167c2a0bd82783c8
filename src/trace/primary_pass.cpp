#include "trace/primary_pass.h"

namespace glint {

ShadeCounts tracePrimaryTile(const ShadeContext& ctx, const TileRect& rect, Film& film) {
  const View& view = *ctx.view;
  const Camera& cam = ctx.scene->camera;
  const float w = float(film.width), h = float(film.height);
  // The camera's axes in render space (rotation only: render space has the eye at the origin).
  const Mat3 renderFromCamera = Mat3(glm::mat3(cam.worldFromCamera));
  const float tanHalf = std::tan(glm::radians(cam.fovYDegrees) * 0.5f);
  const float aspect = w / h;
  ShadeCounts counts;
  for (int py = rect.y0; py < rect.y1; ++py)
    for (int px = rect.x0; px < rect.x1; ++px) {
      const size_t i = film.index(px, py);
      const float ndcX = (px + 0.5f) / w * 2.0f - 1.0f, ndcY = 1.0f - (py + 0.5f) / h * 2.0f;
      Vec3 origin(0.0f), dir;
      float tMin = 0.0f;
      if (view.projection == Projection::Perspective) {
        dir = glm::normalize(renderFromCamera * Vec3(ndcX * tanHalf * aspect, ndcY * tanHalf, -1.0f));
        tMin = view.near / std::max(1e-30f, glm::dot(dir, view.forward));  // the near plane, as the rasterizer clips
      } else {
        float halfH = 0.5f * cam.orthoHeight;
        origin = renderFromCamera * Vec3(ndcX * halfH * aspect, ndcY * halfH, 0.0f);
        dir = view.forward;
        tMin = view.near;
      }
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
      film.color[i] = ctx.scene->film.background;
      if (!film.depth.empty()) film.depth[i] = view.far;
      if (!film.normal.empty()) film.normal[i] = Vec3(0.0f);
    }
  return counts;
}

}  // namespace glint
