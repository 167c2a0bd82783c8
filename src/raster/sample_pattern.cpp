#include "raster/sample_pattern.h"

#include <algorithm>
#include <cassert>

namespace glint {

namespace {
struct Sixteenths {
  int8_t x, y;
};
// D3D11_STANDARD_MULTISAMPLE_PATTERN, in 1/16 pixel from the centre, y down.
constexpr Sixteenths k2[] = {{4, 4}, {-4, -4}};
constexpr Sixteenths k4[] = {{-2, -6}, {6, -2}, {-6, 2}, {2, 6}};
constexpr Sixteenths k8[] = {{1, -3}, {-1, 3}, {5, 1}, {-3, -5}, {-5, 5}, {-7, -1}, {3, 7}, {7, -7}};
}  // namespace

bool hasStandardSamplePattern(int count) { return count == 1 || count == 2 || count == 4 || count == 8; }

SamplePattern standardSamplePattern(int count) {
  assert(hasStandardSamplePattern(count));
  SamplePattern p;
  p.count = count;
  const Sixteenths* table = count == 2 ? k2 : count == 4 ? k4 : k8;
  if (count == 1) return p;  // the centre
  for (int s = 0; s < count; ++s)
    p.at[size_t(s)] = SampleOffset{int32_t(kSubpixelHalf + 16 * table[s].x), int32_t(kSubpixelHalf + 16 * table[s].y)};
  return p;
}

int32_t SamplePattern::minOffset() const {
  int32_t m = at[0].x;
  for (int s = 0; s < count; ++s) m = std::min({m, at[size_t(s)].x, at[size_t(s)].y});
  return m;
}

int32_t SamplePattern::maxOffset() const {
  int32_t m = at[0].x;
  for (int s = 0; s < count; ++s) m = std::max({m, at[size_t(s)].x, at[size_t(s)].y});
  return m;
}

}  // namespace glint
