// A non-decreasing 8-bit code of a non-negative float (an 8-bit sRGB encoding, a display view's
// code) read from a table of its steps instead of computed with a pow per value. A non-negative
// float's bits order like its value, so the code of v is the number of steps at or below its
// bits. Buckets of 2^shift bits, narrow enough that each holds at most one step, cover every bits
// up to a top; each bucket is one 32-bit word, the code at its start and the offset in it where
// the code goes one up (2^shift: nowhere), so a lookup is one load, a compare and an add, and a
// lane loop reads its codes with one gather.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

namespace glint {

struct StepCode {
  uint32_t shift = 0;
  std::vector<uint32_t> bucket;  // code at the bucket's start | the step's offset in it << 8

  // From step[c − 1] (c = 1…255), the least bits whose code is ≥ c (anything above `top` if no
  // bits up to top reach c), a table for every bits ≤ top. False, with the table empty, if the
  // steps do not fit: two codes sharing a step (a jump of two), or buckets so narrow that the
  // table would pass 2^16 words (256 KB). Callers then compute their codes.
  bool build(std::span<const uint32_t> step, uint32_t top);
};

// The code of `bits` (≤ the table's top): free and inline, so that lane loops vectorise it. No
// __restrict on `bucket`: inlined with one, GCC 12 no longer vectorised the preview's lane loop
// (it ran scalar, 1.6 × as long).
inline uint32_t stepCode(const uint32_t* bucket, uint32_t shift, uint32_t bits) {
  const uint32_t b = bucket[bits >> shift];
  return (b & 0xFFu) + uint32_t((bits & ((1u << shift) - 1)) >= (b >> 8));
}

}  // namespace glint
