// An image texture in memory: the base level as loaded (8-bit, half or float texels, 1–4
// channels, kept compact) and a mip pyramid built lazily, the first time a mip filter needs it.
//
// Texel (0, 0) is the first texel of the image's first row, which is UV (0, 0) — glTF's
// convention (the image's top-left corner). Colour textures in sRGB are stored encoded and
// decoded to linear when a texel is fetched; mip levels are filtered in linear space.
#pragma once
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "core/math.h"

namespace glint {

enum class TexelFormat : uint8_t { U8, Half, Float };

// Bytes per texel channel: 1, 2 or 4.
constexpr size_t texelBytes(TexelFormat f) { return f == TexelFormat::U8 ? 1 : f == TexelFormat::Half ? 2 : 4; }
enum class ColorSpace : uint8_t { Linear, Srgb };
// Whether channel c of a texel of `channels` is alpha (channel 3 of four, 1 of grey + alpha):
// alpha is linear in every colour space, so 8-bit alpha is never sRGB-coded.
constexpr bool isAlphaChannel(int channels, int c) { return c == 3 || (channels == 2 && c == 1); }

// The most lookups TextureImage::quads and sampleTextureLanes take at once (a shade batch).
constexpr int kMaxTextureLanes = 64;

struct MipLevel {
  int width = 0, height = 0;
  std::vector<uint8_t> bytes;  // row-major, channels interleaved, in the image's TexelFormat
};

class TextureImage {
 public:
  // `bytes` holds width·height·channels texels of `format`.
  TextureImage(std::string name, int width, int height, int channels, TexelFormat format, ColorSpace space,
               std::vector<uint8_t> bytes);
  // A complete pyramid given level by level (a pre-filtered file, or a test's own levels):
  // sizes must follow the OpenGL chain; nothing is built.
  TextureImage(std::string name, int channels, TexelFormat format, ColorSpace space, std::vector<MipLevel> levels);
  TextureImage(const TextureImage&) = delete;
  TextureImage& operator=(const TextureImage&) = delete;

  const std::string& name() const { return name_; }
  int width() const { return levels_[0].width; }
  int height() const { return levels_[0].height; }
  int channels() const { return channels_; }
  TexelFormat format() const { return format_; }
  ColorSpace colorSpace() const { return space_; }

  // Levels of the full chain: 1 + floor(log2(max(width, height))), level k of size
  // max(1, floor(w / 2^k)) × max(1, floor(h / 2^k)) as OpenGL defines it.
  int levelCount() const { return levelCount_; }
  // Level 0 is always there; asking for any other builds the whole pyramid once (thread-safe).
  const MipLevel& level(int k) const;
  bool mipsBuilt() const { return built_.load(std::memory_order_acquire); }

  // Linear RGBA of texel (x, y) of a level, both in range. 1 channel → (v, v, v, 1),
  // 2 → (v, v, v, a), 3 → (r, g, b, 1).
  Vec4 texel(const MipLevel& level, int x, int y) const;
  // The 2×2 texels (x0, y0), (x1, y0), (x0, y1), (x1, y1) of a bilinear footprint, as four
  // texel() calls give them, with the format dispatched once.
  void quad(const MipLevel& level, int x0, int x1, int y0, int y1, Vec4 out[4]) const;

  // quad() for n ≤ kMaxTextureLanes lookups at once: lane k's texel t is texel number
  // at[t][k] (y·width + x) of the level whose first byte is base[k]. The format and channel
  // count are dispatched once; out[t][c][k] is channel c (RGBA) of that texel. The caller
  // computes the numbers in 32 bits (vector loops): a level holds at most 2^32 texels (the
  // constructors check it).
  void quads(int n, const uint8_t* const* base, const uint32_t (&at)[4][kMaxTextureLanes],
             float (&out)[4][4][kMaxTextureLanes]) const;

  size_t bytes() const;  // memory held, all built levels

  // The environment-map layout the file declares ("latlong", "cube", "sphere", "healpix"; "" for
  // none): OpenEXR's envmap attribute (OpenImageIO's "textureformat") or Glint's "glint:envmap".
  // Set by the loader before the image is shared.
  const std::string& declaredLayout() const { return declaredLayout_; }
  void setDeclaredLayout(std::string layout) { declaredLayout_ = std::move(layout); }

 private:
  void buildMips() const;

  std::string name_;
  int channels_;
  TexelFormat format_;
  ColorSpace space_;
  int levelCount_;
  mutable std::vector<MipLevel> levels_;  // sized once; [0] from the constructor, the rest filled by buildMips
  mutable std::once_flag mipOnce_;
  mutable std::atomic<bool> built_{false};
  std::string declaredLayout_;
};

// sRGB transfer functions (IEC 61966-2-1), exact piecewise form.
float srgbToLinear(float v);
float linearToSrgb(float v);
// The 8-bit sRGB code an 8-bit sRGB mip level stores for linear value v: from a table of the
// curve's steps, equal to srgbCodeOfLinearDirect(v) = lround(linearToSrgb(v) · 255) (0 for NaN).
int srgbCodeOfLinear(float v);
int srgbCodeOfLinearDirect(float v);
// Whether srgbCodeOfLinear reads the table (the curve's steps fit it) rather than the curve.
bool srgbCodesFromSteps();

}  // namespace glint
