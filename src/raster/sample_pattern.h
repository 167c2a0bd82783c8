// The multisample positions of render.msaa: Direct3D's standard sample patterns, which Vulkan's
// "standard sample locations" repeat (D3D11_STANDARD_MULTISAMPLE_PATTERN; VkPhysicalDeviceLimits::
// standardSampleLocations). They are given on a 1/16-pixel grid from the pixel centre, so they
// are exact in the rasterizer's 1/256-pixel fixed point, and each pattern's mean is the centre:
// a pixel one primitive covers entirely is shaded where a single-sample render shades it.
#pragma once
#include <array>
#include <cstdint>

#include "raster/fixed_point.h"

namespace glint {

struct SamplePattern {
  static constexpr int kMaxSamples = 8;
  int count = 1;
  std::array<SampleOffset, kMaxSamples> at{};  // the first `count` are used
  // The offsets' range on either axis (Viewport::sampleMin/Max).
  int32_t minOffset() const;
  int32_t maxOffset() const;
};

// Whether `count` samples per pixel has a standard pattern (1, 2, 4 or 8).
bool hasStandardSamplePattern(int count);
// The standard pattern of `count` samples (1: the centre). Requires hasStandardSamplePattern(count).
SamplePattern standardSamplePattern(int count);

}  // namespace glint
