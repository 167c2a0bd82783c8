#include "texture/texture_image.h"

#include <Imath/half.h>
#include <xmmintrin.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "core/step_code.h"
#include "texture/halve_u8_row.h"

namespace glint {


float srgbToLinear(float v) {
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

float linearToSrgb(float v) {
  v = std::clamp(v, 0.0f, 1.0f);
  return v <= 0.0031308f ? v * 12.92f : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

namespace {

// 8-bit decoding tables, built once (immutable after construction).
struct U8Tables {
  std::array<float, 256> linear, srgb;
  U8Tables() {
    for (int i = 0; i < 256; ++i) {
      linear[i] = float(i) / 255.0f;
      srgb[i] = srgbToLinear(float(i) / 255.0f);
    }
  }
};
const U8Tables& u8Tables() {
  static const U8Tables tables;
  return tables;
}

int fullChainLevels(int w, int h) {
  int levels = 1;
  for (int s = std::max(w, h); s > 1; s >>= 1) ++levels;
  return levels;
}

// Box-filter weights for halving n texels to max(1, n/2): each output texel averages the source
// interval it covers exactly, so an odd size uses three taps (2i, 2i+1, 2i+2) with weights
// ((n'−i)/n, n'/n, (i+1)/n) — the polyphase box of non-power-of-two mipmapping. n = 1 keeps 1.
struct Taps {
  int first;
  int count;
  float w[3];
};
Taps halveTaps(int n, int i) {
  if (n == 1) return {0, 1, {1.0f, 0.0f, 0.0f}};
  if (n % 2 == 0) return {2 * i, 2, {0.5f, 0.5f, 0.0f}};
  const int half = n / 2;
  const float inv = 1.0f / float(n);
  return {2 * i, 3, {float(half - i) * inv, float(half) * inv, float(i + 1) * inv}};
}

}  // namespace

TextureImage::TextureImage(std::string name, int width, int height, int channels, TexelFormat format, ColorSpace space,
                           std::vector<uint8_t> bytes)
    : name_(std::move(name)), channels_(channels), format_(format), space_(space), levelCount_(fullChainLevels(width, height)) {
  // All levels exist from the start (empty above 0) so that building the pyramid never moves
  // level 0, which other threads may be reading meanwhile.
  if (uint64_t(std::max(width, 1)) * uint64_t(std::max(height, 1)) > (uint64_t(1) << 32))
    throw std::invalid_argument("TextureImage: a level holds at most 2^32 texels (quads() numbers them in 32 bits)");
  levels_.resize(size_t(levelCount_));
  levels_[0].width = width;
  levels_[0].height = height;
  levels_[0].bytes = std::move(bytes);
}

TextureImage::TextureImage(std::string name, int channels, TexelFormat format, ColorSpace space, std::vector<MipLevel> levels)
    : name_(std::move(name)), channels_(channels), format_(format), space_(space),
      levelCount_(fullChainLevels(levels.at(0).width, levels.at(0).height)), levels_(std::move(levels)) {
  if (uint64_t(levels_[0].width) * uint64_t(levels_[0].height) > (uint64_t(1) << 32))
    throw std::invalid_argument("TextureImage: a level holds at most 2^32 texels (quads() numbers them in 32 bits)");
  if (int(levels_.size()) != levelCount_) throw std::invalid_argument("TextureImage: a pyramid needs the full chain of levels");
  for (int k = 1; k < levelCount_; ++k)
    if (levels_[size_t(k)].width != std::max(1, levels_[size_t(k - 1)].width / 2) || levels_[size_t(k)].height != std::max(1, levels_[size_t(k - 1)].height / 2))
      throw std::invalid_argument("TextureImage: level sizes must halve as OpenGL's chain");
  std::call_once(mipOnce_, [] {});
  built_.store(true);
}

const MipLevel& TextureImage::level(int k) const {
  if (k > 0 && !built_.load(std::memory_order_acquire)) std::call_once(mipOnce_, [this] { buildMips(); });
  return levels_[static_cast<size_t>(std::clamp(k, 0, levelCount_ - 1))];
}

namespace {

// One texel of `format` at `p` as linear RGBA (texel()'s expansion of 1, 2 and 3 channels).
// Inlined into quad()'s specialisations, where the channel count is a constant too.
// Channel c of the texel at p, linear: 8-bit colour through `colour` (the sRGB or the linear
// table), 8-bit alpha through `linear`, half and float as stored.
template <TexelFormat Format>
[[gnu::always_inline]] inline float texelChannel(const uint8_t* p, int c, bool alpha, const float* colour, const float* linear) {
  if constexpr (Format == TexelFormat::U8) {
    return alpha ? linear[p[c]] : colour[p[c]];
  } else if constexpr (Format == TexelFormat::Half) {
    uint16_t bits;
    std::memcpy(&bits, p + 2 * c, 2);
    Imath::half h;
    h.setBits(bits);
    return float(h);
  } else {
    float v;
    std::memcpy(&v, p + 4 * c, 4);
    return v;
  }
}

template <TexelFormat Format>
[[gnu::always_inline]] inline Vec4 decodeTexel(const uint8_t* p, int channels, const U8Tables& t, ColorSpace space) {
  float v[4] = {0.0f, 0.0f, 0.0f, 1.0f};
  const float* colour = space == ColorSpace::Srgb ? t.srgb.data() : t.linear.data();
  for (int c = 0; c < channels; ++c) v[c] = texelChannel<Format>(p, c, isAlphaChannel(channels, c), colour, t.linear.data());
  switch (channels) {
    case 1: return Vec4(v[0], v[0], v[0], 1.0f);
    case 2: return Vec4(v[0], v[0], v[0], v[1]);
    case 3: return Vec4(v[0], v[1], v[2], 1.0f);
    default: return Vec4(v[0], v[1], v[2], v[3]);
  }
}

template <TexelFormat Format, int channels>
void decodeQuad(const MipLevel& level, ColorSpace space, int x0, int x1, int y0, int y1, Vec4 out[4]) {
  const size_t stride = size_t(channels) * texelBytes(Format);
  const uint8_t* row0 = level.bytes.data() + size_t(y0) * size_t(level.width) * stride;
  const uint8_t* row1 = level.bytes.data() + size_t(y1) * size_t(level.width) * stride;
  const U8Tables& t = u8Tables();
  out[0] = decodeTexel<Format>(row0 + size_t(x0) * stride, channels, t, space);
  out[1] = decodeTexel<Format>(row0 + size_t(x1) * stride, channels, t, space);
  out[2] = decodeTexel<Format>(row1 + size_t(x0) * stride, channels, t, space);
  out[3] = decodeTexel<Format>(row1 + size_t(x1) * stride, channels, t, space);
}

}  // namespace

Vec4 TextureImage::texel(const MipLevel& level, int x, int y) const {
  const size_t base = (size_t(y) * size_t(level.width) + size_t(x)) * size_t(channels_);
  switch (format_) {
    case TexelFormat::U8: return decodeTexel<TexelFormat::U8>(level.bytes.data() + base, channels_, u8Tables(), space_);
    case TexelFormat::Half: return decodeTexel<TexelFormat::Half>(level.bytes.data() + base * 2, channels_, u8Tables(), space_);
    case TexelFormat::Float: return decodeTexel<TexelFormat::Float>(level.bytes.data() + base * 4, channels_, u8Tables(), space_);
  }
  return Vec4(0.0f, 0.0f, 0.0f, 1.0f);
}

namespace {
template <TexelFormat Format>
void decodeQuadOf(const MipLevel& level, int channels, ColorSpace space, int x0, int x1, int y0, int y1, Vec4 out[4]) {
  switch (channels) {
    case 1: return decodeQuad<Format, 1>(level, space, x0, x1, y0, y1, out);
    case 2: return decodeQuad<Format, 2>(level, space, x0, x1, y0, y1, out);
    case 3: return decodeQuad<Format, 3>(level, space, x0, x1, y0, y1, out);
    default: return decodeQuad<Format, 4>(level, space, x0, x1, y0, y1, out);
  }
}
}  // namespace

void TextureImage::quad(const MipLevel& level, int x0, int x1, int y0, int y1, Vec4 out[4]) const {
  switch (format_) {
    case TexelFormat::U8: return decodeQuadOf<TexelFormat::U8>(level, channels_, space_, x0, x1, y0, y1, out);
    case TexelFormat::Half: return decodeQuadOf<TexelFormat::Half>(level, channels_, space_, x0, x1, y0, y1, out);
    case TexelFormat::Float: return decodeQuadOf<TexelFormat::Float>(level, channels_, space_, x0, x1, y0, y1, out);
  }
}

namespace {
// A float RGB or RGBA texel as one SSE register, (r, g, b, a) or (r, g, b, 0): an RGB texel is 12
// bytes, loaded as 8 + 4 so that the load never reads past the level's last texel.
template <int channels>
[[gnu::always_inline]] inline __m128 loadFloatTexel(const uint8_t* p) {
  if constexpr (channels == 4) return _mm_loadu_ps(reinterpret_cast<const float*>(p));
  const __m128 rg = _mm_castpd_ps(_mm_load_sd(reinterpret_cast<const double*>(p)));
  return _mm_movelh_ps(rg, _mm_load_ss(reinterpret_cast<const float*>(p + 8)));
}

// Float RGB(A) texels of four lanes at a time into the channel lanes: four loads and a 4 × 4
// transpose (six shuffles) instead of three or four loads and four stores per lane. The scalar
// loop stores each channel of each lane alone, and those stores were the fetch's cost (a 3-channel
// texture: 3.5 → 2.2 ns per lane's quad in isolation). Returns the lanes done (a multiple of 4).
template <int channels>
int floatQuadsByFour(int n, const uint8_t* const* base, const uint32_t* at, float* r, float* g, float* b, float* a) {
  constexpr size_t stride = size_t(channels) * 4;
  int k = 0;
  for (; k + 4 <= n; k += 4) {
    const __m128 t0 = loadFloatTexel<channels>(base[k] + size_t(at[k]) * stride);
    const __m128 t1 = loadFloatTexel<channels>(base[k + 1] + size_t(at[k + 1]) * stride);
    const __m128 t2 = loadFloatTexel<channels>(base[k + 2] + size_t(at[k + 2]) * stride);
    const __m128 t3 = loadFloatTexel<channels>(base[k + 3] + size_t(at[k + 3]) * stride);
    const __m128 rg01 = _mm_unpacklo_ps(t0, t1), rg23 = _mm_unpacklo_ps(t2, t3);  // r0 r1 g0 g1, r2 r3 g2 g3
    const __m128 ba01 = _mm_unpackhi_ps(t0, t1), ba23 = _mm_unpackhi_ps(t2, t3);  // b0 b1 a0 a1, b2 b3 a2 a3
    _mm_storeu_ps(r + k, _mm_movelh_ps(rg01, rg23));
    _mm_storeu_ps(g + k, _mm_movehl_ps(rg23, rg01));
    _mm_storeu_ps(b + k, _mm_movelh_ps(ba01, ba23));
    _mm_storeu_ps(a + k, channels == 4 ? _mm_movehl_ps(ba23, ba01) : _mm_set1_ps(1.0f));
  }
  return k;
}

// The lanes' texels straight into the output lanes (decodeTexel's expansion of 1–3 channels),
// one texel of the quad at a time: no per-texel Vec4 on the stack to store and reload.
template <TexelFormat Format, int channels>
void decodeQuads(int n, const uint8_t* const* base, ColorSpace space, const uint32_t (&at)[4][kMaxTextureLanes],
                 float (&out)[4][4][kMaxTextureLanes]) {
  constexpr size_t stride = size_t(channels) * texelBytes(Format);
  const U8Tables& t = u8Tables();
  const float* colour = space == ColorSpace::Srgb ? t.srgb.data() : t.linear.data();
  for (int q = 0; q < 4; ++q) {
    float* r = out[q][0];
    float* g = out[q][1];
    float* b = out[q][2];
    float* a = out[q][3];
    int k = 0;
    if constexpr (Format == TexelFormat::Float && channels >= 3) k = floatQuadsByFour<channels>(n, base, at[q], r, g, b, a);
    for (; k < n; ++k) {
      const uint8_t* p = base[k] + size_t(at[q][k]) * stride;
      const float v0 = texelChannel<Format>(p, 0, false, colour, t.linear.data());
      if constexpr (channels == 1) {
        r[k] = v0; g[k] = v0; b[k] = v0; a[k] = 1.0f;
      } else if constexpr (channels == 2) {
        r[k] = v0; g[k] = v0; b[k] = v0; a[k] = texelChannel<Format>(p, 1, true, colour, t.linear.data());
      } else {
        r[k] = v0;
        g[k] = texelChannel<Format>(p, 1, false, colour, t.linear.data());
        b[k] = texelChannel<Format>(p, 2, false, colour, t.linear.data());
        a[k] = channels == 4 ? texelChannel<Format>(p, 3, true, colour, t.linear.data()) : 1.0f;
      }
    }
  }
}

template <TexelFormat Format>
void decodeQuadsOf(int n, const uint8_t* const* base, int channels, ColorSpace space, const uint32_t (&at)[4][kMaxTextureLanes],
                   float (&out)[4][4][kMaxTextureLanes]) {
  switch (channels) {
    case 1: return decodeQuads<Format, 1>(n, base, space, at, out);
    case 2: return decodeQuads<Format, 2>(n, base, space, at, out);
    case 3: return decodeQuads<Format, 3>(n, base, space, at, out);
    default: return decodeQuads<Format, 4>(n, base, space, at, out);
  }
}
}  // namespace

void TextureImage::quads(int n, const uint8_t* const* base, const uint32_t (&at)[4][kMaxTextureLanes],
                         float (&out)[4][4][kMaxTextureLanes]) const {
  switch (format_) {
    case TexelFormat::U8: return decodeQuadsOf<TexelFormat::U8>(n, base, channels_, space_, at, out);
    case TexelFormat::Half: return decodeQuadsOf<TexelFormat::Half>(n, base, channels_, space_, at, out);
    case TexelFormat::Float: return decodeQuadsOf<TexelFormat::Float>(n, base, channels_, space_, at, out);
  }
}

namespace {

// The 8-bit code of linear value v in sRGB, lround(linearToSrgb(v) · 255), without its pow: from
// a table of the curve's steps (core/step_code). The code never falls as v rises (checked offline
// over every float in [0, 1]; the curve clamps outside). The steps are found once, by bisection
// over the bits of [0, 1] through the curve itself, so they are its own, whatever libm's pow
// rounds. (A binary search of the 255 steps per channel was about a quarter of a real asset's
// render, its mip pyramids': docs/PERFORMANCE.md.)
class SrgbEncoder {
 public:
  SrgbEncoder() {
    std::array<uint32_t, 255> step;
    for (int c = 1; c <= 255; ++c) {
      uint32_t lo = 0, hi = kOne;  // code(1) = 255 ≥ c; the least bits whose code reaches c
      while (lo < hi) {
        const uint32_t mid = lo + (hi - lo) / 2;
        if (direct(std::bit_cast<float>(mid)) >= c) hi = mid;
        else lo = mid + 1;
      }
      step[size_t(c - 1)] = lo;
    }
    fits_ = table_.build(step, kOne);  // they do: distinct, and at least 2^16 bits apart below 1
  }
  // As direct(v) for every float: NaN and negatives give 0 (lround of NaN is out of range, and
  // its cast to 8 bits 0 on this ABI: direct() is what the tests compare with); past 1, 255.
  uint8_t code(float v) const {
    if (!(v > 0.0f)) return 0;
    if (!fits_) return static_cast<uint8_t>(direct(v));
    return static_cast<uint8_t>(stepCode(table_.bucket.data(), table_.shift, std::min(std::bit_cast<uint32_t>(v), kOne)));
  }
  static int direct(float v) { return static_cast<uint8_t>(std::lround(linearToSrgb(v) * 255.0f)); }
  bool fromSteps() const { return fits_; }
  const StepCode* steps() const { return fits_ ? &table_ : nullptr; }

 private:
  static constexpr uint32_t kOne = std::bit_cast<uint32_t>(1.0f);
  StepCode table_;
  bool fits_ = false;
};

const SrgbEncoder& srgbEncoder() {
  static const SrgbEncoder encoder;  // immutable once built
  return encoder;
}

// static_cast<uint8_t>(std::lround(x)) for x = clamp(v, 0, 1) · 255 without the libm call:
// x − ⌊x⌋ is exact below 256, so the half-way test is lround's (halves away from zero); NaN,
// which the clamp passes through, gives 0 as the cast of lround's out-of-range result does.
inline uint8_t roundedByte(float x) {
  if (!(x >= 0.0f)) return 0;
  const float whole = std::floor(x);
  return static_cast<uint8_t>(int(whole) + (x - whole >= 0.5f ? 1 : 0));
}

// A linear RGBA value stored as a texel of `Format` with `channels` (1: R; 2: R and A; 3: RGB;
// 4: RGBA): 8-bit sRGB colour channels encoded, 8-bit alpha and linear channels clamped to
// [0, 1] and rounded, half rounded to nearest even, float as it is.
template <TexelFormat Format, int channels>
[[gnu::always_inline]] inline void encodeTexel(uint8_t* p, const Vec4& linear, ColorSpace space, const SrgbEncoder& srgb) {
  float v[4];
  if constexpr (channels == 1) {
    v[0] = linear.x;
  } else if constexpr (channels == 2) {
    v[0] = linear.x; v[1] = linear.w;
  } else {
    v[0] = linear.x; v[1] = linear.y; v[2] = linear.z; v[3] = linear.w;
  }
  for (int c = 0; c < channels; ++c) {
    const bool alpha = isAlphaChannel(channels, c);
    if constexpr (Format == TexelFormat::U8) {
      p[c] = (space == ColorSpace::Srgb && !alpha) ? srgb.code(v[c]) : roundedByte(std::clamp(v[c], 0.0f, 1.0f) * 255.0f);
    } else if constexpr (Format == TexelFormat::Half) {
      const uint16_t bits = Imath::half(v[c]).bits();
      std::memcpy(p + 2 * c, &bits, 2);
    } else {
      std::memcpy(p + 4 * c, &v[c], 4);
    }
  }
}

// Rows y0..y1 of `dst`, the level below `src`: the separable box filter of halveTaps in linear
// space, each texel summed in the same order as ever (rows of taps, then columns).
template <TexelFormat Format, int channels>
void halveRows(const MipLevel& src, MipLevel& dst, ColorSpace space, const std::vector<Taps>& columns, int y0, int y1) {
  constexpr size_t stride = size_t(channels) * texelBytes(Format);
  const U8Tables& t = u8Tables();
  const SrgbEncoder& srgb = srgbEncoder();
  // Both sizes even (most textures): every texel averages a 2×2 block with weights 0.5 · 0.5, the
  // general loop's operations written out for the compiler.
  const bool even = src.width % 2 == 0 && src.height % 2 == 0;
  for (int y = y0; y < y1; ++y) {
    uint8_t* out = dst.bytes.data() + size_t(y) * size_t(dst.width) * stride;
    if (even) {
      const uint8_t* row0 = src.bytes.data() + size_t(2 * y) * size_t(src.width) * stride;
      const uint8_t* row1 = row0 + size_t(src.width) * stride;
      if constexpr (Format == TexelFormat::U8)
        if (space != ColorSpace::Srgb || srgb.steps()) {
          halveU8Row(row0, row1, dst.width, channels, space == ColorSpace::Srgb, {t.srgb.data(), srgb.steps()}, out);
          continue;
        }
      constexpr float w = 0.5f * 0.5f;
      for (int x = 0; x < dst.width; ++x) {
        const size_t at = size_t(2 * x) * stride;
        Vec4 sum(0.0f);
        sum += w * decodeTexel<Format>(row0 + at, channels, t, space);
        sum += w * decodeTexel<Format>(row0 + at + stride, channels, t, space);
        sum += w * decodeTexel<Format>(row1 + at, channels, t, space);
        sum += w * decodeTexel<Format>(row1 + at + stride, channels, t, space);
        encodeTexel<Format, channels>(out + size_t(x) * stride, sum, space, srgb);
      }
      continue;
    }
    const Taps ty = halveTaps(src.height, y);
    for (int x = 0; x < dst.width; ++x) {
      const Taps& tx = columns[size_t(x)];
      Vec4 sum(0.0f);
      for (int j = 0; j < ty.count; ++j) {
        const uint8_t* row = src.bytes.data() + size_t(ty.first + j) * size_t(src.width) * stride;
        for (int i = 0; i < tx.count; ++i)
          sum += (ty.w[j] * tx.w[i]) * decodeTexel<Format>(row + size_t(tx.first + i) * stride, channels, t, space);
      }
      encodeTexel<Format, channels>(out + size_t(x) * stride, sum, space, srgb);
    }
  }
}

template <TexelFormat Format>
void halveRowsOf(int channels, const MipLevel& src, MipLevel& dst, ColorSpace space, const std::vector<Taps>& columns, int y0, int y1) {
  switch (channels) {
    case 1: return halveRows<Format, 1>(src, dst, space, columns, y0, y1);
    case 2: return halveRows<Format, 2>(src, dst, space, columns, y0, y1);
    case 3: return halveRows<Format, 3>(src, dst, space, columns, y0, y1);
    default: return halveRows<Format, 4>(src, dst, space, columns, y0, y1);
  }
}

}  // namespace

void TextureImage::buildMips() const {
  // Level by level from the one above (in place: the vector of levels was sized by the
  // constructor), each level's rows in parallel. Isolated: while this thread waits for its rows
  // it must not pick up a tile that asks for this pyramid (level() would wait on itself).
  tbb::this_task_arena::isolate([&] {
    for (int k = 1; k < levelCount_; ++k) {
      const MipLevel& src = levels_[size_t(k - 1)];
      MipLevel& dst = levels_[size_t(k)];
      dst.width = std::max(1, src.width / 2);
      dst.height = std::max(1, src.height / 2);
      dst.bytes.assign(size_t(dst.width) * size_t(dst.height) * size_t(channels_) * texelBytes(format_), 0);
      std::vector<Taps> columns(size_t(dst.width));
      for (int x = 0; x < dst.width; ++x) columns[size_t(x)] = halveTaps(src.width, x);
      const int grain = std::max(1, 16384 / dst.width);  // about 16 k texels per task
      tbb::parallel_for(tbb::blocked_range<int>(0, dst.height, grain), [&](const tbb::blocked_range<int>& r) {
        switch (format_) {
          case TexelFormat::U8: return halveRowsOf<TexelFormat::U8>(channels_, src, dst, space_, columns, r.begin(), r.end());
          case TexelFormat::Half: return halveRowsOf<TexelFormat::Half>(channels_, src, dst, space_, columns, r.begin(), r.end());
          case TexelFormat::Float: return halveRowsOf<TexelFormat::Float>(channels_, src, dst, space_, columns, r.begin(), r.end());
        }
      });
    }
  });
  built_.store(true, std::memory_order_release);
}

int srgbCodeOfLinear(float v) { return srgbEncoder().code(v); }
int srgbCodeOfLinearDirect(float v) { return SrgbEncoder::direct(v); }
bool srgbCodesFromSteps() { return srgbEncoder().fromSteps(); }

size_t TextureImage::bytes() const {
  size_t n = levels_[0].bytes.size();
  if (mipsBuilt())
    for (size_t k = 1; k < levels_.size(); ++k) n += levels_[k].bytes.size();
  return n;
}

}  // namespace glint
