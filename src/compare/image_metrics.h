// Error metrics between an image and its reference (docs/COMPARE.md). HDR metrics are computed on
// the linear radiance; LDR metrics on tone-mapped images (clamp to [0, 1], then sRGB), which is
// what FLIP and SSIM are defined for.
#pragma once
#include <string>
#include <vector>

namespace glint {

struct RgbImage {
  int width = 0, height = 0;
  std::vector<float> rgb;  // linear, interleaved
  float at(int x, int y, int c) const { return rgb[(size_t(y) * width + x) * 3 + c]; }
};

// The sRGB transfer function of a clamped linear value, and its inverse.
float toSrgb(float linear);
float fromSrgb(float encoded);
// Tone-mapped copy: clamp to [0, 1] then sRGB encoding.
RgbImage toneMap(const RgbImage& linear);

constexpr double kRelMseEpsilon = 0.01;  // relMSE = mean (a − b)² / (b² + ε)

struct ImageErrors {
  double rmse = 0;          // linear, over all channels
  double relMse = 0;        // linear, ε = kRelMseEpsilon
  double maxAbs = 0;        // linear, largest channel difference
  double psnr = 0;          // tone-mapped, peak 1, dB (infinite for identical images: reported as 999)
  double percentAbove = 0;  // tone-mapped: pixels whose largest channel error exceeds the threshold, %
  double flip = 0;          // mean LDR-FLIP, in [0, 1]
  double ssim = 0;          // mean SSIM of the tone-mapped luminance, 1 for identical images
  double meanAbs = 0;       // linear, mean channel difference
  double absP99 = 0;        // linear: the 99th percentile of each pixel's largest channel difference
  double flipP99 = 0;       // the 99th percentile of the per-pixel FLIP map
  // Pixels with a NaN or ±Inf channel in each image, and pixels whose non-finite channels differ
  // between them (NaN vs anything, +Inf vs a finite value, …). A non-finite channel is left out
  // of the linear sums (RMSE, relMSE, max) and, where the images disagree about it, tone-mapped as
  // the opposite extreme of the other image's value, so PSNR, above-threshold, FLIP and SSIM see
  // the largest possible error there: an all-NaN image never compares as equal to anything.
  size_t nonFiniteTest = 0, nonFiniteReference = 0, nonFiniteMismatch = 0;
};

// Throws std::invalid_argument when the sizes differ.
ImageErrors compareImages(const RgbImage& test, const RgbImage& reference, double threshold);

// Per-pixel LDR-FLIP map (Andersson et al. 2020, "FLIP: A Difference Evaluator for Alternating
// Images", HPG), for tone-mapped sRGB inputs in [0, 1], at `pixelsPerDegree` (67: a 0.7 m
// viewing distance from a 24" 4K monitor, the paper's default).
std::vector<float> flipMap(const RgbImage& testSrgb, const RgbImage& referenceSrgb, double pixelsPerDegree = 67.0);
// The same map with every filter applied by the plain per-pixel loop, one thread: what the fast
// separable, vectorised, threaded path must equal (tests/unit/test_compare.cpp).
std::vector<float> flipMapStraightforward(const RgbImage& testSrgb, const RgbImage& referenceSrgb, double pixelsPerDegree = 67.0);

// Mean SSIM (Wang et al. 2004) of two single-channel images in [0, 1]: 11×11 Gaussian window,
// σ = 1.5, K1 = 0.01, K2 = 0.03.
double meanSsim(const std::vector<float>& a, const std::vector<float>& b, int width, int height);

}  // namespace glint
