// A scene texture and the binding of one to a material term: what a material slot reads, and how.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "texture/perlin.h"
#include "texture/sampler.h"
#include "texture/texture_image.h"

namespace glint {

enum class TextureKind : uint8_t { Image, Noise, Table };

// A look-up table: 1, 2 or 3 dimensions of values given in the scene (the lecture's
// "textures as look-up tables", e.g. a 3D specular-intensity table indexed by the reflection
// direction). Read with (bi/tri)linear interpolation between entry centres, clamped at the ends.
struct LookupTable {
  int dims = 1;
  int size[3] = {1, 1, 1};
  int channels = 1;  // 1 (grey) or 3 (RGB)
  std::vector<float> values;  // x fastest, then y, then z; `channels` per entry

  Vec4 sample(const Vec3& c) const;
};

// Image textures come from files (OpenImageIO), checkerboards or baked noise; noise textures
// are evaluated on the fly at the shaded point: value = offset + gain · fractal(p), grey.
struct Texture {
  std::string name;
  TextureKind kind = TextureKind::Image;
  std::shared_ptr<const TextureImage> image;  // Image
  FractalNoise noise;                         // Noise
  float gain = 0.5f, offset = 0.5f;           // Noise
  LookupTable table;                          // Table
};

// Where a binding's coordinates come from: the mesh's TEXCOORD_0 or TEXCOORD_1 (glTF's second UV
// set, `texCoord: 1`), or the object-space position (solid textures such as 3D noise).
// Directions (the world-space shading normal, the mirror direction) are mapped from [−1, 1] to
// [0, 1] per axis, the usual way of indexing a table by direction.
enum class TexCoordSource : uint8_t { Uv, Object, Normal, Reflection, Uv1 };

// KHR_texture_transform's affine map uv' = T · R · S · uv, with R = [cos r, sin r; −sin r, cos r]
// (a counter-clockwise rotation of the image in UV space). Derivatives go through the linear part.
struct UvTransform {
  Vec2 offset{0.0f};
  Vec2 scale{1.0f};
  float rotationRadians = 0.0f;

  bool identity() const { return offset == Vec2(0.0f) && scale == Vec2(1.0f) && rotationRadians == 0.0f; }
  // cos r and sin r: computed once for many lookups (the shade batch's lanes).
  struct Rotation {
    float c, s;
  };
  Rotation rotation() const { return {std::cos(rotationRadians), std::sin(rotationRadians)}; }
  Vec2 linear(Vec2 v, Rotation r) const {
    v *= scale;
    return Vec2(r.c * v.x + r.s * v.y, -r.s * v.x + r.c * v.y);
  }
  Vec2 apply(Vec2 uv, Rotation r) const { return linear(uv, r) + offset; }
  Vec2 linear(Vec2 v) const { return linear(v, rotation()); }
  Vec2 apply(Vec2 uv) const { return apply(uv, rotation()); }
};

struct TextureBinding {
  int texture = -1;  // index into Scene::textures; −1: not textured
  SamplerSettings sampler;
  UvTransform transform;
  TexCoordSource coordinates = TexCoordSource::Uv;

  bool bound() const { return texture >= 0; }
};

// What a texture lookup knows of the shaded point.
struct TexturePoint {
  Vec2 uv{0.0f};
  UvDerivatives duv;
  Vec2 uv1{0.0f};      // TEXCOORD_1 (0 without one)
  UvDerivatives duv1;  // zero where the shader does not know them (ray hits: the finest level)
  Vec3 objectPosition{0.0f};
  Vec3 normal{0.0f, 0.0f, 1.0f};      // unit, world directions (render space is only translated)
  Vec3 reflection{0.0f, 0.0f, 1.0f};  // unit mirror direction of the view
  Vec4 color{1.0f};                   // the mesh's interpolated vertex colour (1 without one)
};

inline Vec4 evaluateTexture(const Texture& t, const TextureBinding& b, const TexturePoint& p) {
  if (b.coordinates == TexCoordSource::Uv1) {  // the second UV set: the same lookup on it
    TexturePoint q = p;
    q.uv = p.uv1;
    q.duv = p.duv1;
    TextureBinding onUv = b;
    onUv.coordinates = TexCoordSource::Uv;
    return evaluateTexture(t, onUv, q);
  }
  if (b.coordinates == TexCoordSource::Normal || b.coordinates == TexCoordSource::Reflection) {
    const Vec3 c = 0.5f * ((b.coordinates == TexCoordSource::Normal ? p.normal : p.reflection) + Vec3(1.0f));
    if (t.kind == TextureKind::Table) return t.table.sample(c);
    if (t.kind == TextureKind::Noise) {
      const float v = t.offset + t.gain * t.noise(c);
      return Vec4(v, v, v, 1.0f);
    }
    return sampleTexture(*t.image, b.sampler, b.transform.apply(Vec2(c)), {});
  }
  if (t.kind == TextureKind::Table)
    return t.table.sample(b.coordinates == TexCoordSource::Object ? p.objectPosition : Vec3(b.transform.apply(p.uv), 0.0f));
  if (t.kind == TextureKind::Noise) {
    const Vec3 q = b.coordinates == TexCoordSource::Object ? p.objectPosition : Vec3(b.transform.apply(p.uv), 0.0f);
    const float v = t.offset + t.gain * t.noise(q);
    return Vec4(v, v, v, 1.0f);
  }
  if (b.coordinates == TexCoordSource::Object)
    return sampleTexture(*t.image, b.sampler, b.transform.apply(Vec2(p.objectPosition)), {});
  if (b.transform.identity()) return sampleTexture(*t.image, b.sampler, p.uv, p.duv);
  return sampleTexture(*t.image, b.sampler, b.transform.apply(p.uv), {b.transform.linear(p.duv.dx), b.transform.linear(p.duv.dy)});
}

}  // namespace glint
