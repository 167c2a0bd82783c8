// Size arithmetic on numbers that come from files (glTF offsets, strides and counts, image
// headers, sweep sizes): every sum and product is checked, so a hostile value cannot wrap around
// into a small, plausible size. A result that does not fit is nullopt; the caller reports it.
#pragma once
#include <cstdint>
#include <optional>

namespace glint {

inline std::optional<uint64_t> checkedAdd(uint64_t a, uint64_t b) {
  uint64_t r;
  if (__builtin_add_overflow(a, b, &r)) return std::nullopt;
  return r;
}

inline std::optional<uint64_t> checkedMul(uint64_t a, uint64_t b) {
  uint64_t r;
  if (__builtin_mul_overflow(a, b, &r)) return std::nullopt;
  return r;
}

// a + b, or a saturated maximum when it overflows (for totals compared against a limit).
inline uint64_t saturatingAdd(uint64_t a, uint64_t b) { return checkedAdd(a, b).value_or(UINT64_MAX); }
inline uint64_t saturatingMul(uint64_t a, uint64_t b) { return checkedMul(a, b).value_or(UINT64_MAX); }

}  // namespace glint
