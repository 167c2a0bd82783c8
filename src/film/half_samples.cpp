#include "film/half_samples.h"

#include <cpuid.h>
#include <immintrin.h>

namespace glint {

namespace {
// Floats to half bits, rounding to nearest even: F16C's vcvtps2ph where the CPU has it (8 at a
// time), Imath's conversion otherwise. Both are IEEE 754's conversion, and the tests check that
// they give the same bits (Outputs.HalfConversionMatchesImath).
__attribute__((target("avx,f16c"))) void toHalfF16c(const float* in, uint16_t* out, size_t n) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8)
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT));
  for (; i < n; ++i) out[i] = Imath::half(in[i]).bits();
}

// storableSample and the conversion in one pass (a clamp and a mask per eight samples).
__attribute__((target("avx,f16c"))) void halfSamplesF16c(const float* in, uint16_t* out, size_t n) {
  const __m256 hi = _mm256_set1_ps(kHalfMax), lo = _mm256_set1_ps(-kHalfMax), fmax = _mm256_set1_ps(std::numeric_limits<float>::max());
  const __m256 absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256 v = _mm256_loadu_ps(in + i);
    // The same comparisons as storableSample: v < lo ? lo : (hi < v ? hi : v); finite ones kept.
    __m256 c = _mm256_blendv_ps(v, hi, _mm256_cmp_ps(hi, v, _CMP_LT_OQ));
    c = _mm256_blendv_ps(c, lo, _mm256_cmp_ps(v, lo, _CMP_LT_OQ));
    c = _mm256_and_ps(c, _mm256_cmp_ps(_mm256_and_ps(v, absMask), fmax, _CMP_LE_OQ));  // NaN, ±Inf → +0
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm256_cvtps_ph(c, _MM_FROUND_TO_NEAREST_INT));
  }
  for (; i < n; ++i) out[i] = halfSample(in[i]);
}

// CPUID leaf 1, ECX bit 29 (F16C); AVX's check includes the OS's saving of the YMM registers.
bool cpuHasF16c() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  return __builtin_cpu_supports("avx") && __get_cpuid(1, &a, &b, &c, &d) && (c & bit_F16C);
}
}  // namespace

void floatsToHalf(const float* in, uint16_t* out, size_t n, bool allowF16c) {
  static const bool f16c = cpuHasF16c();
  if (f16c && allowF16c) return toHalfF16c(in, out, n);
  for (size_t i = 0; i < n; ++i) out[i] = Imath::half(in[i]).bits();
}

void halfSamples(const float* in, uint16_t* out, size_t n) {
  static const bool f16c = cpuHasF16c();
  if (f16c) return halfSamplesF16c(in, out, n);
  for (size_t i = 0; i < n; ++i) out[i] = halfSample(in[i]);
}

}  // namespace glint
