#include "scene/alpha_mask.h"

namespace glint {

float AlphaMask::alpha(uint32_t primitive, const Vec3& b) const {
  const uint32_t* tri = &mesh->indices[3 * size_t(primitive)];
  float a = material->alpha;
  if (!mesh->colors.empty()) a *= b.x * mesh->colors[tri[0]].w + b.y * mesh->colors[tri[1]].w + b.z * mesh->colors[tri[2]].w;
  if (map) {
    const TextureBinding& binding = material->alphaMap;
    TexturePoint tp;
    const FrameVector<Vec2>& uvs = binding.coordinates == TexCoordSource::Uv1 ? mesh->lightmapUvs : mesh->uvs;
    if (!uvs.empty()) {
      tp.uv = b.x * uvs[tri[0]] + b.y * uvs[tri[1]] + b.z * uvs[tri[2]];
      tp.uv1 = tp.uv;
    }
    tp.objectPosition = b.x * mesh->positions[tri[0]] + b.y * mesh->positions[tri[1]] + b.z * mesh->positions[tri[2]];
    const Vec4 t = evaluateTexture(*map, binding, tp);  // zero derivatives: the finest level
    // A one-channel map is its value; with an alpha channel (two or four channels), that.
    const int channels = map->kind == TextureKind::Image && map->image ? map->image->channels() : 1;
    a *= channels == 2 || channels == 4 ? t.w : t.x;
  }
  return std::isfinite(a) ? a : 0.0f;  // a NaN texel cuts the point out
}

std::optional<AlphaMask> alphaMaskOf(const Scene& scene, const Material& material, const Mesh& mesh) {
  if (material.alphaMode != AlphaMode::Mask) return std::nullopt;
  AlphaMask m;
  m.material = &material;
  m.mesh = &mesh;
  if (material.alphaMap.bound()) m.map = &scene.textures[size_t(material.alphaMap.texture)];
  return m;
}

}  // namespace glint
