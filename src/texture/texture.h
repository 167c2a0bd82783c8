// A scene texture and the binding of one to a material term: what a material slot reads, and how.
#pragma once
#include <memory>
#include <string>

#include "texture/perlin.h"
#include "texture/sampler.h"
#include "texture/texture_image.h"

namespace glint {

enum class TextureKind : uint8_t { Image, Noise };

// Image textures come from files (OpenImageIO), checkerboards or baked noise; noise textures
// are evaluated on the fly at the shaded point: value = offset + gain · fractal(p), grey.
struct Texture {
  std::string name;
  TextureKind kind = TextureKind::Image;
  std::shared_ptr<const TextureImage> image;  // Image
  FractalNoise noise;                         // Noise
  float gain = 0.5f, offset = 0.5f;           // Noise
};

// Where a binding's coordinates come from: the mesh's TEXCOORD_0, or the object-space position
// (solid textures such as 3D noise).
enum class TexCoordSource : uint8_t { Uv, Object };

// KHR_texture_transform's affine map uv' = T · R · S · uv, with R = [cos r, sin r; −sin r, cos r]
// (a counter-clockwise rotation of the image in UV space). Derivatives go through the linear part.
struct UvTransform {
  Vec2 offset{0.0f};
  Vec2 scale{1.0f};
  float rotationRadians = 0.0f;

  bool identity() const { return offset == Vec2(0.0f) && scale == Vec2(1.0f) && rotationRadians == 0.0f; }
  Vec2 linear(Vec2 v) const {
    const float c = std::cos(rotationRadians), s = std::sin(rotationRadians);
    v *= scale;
    return Vec2(c * v.x + s * v.y, -s * v.x + c * v.y);
  }
  Vec2 apply(Vec2 uv) const { return linear(uv) + offset; }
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
  Vec3 objectPosition{0.0f};
};

inline Vec4 evaluateTexture(const Texture& t, const TextureBinding& b, const TexturePoint& p) {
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
