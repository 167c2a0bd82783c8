// Fixed-point screen coordinates: 8 sub-pixel bits (1/256 pixel), as most GPUs use. Vertices
// are snapped once; every coverage decision after that is exact integer arithmetic, which is
// what makes shared edges watertight.
#pragma once
#include <cstdint>

namespace glint {

constexpr int kSubpixelBits = 8;
constexpr int64_t kSubpixelOne = int64_t(1) << kSubpixelBits;
constexpr int64_t kSubpixelHalf = kSubpixelOne / 2;

// Floor and ceiling of a / b for b > 0, exact for negative a.
inline int64_t floorDiv(int64_t a, int64_t b) { int64_t q = a / b; return (a % b != 0 && a < 0) ? q - 1 : q; }
inline int64_t ceilDiv(int64_t a, int64_t b) { int64_t q = a / b; return (a % b != 0 && a > 0) ? q + 1 : q; }

// The sample point of pixel p (its centre) in fixed point.
// std::llround (halfway cases away from zero) without the libm call the vertex stage paid per
// coordinate (3 % of set-up at 5 M triangles). Exact for |x| < 2^52: the truncation t is exact and
// so is x − t (Sterbenz). Callers pass finite values inside the guard band.
inline int64_t roundHalfAway(double x) {
  const int64_t t = static_cast<int64_t>(x);
  const double f = x - static_cast<double>(t);
  return t + (f >= 0.5 ? 1 : 0) - (f <= -0.5 ? 1 : 0);
}

inline int64_t sampleCoord(int p) { return int64_t(p) * kSubpixelOne + kSubpixelHalf; }

// Where a pixel's sample lies inside it, in 1/256 pixel from its top-left corner: the centre
// for single-sample passes, a standard multisample position otherwise (raster/sample_pattern.h).
struct SampleOffset {
  int32_t x = int32_t(kSubpixelHalf), y = int32_t(kSubpixelHalf);
  bool operator==(const SampleOffset&) const = default;
};
inline int64_t sampleCoord(int p, int32_t offset) { return int64_t(p) * kSubpixelOne + offset; }

}  // namespace glint
