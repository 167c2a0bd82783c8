// Helpers for structure-of-arrays lane loops (the shade batch, lane-wise texture lookups) that
// GCC should turn into SIMD code.
#pragma once
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

// The ISA versions a lane loop is compiled in, picked at load time by the CPU (GCC's ifunc
// dispatch): AVX-512 (x86-64-v4: 16 float lanes and 32 vector registers), AVX2, and the portable
// baseline. All give the same bits: the loops do lane-wise IEEE operations only (no reductions
// reordered, and -ffp-contract=off forbids fusing a multiply and an add into an FMA).
#define GLINT_LANE_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))

namespace glint {

// `c ? a : b` for lane loops, as a bitwise blend: GCC if-converts and vectorises a loop of these,
// where several float `?:` (or any operation under a condition, which it may not speculate as it
// could trap) leave the loop scalar. Both sides are computed; the chosen one's bits are returned.
// (float, double or uint32_t: the same bits, as an integer of their width.)
template <class T>
  requires std::is_same_v<T, float> || std::is_same_v<T, double> || std::is_same_v<T, uint32_t>
inline T pick(bool c, T a, T b) {
  using Bits = std::conditional_t<sizeof(T) == 8, uint64_t, uint32_t>;
  const Bits m = Bits(0) - Bits(c);
  return std::bit_cast<T>((std::bit_cast<Bits>(a) & m) | (std::bit_cast<Bits>(b) & ~m));
}
// std::max(a, b), which is (a < b) ? b : a (and glm::max), as a pick.
inline float maxLane(float a, float b) { return pick(a < b, b, a); }
// std::isfinite(x) as a comparison that vectorises: |x| ≤ FLT_MAX is false for ±∞ and NaN.
// Combine several with `&` on bool variables (not `&&`, which may branch).
inline bool finiteLane(float x) { return std::abs(x) <= std::numeric_limits<float>::max(); }

}  // namespace glint
