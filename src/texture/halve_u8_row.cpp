#include "texture/halve_u8_row.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>

#include "core/lanes.h"
#include "texture/texture_image.h"

namespace glint {

namespace {

// Texels of the destination row per block: the block's lanes live in small stack arrays.
constexpr int kBlockTexels = 64;
constexpr size_t kDestinationBytes = size_t(kBlockTexels) * 4;  // of a block, 4 channels
constexpr uint32_t kOneBits = std::bit_cast<uint32_t>(1.0f);

// roundedByte(clamp(v, 0, 1) · 255): int(x) is ⌊x⌋ for 0 ≤ x, and x − ⌊x⌋ exact below 256.
inline uint32_t linearCode(float v) {
  const float x = pick(v < 0.0f, 0.0f, pick(1.0f < v, 1.0f, v)) * 255.0f;  // std::clamp's order
  const int whole = int(x);
  return uint32_t(whole + int(x - float(whole) >= 0.5f));
}

// The linear values of n texels' bytes: sRGB colour through the table, the rest byte / 255
// (float(i) / 255.0f, the linear table's own value: one correctly rounded division either way).
// Channels are template constants so that which is which is known per channel (no blend) and
// GCC vectorises the texel loop over whole groups of channels. Templates inlined into the clones
// stamped out below: Clang does not take target_clones on a template.
template <int Channels, bool Srgb>
[[gnu::always_inline]] inline void decodeTexels(const uint8_t* __restrict bytes, size_t texels, const float* __restrict srgbToLinear, float* __restrict out) {
  for (size_t x = 0; x < texels; ++x)
    for (int c = 0; c < Channels; ++c) {
      const uint32_t byte = bytes[x * Channels + c];  // a 32-bit index: GCC gathers with no narrower one
      out[x * Channels + c] = (Srgb && !isAlphaChannel(Channels, c)) ? srgbToLinear[byte] : float(byte) / 255.0f;
    }
}

// n destination texels, each the 2×2 box of source texels 2x and 2x + 1 in rows l0 and l1, summed
// in the general loop's order (row 0 left, right, row 1 left, right, from 0), and encoded: sRGB
// colour by the steps' code (v ≤ 1 here, the table's top; SrgbEncoder's 0 for v ≤ 0 needs no
// test, as v ≥ +0, a sum of non-negative values, and +0 is below code 1's step), the rest rounded.
template <int Channels, bool Srgb>
[[gnu::always_inline]] inline void boxTexels(const float* __restrict l0, const float* __restrict l1, size_t texels, const uint32_t* __restrict bucket,
                                             uint32_t shift, uint8_t* __restrict out) {
  constexpr float w = 0.5f * 0.5f;
  for (size_t x = 0; x < texels; ++x)
    for (int c = 0; c < Channels; ++c) {
      const size_t i = 2 * x * Channels + size_t(c);
      const float v = ((w * l0[i] + w * l0[i + Channels]) + w * l1[i]) + w * l1[i + Channels];
      const uint32_t code = (Srgb && !isAlphaChannel(Channels, c)) ? stepCode(bucket, shift, std::min(std::bit_cast<uint32_t>(v), kOneBits)) : linearCode(v);
      out[x * Channels + size_t(c)] = static_cast<uint8_t>(code);
    }
}

// One pair of lane loops per channel count and colour space, each built for every ISA.
using DecodeLanes = void (*)(const uint8_t*, size_t, const float*, float*);
using BoxLanes = void (*)(const float*, const float*, size_t, const uint32_t*, uint32_t, uint8_t*);
#define GLINT_HALVE_LANES(name, channels, srgb)                                                                                              \
  GLINT_LANE_CLONES void decode##name(const uint8_t* __restrict bytes, size_t texels, const float* __restrict table, float* __restrict out) { \
    decodeTexels<channels, srgb>(bytes, texels, table, out);                                                                                \
  }                                                                                                                                          \
  GLINT_LANE_CLONES void box##name(const float* __restrict l0, const float* __restrict l1, size_t texels, const uint32_t* __restrict bucket,  \
                                   uint32_t shift, uint8_t* __restrict out) {                                                               \
    boxTexels<channels, srgb>(l0, l1, texels, bucket, shift, out);                                                                          \
  }
GLINT_HALVE_LANES(GreyLinear, 1, false)
GLINT_HALVE_LANES(GreySrgb, 1, true)
GLINT_HALVE_LANES(GreyAlphaLinear, 2, false)
GLINT_HALVE_LANES(GreyAlphaSrgb, 2, true)
GLINT_HALVE_LANES(RgbLinear, 3, false)
GLINT_HALVE_LANES(RgbSrgb, 3, true)
GLINT_HALVE_LANES(RgbaLinear, 4, false)
GLINT_HALVE_LANES(RgbaSrgb, 4, true)
#undef GLINT_HALVE_LANES

}  // namespace

void halveU8Row(const uint8_t* row0, const uint8_t* row1, int width, int channels, bool srgb, const HalveU8Codes& codes, uint8_t* dst) {
  static const DecodeLanes kDecode[4][2] = {{decodeGreyLinear, decodeGreySrgb}, {decodeGreyAlphaLinear, decodeGreyAlphaSrgb},
                                                {decodeRgbLinear, decodeRgbSrgb}, {decodeRgbaLinear, decodeRgbaSrgb}};
  static const BoxLanes kBox[4][2] = {{boxGreyLinear, boxGreySrgb}, {boxGreyAlphaLinear, boxGreyAlphaSrgb}, {boxRgbLinear, boxRgbSrgb}, {boxRgbaLinear, boxRgbaSrgb}};
  const size_t ch = size_t(std::clamp(channels, 1, 4));
  const DecodeLanes decode = kDecode[ch - 1][srgb];
  const BoxLanes box = kBox[ch - 1][srgb];
  std::array<float, 2 * kDestinationBytes> l0, l1;
  const uint32_t* bucket = srgb ? codes.srgbSteps->bucket.data() : nullptr;
  const uint32_t shift = srgb ? codes.srgbSteps->shift : 0;
  for (int x0 = 0; x0 < width; x0 += kBlockTexels) {
    const size_t texels = size_t(std::min(kBlockTexels, width - x0));
    const size_t at = 2 * size_t(x0) * ch;
    decode(row0 + at, 2 * texels, codes.srgbToLinear, l0.data());
    decode(row1 + at, 2 * texels, codes.srgbToLinear, l1.data());
    box(l0.data(), l1.data(), texels, bucket, shift, dst + size_t(x0) * ch);
  }
}

}  // namespace glint
