#include "core/libm_lanes.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace glint {
namespace {

// The tables and coefficients of glibc 2.36's expf and log2f (sysdeps/ieee754/flt-32, from Arm's
// optimized-routines, MIT OR Apache-2.0 WITH LLVM-exception), as the bits of their doubles. The
// operation order below is that of the variants glibc builds with -mfma (__expf_fma, __log2f_fma,
// read from their disassembly): GCC fused every a·b + c there, including expf's first
// InvLn2N·x + Shift and its remainder InvLn2N·x − k. Checked over every float: these functions and
// libm agree on every input that takes the main path (docs/PERFORMANCE.md, stop 41).
constexpr uint64_t kExp2fTable[32] = {
    0x3ff0000000000000, 0x3fefd9b0d3158574, 0x3fefb5586cf9890f, 0x3fef9301d0125b51, 0x3fef72b83c7d517b, 0x3fef54873168b9aa,
    0x3fef387a6e756238, 0x3fef1e9df51fdee1, 0x3fef06fe0a31b715, 0x3feef1a7373aa9cb, 0x3feedea64c123422, 0x3feece086061892d,
    0x3feebfdad5362a27, 0x3feeb42b569d4f82, 0x3feeab07dd485429, 0x3feea47eb03a5585, 0x3feea09e667f3bcd, 0x3fee9f75e8ec5f74,
    0x3feea11473eb0187, 0x3feea589994cce13, 0x3feeace5422aa0db, 0x3feeb737b0cdc5e5, 0x3feec49182a3f090, 0x3feed503b23e255d,
    0x3feee89f995ad3ad, 0x3feeff76f2fb5e47, 0x3fef199bdd85529c, 0x3fef3720dcef9069, 0x3fef5818dcfba487, 0x3fef7c97337b9b5f,
    0x3fefa4afa2a490da, 0x3fefd0765b6e4540};
constexpr uint64_t kExpInvLn2N = 0x40471547652b82fe, kExpShift = 0x4338000000000000;  // 32/ln 2; 1.5·2^52
constexpr uint64_t kExpC0 = 0x3ebc6af84b912394, kExpC1 = 0x3f2ebfce50fac4f3, kExpC2 = 0x3f962e42ff0c52d6;

// {1/c, log2 c} for the 16 subintervals of [0x1.66p-1, 0x1.66p0).
constexpr uint64_t kLog2fInvC[16] = {0x3ff661ec79f8f3be, 0x3ff571ed4aaf883d, 0x3ff49539f0f010b0, 0x3ff3c995b0b80385,
                                     0x3ff30d190c8864a5, 0x3ff25e227b0b8ea0, 0x3ff1bb4a4a1a343f, 0x3ff12358f08ae5ba,
                                     0x3ff0953f419900a7, 0x3ff0000000000000, 0x3fee608cfd9a47ac, 0x3feca4b31f026aa0,
                                     0x3feb2036576afce6, 0x3fe9c2d163a1aa2d, 0x3fe886e6037841ed, 0x3fe767dcf5534862};
constexpr uint64_t kLog2fLogC[16] = {0xbfdefec65b963019, 0xbfdb0b6832d4fca4, 0xbfd7418b0a1fb77b, 0xbfd39de91a6dcf7b,
                                     0xbfd01d9bf3f2b631, 0xbfc97c1d1b3b7af0, 0xbfc2f9e393af3c9f, 0xbfb960cbbf788d5c,
                                     0xbfaa6f9db6475fce, 0x0000000000000000, 0x3fb338ca9f24f53d, 0x3fc476a9543891ba,
                                     0x3fce840b4ac4e4d2, 0x3fd40645f0c6651c, 0x3fd88e9c2c1b9ff8, 0x3fdce0a44eb17bcc};
constexpr uint64_t kLog2fA0 = 0xbfd712b6f70a7e4d, kLog2fA1 = 0x3fdecabf496832e0, kLog2fA2 = 0xbfe715479ffae3de,
                   kLog2fA3 = 0x3ff715475f35c8b8;

constexpr double asDouble(uint64_t bits) { return std::bit_cast<double>(bits); }

// expf's main path, |x| < 88 (top 12 bits of x, sign cleared, ≤ 0x42a): exp(x) = 2^(k/32)·2^(r/32),
// k = round(x·32/ln 2) through the shift's rounding, 2^(k/32) from the table with k/32's whole
// part added to the exponent bits, 2^(r/32) a cubic. Every other input (|x| ≥ 88, ±∞, NaN) is
// marked for libm, whose overflow, underflow and errno handling it is.
[[gnu::always_inline]] inline float expMain(float x, uint32_t& special) {
  const uint32_t bits = std::bit_cast<uint32_t>(x);
  special = ((bits >> 20) & 0x7ff) > 0x42a ? 1u : 0u;
  const double xd = double(x);
  const double inv = asDouble(kExpInvLn2N), shift = asDouble(kExpShift);
  double kd = std::fma(inv, xd, shift);
  const uint64_t ki = std::bit_cast<uint64_t>(kd);
  kd -= shift;
  const double r = std::fma(inv, xd, -kd);
  const double s = std::bit_cast<double>(kExp2fTable[ki & 31] + (ki << 47));
  const double z = std::fma(asDouble(kExpC0), r, asDouble(kExpC1));
  const double r2 = r * r;
  double y = std::fma(r, asDouble(kExpC2), 1.0);
  y = std::fma(z, r2, y);
  return float(y * s);
}

// log2f's main path, normal positive x other than 1: x = 2^k·z with z in [0x1.66p-1, 0x1.66p0),
// log2 x = k + log2 c + log1p(z/c − 1)/ln 2 for the subinterval's c, a cubic in r = z/c − 1.
// Zero, negatives, subnormals, ∞, NaN and 1 (+0 in every rounding mode there) are marked for libm.
[[gnu::always_inline]] inline float log2Main(float x, uint32_t& special) {
  const uint32_t ix = std::bit_cast<uint32_t>(x);
  special = ((ix - 0x00800000u >= 0x7f800000u - 0x00800000u) | (ix == 0x3f800000u)) ? 1u : 0u;
  const uint32_t tmp = ix - 0x3f330000u;
  const uint64_t i = uint64_t(tmp >> 19) & 15;  // 64-bit: GCC gathers the tables only with a 64-bit index
  const uint32_t iz = ix - (tmp & 0xff800000u);
  const int32_t k = std::bit_cast<int32_t>(tmp) >> 23;  // arithmetic: the exponent may be negative
  const double z = double(std::bit_cast<float>(iz));
  const double r = std::fma(z, asDouble(kLog2fInvC[i]), -1.0);
  const double y0 = asDouble(kLog2fLogC[i]) + double(k);
  const double r2 = r * r;
  double y = std::fma(r, asDouble(kLog2fA1), asDouble(kLog2fA2));
  const double p = std::fma(r, asDouble(kLog2fA3), y0);
  y = std::fma(r2, asDouble(kLog2fA0), y);
  y = std::fma(r2, y, p);
  return float(y);
}

constexpr int kBlock = 64;

// The lanes in blocks (x may be out): the main path as one vector loop, then libm for the marked
// lanes. AVX-512 and x86-64-v3 (AVX2 with FMA) clones: std::fma is one instruction in both. The
// baseline clone runs it only on a CPU with FMA and AVX2 but not all of x86-64-v3 (vectorAllowed),
// or from Clang 14 (which builds no v3 clone), through libm's fma: slower, the same bits.
template <float (*Main)(float, uint32_t&), float (*Libm)(float)>
[[gnu::always_inline]] inline void mainThenLibm(int n, const float* x, float* out) {
  for (int start = 0; start < n; start += kBlock) {
    const int m = std::min(kBlock, n - start);
    alignas(64) float in[kBlock], res[kBlock];
    alignas(64) uint32_t special[kBlock];  // 0 or 1 (32-bit: GCC vectorises neither the marks nor their OR as bool)
    std::memcpy(in, x + start, sizeof(float) * size_t(m));
    for (int k = 0; k < m; ++k) res[k] = Main(in[k], special[k]);
    // Special lanes are rare: one vector OR over the marks, and the lane-by-lane scan only if any
    // (it was a third of the function, its branch per lane, while no lane was special).
    uint32_t any = 0;
    for (int k = 0; k < m; ++k) any |= special[k];
    if (any)
      for (int k = 0; k < m; ++k)
        if (special[k]) res[k] = Libm(in[k]);
    std::memcpy(out + start, res, sizeof(float) * size_t(m));
  }
}

float libmExp(float x) { return std::exp(x); }
float libmLog2(float x) { return std::log2(x); }

__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void expVector(int n, const float* x, float* out) {
  mainThenLibm<expMain, libmExp>(n, x, out);
}
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"))) void log2Vector(int n, const float* x, float* out) {
  mainThenLibm<log2Main, libmLog2>(n, x, out);
}

