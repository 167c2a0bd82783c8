// Texture filtering: how a texture image is read at a UV with its screen-space derivatives.
//
// Filters, from cheapest to best (docs/TEXTURES.md has the formulas and measured errors):
//   nearest, bilinear          — level 0 only (OpenGL's GL_NEAREST, GL_LINEAR);
//   nearest_mip                — bilinear in the nearest mip level (GL_LINEAR_MIPMAP_NEAREST);
//   trilinear                  — bilinear in the two levels around λ, blended (GL_LINEAR_MIPMAP_LINEAR);
//   anisotropic                — up to max_anisotropy trilinear probes along the major axis of the
//                                pixel's footprint (EXT_texture_filter_anisotropic);
//   ewa                        — Heckbert's elliptical weighted average with a Gaussian, on the mip
//                                level where the ellipse's minor axis spans about one texel.
// The level of detail is the OpenGL/Vulkan one: λ = log2 ρ, ρ = max(|∂(u·w, v·h)/∂x|, |∂(u·w, v·h)/∂y|).
#pragma once
#include "core/math.h"
#include "texture/texture_image.h"

namespace glint {

enum class WrapMode : uint8_t { Repeat, Clamp, Mirror };
enum class FilterMode : uint8_t { Nearest, Bilinear, NearestMip, Trilinear, Anisotropic, Ewa };
// Whether the filter reads mip levels beyond level 0 (and so makes the pyramid be built).
inline bool readsMipLevels(FilterMode f) { return f != FilterMode::Nearest && f != FilterMode::Bilinear; }

struct SamplerSettings {
  FilterMode filter = FilterMode::Trilinear;
  WrapMode wrapU = WrapMode::Repeat;
  WrapMode wrapV = WrapMode::Repeat;
  int maxAnisotropy = 16;  // anisotropic and EWA: the largest major/minor ratio honoured
  float lodBias = 0.0f;
};

// Screen-space derivatives of the texture coordinates (per pixel).
struct UvDerivatives {
  Vec2 dx{0.0f};
  Vec2 dy{0.0f};
};

// Filtered linear RGBA at `uv`. Non-finite UVs read texel (0, 0); non-finite derivatives are
// treated as zero (the finest level).
Vec4 sampleTexture(const TextureImage& image, const SamplerSettings& s, Vec2 uv, const UvDerivatives& d = {});

// Up to kMaxTextureLanes lookups at once, structure of arrays: the shade batch's lanes.
struct alignas(64) TextureLanes {
  float u[kMaxTextureLanes], v[kMaxTextureLanes];
  float dudx[kMaxTextureLanes], dvdx[kMaxTextureLanes], dudy[kMaxTextureLanes], dvdy[kMaxTextureLanes];
};
struct alignas(64) TexelLanes {
  float r[kMaxTextureLanes], g[kMaxTextureLanes], b[kMaxTextureLanes], a[kMaxTextureLanes];
};

// n ≤ kMaxTextureLanes lookups: lane k is bit for bit sampleTexture(image, s, (u_k, v_k),
// {(dudx_k, dvdx_k), (dudy_k, dvdy_k)}). Bilinear, nearest_mip and trilinear run lane-wise (the
// texel gathers with one format dispatch, the arithmetic as vector loops); the other filters
// call sampleTexture per lane.
void sampleTextureLanes(const TextureImage& image, const SamplerSettings& s, int n, const TextureLanes& in, TexelLanes& out);

// The level of detail λ (before bias and clamping) for finite derivatives d on `image`.
float textureLod(const TextureImage& image, const UvDerivatives& d);

// Texel index after wrapping, for a level of size n. Exposed for tests.
int wrapTexel(int i, int n, WrapMode mode);

}  // namespace glint
