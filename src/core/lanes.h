// Helpers for structure-of-arrays lane loops (the shade batch, lane-wise texture lookups) that
// GCC should turn into SIMD code.
#pragma once
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

// The ISA versions a lane loop is compiled in, picked at load time by the CPU (GCC's ifunc
// dispatch): AVX-512 (x86-64-v4: 16 float lanes and 32 vector registers), AVX2, and the portable
// baseline. All give the same bits: the loops do lane-wise IEEE operations only (no reductions
// reordered, and -ffp-contract=off forbids fusing a multiply and an add into an FMA).
#define GLINT_LANE_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))

namespace glint {

// `c ? a : b` for lane loops, as a bitwise blend: GCC if-converts and vectorises a loop of these,
// where several float `?:` (or any operation under a condition, which it may not speculate as it
// could trap) leave the loop scalar. Both sides are computed; the chosen one's bits are returned.
inline float pick(bool c, float a, float b) {
  const uint32_t m = 0u - uint32_t(c);
  return std::bit_cast<float>((std::bit_cast<uint32_t>(a) & m) | (std::bit_cast<uint32_t>(b) & ~m));
}
// The same for doubles.
inline double pick(bool c, double a, double b) {
  const uint64_t m = 0u - uint64_t(c);
  return std::bit_cast<double>((std::bit_cast<uint64_t>(a) & m) | (std::bit_cast<uint64_t>(b) & ~m));
}
// std::max(a, b), which is (a < b) ? b : a (and glm::max), as a pick.
inline float maxLane(float a, float b) { return pick(a < b, b, a); }
// std::isfinite(x) as a comparison that vectorises: |x| ≤ FLT_MAX is false for ±∞ and NaN.
// Combine several with `&` on bool variables (not `&&`, which may branch).
inline bool finiteLane(float x) { return std::abs(x) <= std::numeric_limits<float>::max(); }

}  // namespace glint