// Inputs on which glibc's two expf variants differ (the only two of all 2^32 floats), and
// ordinary ones on both functions' main paths: another libm, or glibc's plain variant, fails at
// least one of them. (log2f's variants agree on every float; its probes catch another libm.)
constexpr uint32_t kExpProbes[] = {0x4202422f, 0xc27c65d9, 0x3f800000, 0xbf317218, 0x40490fdb, 0xc2a00000, 0x3a83126f, 0x42aa0000};
constexpr uint32_t kLog2Probes[] = {0x3f3504f3, 0x3fb504f3, 0x00800000, 0x7f7fffff, 0x3f7fffff, 0x3f800001, 0x4b000001, 0x2f800000};

// Read through volatile: with constant inputs GCC would evaluate std::exp at compile time, in
// MPFR's correct rounding rather than this libm's (they differ on the first probe).
float opaque(uint32_t bits) {
  volatile uint32_t v = bits;
  return std::bit_cast<float>(uint32_t(v));
}

template <float (*Main)(float, uint32_t&), float (*Libm)(float), size_t N>
bool agrees(const uint32_t (&probes)[N]) {
  for (uint32_t bits : probes) {
    const float x = opaque(bits);
    uint32_t special = 0;
    if (std::bit_cast<uint32_t>(Main(x, special)) != std::bit_cast<uint32_t>(Libm(x)) || special) return false;
  }
  return true;
}

// glibc takes its FMA variants where FMA and AVX2 are usable; without FMA, std::fma would be a
// software call per operation here, slower than libm. The probes then confirm it is that libm.
bool vectorAllowed() {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool allowed = __builtin_cpu_supports("fma") && __builtin_cpu_supports("avx2") && agrees<expMain, libmExp>(kExpProbes) &&
                              agrees<log2Main, libmLog2>(kLog2Probes);
  return allowed;
#else
  return false;
#endif
}

}  // namespace

bool libmLanesAreVector() { return vectorAllowed(); }

void expLanes(int n, const float* x, float* out) {
  if (vectorAllowed()) return expVector(n, x, out);
  for (int k = 0; k < n; ++k) out[k] = std::exp(x[k]);
}

void log2Lanes(int n, const float* x, float* out) {
  if (vectorAllowed()) return log2Vector(n, x, out);
  for (int k = 0; k < n; ++k) out[k] = std::log2(x[k]);
}

}  // namespace glint
