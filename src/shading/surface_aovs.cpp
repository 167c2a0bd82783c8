#include "shading/surface_aovs.h"

#include "shading/material_eval.h"
#include "shading/shade_pass.h"

namespace glint {

SurfaceAovs surfaceAovs(const ShadeContext& ctx, uint32_t instance, uint32_t primitive, const DVec3& bary, const UvDerivatives& duv) {
  const Scene& scene = *ctx.scene;
  const Instance& inst = scene.instances[instance];
  const Mesh& mesh = *scene.meshes[inst.mesh];
  const uint32_t* tri = &mesh.indices[3 * size_t(primitive)];
  SurfaceAovs a;
  DVec3 object(0.0);
  for (int k = 0; k < 3; ++k) object += bary[k] * DVec3(mesh.positions[tri[k]]);
  a.position = Vec3(DVec3(inst.worldFromObject * DVec4(object, 1.0)));
  if (!mesh.uvs.empty())
    for (int k = 0; k < 3; ++k) a.uv += float(bary[k]) * mesh.uvs[tri[k]];
  a.instanceId = instance + 1;
  a.materialId = inst.material + 1;
  const Material& m = scene.materials[inst.material];
  if (m.textured() || !mesh.colors.empty()) {
    TexturePoint tp;
    tp.uv = a.uv;
    tp.duv = duv;
    tp.objectPosition = Vec3(object);
    Vec3 n(0.0f);
    if (!mesh.colors.empty()) tp.color = Vec4(0.0f);
    for (int k = 0; k < 3; ++k) {
      n += float(bary[k]) * mesh.normals[tri[k]];
      if (!mesh.colors.empty()) tp.color += float(bary[k]) * mesh.colors[tri[k]];
      if (!mesh.lightmapUvs.empty()) tp.uv1 += float(bary[k]) * mesh.lightmapUvs[tri[k]];
    }
    const Vec3 nw = ctx.instances[instance].normalFromObject * n;
    const float len = glm::length(nw);
    if (len > 0.0f && std::isfinite(len)) tp.normal = nw / len;  // texture coordinates from the normal (sphere maps)
    a.albedo = evaluateMaterial(scene, m, tp).diffuse;
  } else {
    a.albedo = glm::max(m.diffuse, Rgb(0.0f));
  }
  return a;
}

void writeVisibilityAovs(const ShadeContext& ctx, const SurfaceSample& s, Film& film, size_t i, TraceCounts& counts) {
  for (size_t l = 0; l < film.visibility.size(); ++l)
    if (!film.visibility[l].empty()) film.visibility[l][i] = surfaceLightVisibility(ctx, s, l, counts);
}

namespace {
// UV and its screen derivatives at pixel offset (fx, fy) from the unnormalised planes:
// uv = Σ q_k uv_k / S, ∂uv/∂x = (Σ a_k uv_k − uv·Σ a_k) / S (the shade pass's formula).
UvDerivatives planeUvDerivatives(const BarycentricPlanes& p, const Mesh& mesh, const uint32_t* tri, double fx, double fy) {
  if (mesh.uvs.empty()) return {};
  DVec2 uvq(0.0), uvA(0.0), uvB(0.0);
  double s = 0.0, sa = 0.0, sb = 0.0;
  for (int k = 0; k < 3; ++k) {
    const DVec2 uv(mesh.uvs[tri[k]]);
    const double q = p.a[k] * fx + p.b[k] * fy + p.c[k];
    uvq += q * uv;
    uvA += p.a[k] * uv;
    uvB += p.b[k] * uv;
    s += q;
    sa += p.a[k];
    sb += p.b[k];
  }
  if (!(std::abs(s) > 0.0)) return {};  // the sum is > 0 inside the triangle; guarded anyway
  const DVec2 uv = uvq / s;
  UvDerivatives d{Vec2((uvA - uv * sa) / s), Vec2((uvB - uv * sb) / s)};
  return isFinite(d.dx) && isFinite(d.dy) ? d : UvDerivatives{};
}
}  // namespace

void writeSurfaceAovTile(const ShadeContext& ctx, const TriangleBins& bins, const TileTarget& vis, Film& film) {
  const TileRect& rect = vis.rect;
  const bool wantsDerivatives = !film.albedo.empty();
  uint32_t planesId = kNoTriangle;
  BarycentricPlanes planes{};
  for (int py = rect.y0; py < rect.y1; ++py)
    for (int px = rect.x0; px < rect.x1; ++px) {
      const size_t i = film.index(px, py);
      const uint32_t id = vis.id[vis.index(px, py)];
      if (id == kNoTriangle) {
        film.clearSurfaceAovs(i, 1);
        continue;
      }
      if (id != planesId) {  // runs of one triangle share its planes
        planes = interpolationPlanes(ctx, bins, id, rect.x0, rect.y0);
        planesId = id;
      }
      const SetupTriangle& t = bins.triangle(id);
      const uint32_t instance = ctx.drawInstance[t.draw];
      const Mesh& mesh = *ctx.instances[instance].mesh;
      const uint32_t* tri = &mesh.indices[3 * size_t(t.primitive)];
      const UvDerivatives duv = wantsDerivatives ? planeUvDerivatives(planes, mesh, tri, px - rect.x0, py - rect.y0) : UvDerivatives{};
      film.writeSurfaceAovs(i, surfaceAovs(ctx, instance, t.primitive, planes.at(px, py, rect.x0, rect.y0), duv));
    }
}

}  // namespace glint
