// Samples as an OpenEXR file stores them: finite values clamped to the type's range, NaN and ±Inf
// as 0, and half's bits rounded to nearest even. One definition for the EXR writer and for a film
// that keeps its colour in half (film.h: FilmPrecision::Half), so that both give the same bits.
#pragma once
#include <Imath/half.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace glint {

constexpr float kHalfMax = 65504.0f;  // half's largest finite value

// A sample as the file stores it: finite values clamped to ±limit, NaN and ±Inf as 0 (no input
// asks for them in an image). Comparisons, not std::clamp's branches, so that -0 stays -0 and the
// row loops vectorise.
inline float storableSample(float v, float limit) {
  const float clamped = v < -limit ? -limit : (limit < v ? limit : v);
  return std::fabs(v) <= std::numeric_limits<float>::max() ? clamped : 0.0f;
}

// One half sample's bits (Imath's conversion: IEEE 754's, as F16C's below).
inline uint16_t halfSample(float v) { return Imath::half(storableSample(v, kHalfMax)).bits(); }

// A half sample's value (exact: every half is a float).
inline float halfToFloat(uint16_t bits) { return imath_half_to_float(bits); }

// Floats to half bits (round to nearest even), with F16C where the CPU has it and allowF16c.
void floatsToHalf(const float* in, uint16_t* out, size_t n, bool allowF16c = true);
// halfSample of each of n floats, F16C eight at a time where the CPU has it: the same bits.
void halfSamples(const float* in, uint16_t* out, size_t n);

}  // namespace glint
