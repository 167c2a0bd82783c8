// One row of a mip level built from an even-sized 8-bit level above it, lane by lane: each byte
// is the 2×2 box average of its channel in linear space (weights 0.5 · 0.5), encoded back to 8
// bits. The same bits as the mip builder's general loop (texture_image.cpp), which it replaces
// for this, the common case. Why: that loop decoded, summed and encoded one texel at a time and
// was the largest share of a real glTF asset's render (docs/PERFORMANCE.md).
#pragma once
#include <cstdint>

#include "core/step_code.h"

namespace glint {

struct HalveU8Codes {
  const float* srgbToLinear = nullptr;  // 256 entries: an sRGB byte's linear value
  const StepCode* srgbSteps = nullptr;  // the sRGB encoding's steps, top the bits of 1.0f
};

// dst row of `width` texels from source rows row0 and row1 (2 · width texels each) of `channels`
// (1: R; 2: R and A; 3: RGB; 4: RGBA). Colour channels are sRGB when `srgb` (then codes must hold
// both tables), else linear like alpha: byte / 255 decoded, clamp(v, 0, 1) · 255 rounded half
// away from zero encoded.
void halveU8Row(const uint8_t* row0, const uint8_t* row1, int width, int channels, bool srgb, const HalveU8Codes& codes, uint8_t* dst);

}  // namespace glint
