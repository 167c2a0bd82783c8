// The alpha test of an alpha-masked material (Material::alphaMode = Mask), evaluated where a pass
// meets a point of a mesh — the rasterizer's visibility and shadow-map passes per fragment, Embree's
// filter functions per hit (shadow, reflection and primary rays, light-map bakes) — so that every
// pass cuts the same holes: alpha = factor × the alpha map at the point's coordinates × the vertex
// colour's alpha, read at the map's finest level with bilinear filtering (no pass has the screen
// derivatives a mip level needs; the shade pass's filtered colour differs, the holes do not), and
// the point is present where alpha ≥ cutoff.
#pragma once
#include <optional>

#include "scene/scene.h"

namespace glint {

struct AlphaMask {
  const Material* material = nullptr;
  const Texture* map = nullptr;  // the alpha map's texture, or null
  const Mesh* mesh = nullptr;

  // Alpha at barycentrics `bary` (of corners 0, 1, 2) of triangle `primitive` of the mesh.
  float alpha(uint32_t primitive, const Vec3& bary) const;
  bool keeps(uint32_t primitive, const Vec3& bary) const { return alpha(primitive, bary) >= material->alphaCutoff; }
};

// The mask of `material` on `mesh`, or nullopt when the material is opaque.
std::optional<AlphaMask> alphaMaskOf(const Scene& scene, const Material& material, const Mesh& mesh);

}  // namespace glint
