#include "shading/shade_pass.h"

#include "shading/blinn_phong.h"
#include "shading/fog.h"

namespace glint {

std::vector<DrawShading> prepareShading(const Scene& scene, const RenderPlan& plan) {
  std::vector<DrawShading> out;
  out.reserve(plan.draws.size());
  for (const DrawItem& d : plan.draws) {
    const Instance& inst = scene.instances[d.instance];
    out.push_back({d.mesh, &scene.materials[inst.material], inst.worldFromObject, normalMatrix(inst.worldFromObject)});
  }
  return out;
}

Vec3 originalBarycentrics(const TriangleBins& bins, uint32_t id, int px, int py) {
  const SetupTriangle& t = bins.triangle(id);
  const int64_t sx = sampleCoord(px), sy = sampleCoord(py);
  // Screen-space barycentrics from exact integer edge functions: λ_i is the edge function of
  // the edge opposite vertex i, over twice the area (> 0 after setup).
  auto edge = [&](int a, int b) {
    return double(int64_t(t.x[b]) - t.x[a]) * double(sy - t.y[a]) - double(int64_t(t.y[b]) - t.y[a]) * double(sx - t.x[a]);
  };
  double l0 = edge(1, 2), l1 = edge(2, 0), l2 = edge(0, 1);
  // Perspective correction: weights λ_i / w_i, renormalised. Σ > 0 because w > 0 and the
  // pixel centre is inside the triangle (λ_i ≥ 0, not all 0).
  double q0 = l0 * t.invW[0], q1 = l1 * t.invW[1], q2 = l2 * t.invW[2];
  double sum = q0 + q1 + q2;
  if (!(sum > 0.0)) { q0 = q1 = q2 = 1.0; sum = 3.0; }
  Vec3 b(static_cast<float>(q0 / sum), static_cast<float>(q1 / sum), static_cast<float>(q2 / sum));
  Vec3 orig(0.0f);
  if (t.clip == kNotClipped) {
    orig[t.corner[0]] = b[0];
    orig[t.corner[1]] = b[1];
    orig[t.corner[2]] = b[2];
  } else {
    const ClipRecord& rec = bins.clipRecord(id, t.clip);
    orig = b[0] * rec.bary[0] + b[1] * rec.bary[1] + b[2] * rec.bary[2];
  }
  return orig;
}

ShadeCounts shadeTile(const Scene& scene, const RenderPlan& plan, const std::vector<DrawShading>& draws, const TriangleBins& bins,
                      const TileTarget& vis, Film& film) {
  const TileRect& rect = vis.rect;
  const Rgb background = scene.film.background;
  const View& view = plan.view;
  const bool ortho = view.projection == Projection::Orthographic;
  ShadeCounts counts;
  for (int py = rect.y0; py < rect.y1; ++py) {
    for (int px = rect.x0; px < rect.x1; ++px) {
      const size_t i = film.index(px, py);
      const uint32_t id = vis.id[vis.index(px, py)];
      if (id == kNoTriangle) {
        film.color[i] = background;
        if (!film.depth.empty()) film.depth[i] = view.far;  // background: the far plane
        if (!film.normal.empty()) film.normal[i] = Vec3(0.0f);
        continue;
      }
      const SetupTriangle& t = bins.triangle(id);
      const DrawShading& d = draws[t.draw];
      const Mesh& mesh = *d.mesh;
      const uint32_t* tri = &mesh.indices[3 * size_t(t.primitive)];
      Vec3 b = originalBarycentrics(bins, id, px, py);
      Vec3 pObj = b[0] * mesh.positions[tri[0]] + b[1] * mesh.positions[tri[1]] + b[2] * mesh.positions[tri[2]];
      Vec3 nObj = b[0] * mesh.normals[tri[0]] + b[1] * mesh.normals[tri[1]] + b[2] * mesh.normals[tri[2]];
      Vec3 p = Vec3(d.worldFromObject * Vec4(pObj, 1.0f));
      Vec3 n = d.normalFromObject * nObj;
      float nlen = glm::length(n);
      if (!(nlen > 0.0f) || !std::isfinite(nlen)) {
        // Opposite vertex normals cancel: fall back to the geometric normal.
        Vec3 e1 = mesh.positions[tri[1]] - mesh.positions[tri[0]], e2 = mesh.positions[tri[2]] - mesh.positions[tri[0]];
        n = d.normalFromObject * glm::cross(e1, e2);
        nlen = glm::length(n);
      }
      n = nlen > 0.0f && std::isfinite(nlen) ? n / nlen : -view.forward;
      if (t.backFacing) n = -n;  // only two-sided surfaces reach here back-facing
      Vec3 toViewer = ortho ? -view.forward : view.eye - p;
      float vlen = glm::length(toViewer);
      toViewer = vlen > 0.0f ? toViewer / vlen : -view.forward;
      SurfacePoint<float> s{p, n, toViewer};
      Rgb c = shadeBlinnPhong(*d.material, scene.lights, s);
      float z = glm::dot(p - view.eye, view.forward);
      c = applyFog(scene.fog, z, c);
      if (!isFinite(c)) {
        c = Rgb(0.0f);
        ++counts.nonFinite;
      }
      film.color[i] = c;
      if (!film.depth.empty()) film.depth[i] = z;
      if (!film.normal.empty()) film.normal[i] = n;
      ++counts.shaded;
    }
  }
  return counts;
}

}  // namespace glint
