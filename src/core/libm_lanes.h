// expf and log2f for n lanes at once, bit for bit what std::exp and std::log2 of a float return in
// this process, as vector code where that can be guaranteed.
//
// Why: the shade batch's fog and the texture lanes' level of detail called libm once per lane
// (5.7 % of a textured 1080p frame, docs/PERFORMANCE.md), because the per-pixel path calls it and
// both must give the same bits. glibc 2.36 has two variants of each function and picks one at load
// time: with FMA and AVX2, code compiled with fused multiply-adds; without, plain code. Here the FMA
// variant's operations are repeated lane-wise in double (the same tables, the same fused steps, the
// special inputs — overflow, underflow, NaN, zero, negatives, subnormals — still handed to libm).
// That vector path is taken only where it is this libm: on a CPU whose glibc takes its FMA variant,
// and after it has agreed with std::exp and std::log2 on probes that tell the two variants (and
// other libm versions) apart; everywhere else each lane calls libm, as before.
#pragma once

namespace glint {

// out[k] = std::exp(x[k]) for k < n (n ≥ 0); x and out may be the same array.
void expLanes(int n, const float* x, float* out);
// out[k] = std::log2(x[k]) for k < n (n ≥ 0); x and out may be the same array.
void log2Lanes(int n, const float* x, float* out);
// Whether the lanes above run as vector code (false: libm lane by lane). For tests and benchmarks.
bool libmLanesAreVector();

}  // namespace glint
