// expLanes and log2Lanes (core/libm_lanes) against libm, bit for bit: the shade batch's fog and
// the texture lanes' level of detail call them, and the per-pixel path calls std::exp and
// std::log2, so any difference would part the two paths.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <vector>

#include "core/libm_lanes.h"

namespace glint {
namespace {

// Inputs at every special case and threshold of both functions' main paths (glibc's expf: |x| ≥ 88
// and its overflow and underflow limits; log2f: zero, subnormals, 1, the largest float).
std::vector<uint32_t> edgeInputs() {
  std::vector<uint32_t> bits = {0x00000000, 0x80000000, 0x7f800000, 0xff800000, 0x7fc00000, 0xffc00000, 0x7f800001, 0x00000001,
                                0x007fffff, 0x00800000, 0x80800000, 0x3f800000, 0xbf800000, 0x3f7fffff, 0x3f800001, 0x7f7fffff,
                                0x42b00000, 0x42b17217, 0x42b17218, 0xc2cff1b4, 0xc2cff1b5, 0xc2ce8ecf, 0xc2ce8ed0, 0x42afffff,
                                0x4202422f, 0xc27c65d9, 0x3f330000, 0x3f32ffff, 0x3fb30000};
  for (uint32_t b = 0x42a00000; b < 0x42c00000; b += 0x1011) bits.push_back(b);  // around the 88 cut
  for (uint32_t b = 0xc2a00000; b < 0xc2d80000; b += 0x1011) bits.push_back(b);  // the underflow range
  return bits;
}

// Every `stride`-th float (all of them for stride 1), in blocks of odd sizes so that the vector
// loops' remainders are met; each lane against libm's value of the same input.
struct Mismatch {
  uint64_t count = 0;
  uint32_t first = 0;
};
template <class Lanes, class Libm>
Mismatch sweep(Lanes lanes, Libm libm, uint64_t stride, const std::vector<uint32_t>& extra) {
  std::vector<uint32_t> inputs = extra;
  Mismatch m;
  std::vector<float> x, out;
  auto check = [&](const std::vector<uint32_t>& block) {
    x.resize(block.size());
    for (size_t k = 0; k < block.size(); ++k) x[k] = std::bit_cast<float>(block[k]);
    out.assign(x.size(), 0.0f);
    lanes(int(x.size()), x.data(), out.data());
    for (size_t k = 0; k < x.size(); ++k)
      if (std::bit_cast<uint32_t>(out[k]) != std::bit_cast<uint32_t>(libm(x[k])) && m.count++ == 0) m.first = block[k];
  };
  check(inputs);
  std::vector<uint32_t> block;
  const size_t sizes[] = {61, 1, 7, 64, 65, 130};
  size_t which = 0;
  for (uint64_t b = 0; b < (uint64_t(1) << 32); b += stride) {
    block.push_back(uint32_t(b));
    if (block.size() == sizes[which % 6]) {
      check(block);
      block.clear();
      ++which;
    }
  }
  if (!block.empty()) check(block);
  return m;
}

// A sweep of ~1 M floats by default; GLINT_LIBM_LANES_EXHAUSTIVE=1 checks all 2^32 (about a
// minute: how the stop-41 claim in docs/PERFORMANCE.md was checked).
uint64_t sweepStride() { return std::getenv("GLINT_LIBM_LANES_EXHAUSTIVE") ? 1 : 4093; }

TEST(LibmLanes, ExpLanesAreLibmsExpBitForBit) {
  const Mismatch m = sweep(expLanes, [](float x) { return std::exp(x); }, sweepStride(), edgeInputs());
  EXPECT_EQ(m.count, 0u) << "first at input bits 0x" << std::hex << m.first << " (" << std::bit_cast<float>(m.first) << ")";
}

TEST(LibmLanes, Log2LanesAreLibmsLog2BitForBit) {
  const Mismatch m = sweep(log2Lanes, [](float x) { return std::log2(x); }, sweepStride(), edgeInputs());
  EXPECT_EQ(m.count, 0u) << "first at input bits 0x" << std::hex << m.first << " (" << std::bit_cast<float>(m.first) << ")";
}

TEST(LibmLanes, InPlaceGivesTheSameBits) {
  std::vector<float> x;
  for (int k = 0; k < 203; ++k) x.push_back(-120.0f + 1.2f * float(k));
  std::vector<float> separate(x.size()), inPlace = x;
  expLanes(int(x.size()), x.data(), separate.data());
  expLanes(int(inPlace.size()), inPlace.data(), inPlace.data());
  for (size_t k = 0; k < x.size(); ++k) EXPECT_EQ(std::bit_cast<uint32_t>(inPlace[k]), std::bit_cast<uint32_t>(separate[k])) << x[k];
  expLanes(0, x.data(), separate.data());  // nothing to do, nothing read
}

// Where glibc takes its FMA variants, the lanes must run as vector code: otherwise they would
// silently fall back to libm lane by lane, right but as slow as before.
TEST(LibmLanes, VectorWhereGlibcUsesItsFmaVariants) {
#if defined(__x86_64__) && defined(__GLIBC__)
  if (!__builtin_cpu_supports("fma") || !__builtin_cpu_supports("avx2")) GTEST_SKIP() << "no FMA and AVX2: glibc's plain variants, libm per lane";
  EXPECT_TRUE(libmLanesAreVector()) << "the probes disagree with this libm (not glibc 2.36's FMA expf and log2f?)";
#else
  GTEST_SKIP() << "not x86-64 glibc";
#endif
}

}  // namespace
}  // namespace glint
