// A material at one surface point: its constant terms multiplied by the textures bound to them,
// and the shading normal bent by its normal or height map.
#pragma once
#include "scene/scene.h"

namespace glint {

// The terms Blinn-Phong reads, after texturing (plain values, cheap to copy).
struct ShadedMaterial {
  Rgb ambient, diffuse, specular;
  float shininess;
  Rgb emission, reflectivity;

  explicit ShadedMaterial(const Material& m)
      : ambient(m.ambient), diffuse(m.diffuse), specular(m.specular), shininess(m.shininess), emission(m.emission), reflectivity(m.reflectivity) {}
};

// The surface's parameterisation at a point, in render space: ∂p/∂u and ∂p/∂v of the triangle
// (from its positions and UVs), or the mesh's interpolated tangent when it has one.
struct SurfaceFrame {
  Vec3 dpdu{0.0f}, dpdv{0.0f};  // zero when the UVs are degenerate
  Vec4 tangent{0.0f};           // xyz, w = bitangent sign; w = 0: no mesh tangent
};

// ∂p/∂u, ∂p/∂v of a triangle. Singular when the UV triangle has zero area (all UVs equal or
// collinear): then both are zero and the normal-mapping frame falls back to an arbitrary
// tangent around the normal (a texture cannot orient itself on such a triangle).
void triangleUvFrame(const Vec3 p[3], const Vec2 uv[3], Vec3& dpdu, Vec3& dpdv);

ShadedMaterial evaluateMaterial(const Scene& scene, const Material& m, const TexturePoint& tp);

// The normal after the material's normal or height map; `n` is unit and on the front side.
Vec3 mapNormal(const Scene& scene, const Material& m, const TexturePoint& tp, const SurfaceFrame& frame, const Vec3& n);

}  // namespace glint
