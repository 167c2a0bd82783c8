#include "compare/image_metrics.h"

#include "core/lanes.h"
#include "core/large_buffer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace glint {

float toSrgb(float v) {
  v = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
  return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}
float fromSrgb(float v) { return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f); }

RgbImage toneMap(const RgbImage& linear) {
  RgbImage out = linear;
  for (float& v : out.rgb) v = toSrgb(v);
  return out;
}

namespace {

using Vec3d = std::array<double, 3>;
// A frame-sized plane of doubles: huge pages, not zero-filled (core/large_buffer.h). A 1080p
// plane is 16 MB, and FLIP makes dozens: on 4 KiB pages their first-touch faults and zeroing
// were most of a diff's time.
using Plane = FrameVector<double>;

// sRGB-linear → XYZ (D65) and back.
Vec3d linearRgbToXyz(const Vec3d& c) {
  return {0.4124564 * c[0] + 0.3575761 * c[1] + 0.1804375 * c[2], 0.2126729 * c[0] + 0.7151522 * c[1] + 0.0721750 * c[2],
          0.0193339 * c[0] + 0.1191920 * c[1] + 0.9503041 * c[2]};
}
Vec3d xyzToLinearRgb(const Vec3d& c) {
  return {3.2404542 * c[0] - 1.5371385 * c[1] - 0.4985314 * c[2], -0.9692660 * c[0] + 1.8760108 * c[1] + 0.0415560 * c[2],
          0.0556434 * c[0] - 0.2040259 * c[1] + 1.0572252 * c[2]};
}
const Vec3d kWhite = linearRgbToXyz({1.0, 1.0, 1.0});  // reference white of the XYZ conversions

// YyCxCz: a linearised CIELAB (FLIP §3.1), in which the spatial filters are applied.
Vec3d xyzToYCxCz(const Vec3d& c) {
  double y = c[1] / kWhite[1];
  return {116.0 * y - 16.0, 500.0 * (c[0] / kWhite[0] - y), 200.0 * (y - c[2] / kWhite[2])};
}
Vec3d yCxCzToXyz(const Vec3d& c) {
  double y = (c[0] + 16.0) / 116.0;
  return {(c[1] / 500.0 + y) * kWhite[0], y * kWhite[1], (y - c[2] / 200.0) * kWhite[2]};
}
double labF(double t) {
  const double d = 6.0 / 29.0;
  return t > d * d * d ? std::cbrt(t) : t / (3.0 * d * d) + 4.0 / 29.0;
}
Vec3d xyzToLab(const Vec3d& c) {
  double fx = labF(c[0] / kWhite[0]), fy = labF(c[1] / kWhite[1]), fz = labF(c[2] / kWhite[2]);
  return {116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)};
}
// Hunt effect: chroma scales with lightness (FLIP §3.1).
Vec3d hunt(const Vec3d& lab) { return {lab[0], 0.01 * lab[0] * lab[1], 0.01 * lab[0] * lab[2]}; }
double hyab(const Vec3d& a, const Vec3d& b) {
  return std::abs(a[0] - b[0]) + std::sqrt((a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}
Vec3d labFromLinearRgb(const Vec3d& c) { return xyzToLab(linearRgbToXyz(c)); }

// Separable 1D convolution with clamp-to-edge borders. Each output value is the sum
// k[0]·v[−r] + … + k[2r]·v[r] in that order whatever the thread count (rows in parallel).
// Horizontal: each row copied once into a clamped, padded buffer, then a branch-free dot product
// per pixel. Vertical: each output row accumulates the 2r + 1 input rows in turn, the inner loop
// running along the row (contiguous, vectorised) rather than down a column.
// Planes recycled within one metric's computation: a freed 16 MB plane goes back to the system,
// and the next one would be faulted in (and zeroed by the kernel) again.
class PlanePool {
 public:
  Plane take(size_t n) {
    if (free_.empty()) return Plane(n);
    Plane p = std::move(free_.back());
    free_.pop_back();
    p.resize(n);
    return p;
  }
  void give(Plane&& p) { free_.push_back(std::move(p)); }
  bool straightforward = false;  // convolve by the plain per-pixel loop (flipMapStraightforward)

 private:
  std::vector<Plane> free_;
};

// The plain convolution the fast one must equal: per output pixel, the clamped taps in order.
Plane convolveStraightforward(const Plane& img, int w, int h, const std::vector<double>& k, bool horizontal) {
  const int r = static_cast<int>(k.size() / 2);
  Plane out(img.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double sum = 0.0;
      for (int i = -r; i <= r; ++i) {
        const int xx = horizontal ? std::clamp(x + i, 0, w - 1) : x, yy = horizontal ? y : std::clamp(y + i, 0, h - 1);
        sum += k[size_t(i + r)] * img[size_t(yy) * w + size_t(xx)];
      }
      out[size_t(y) * w + size_t(x)] = sum;
    }
  return out;
}

// The row kernels, cloned per ISA (core/lanes.h: the same bits on each, no FMA contraction):
// out[x] = Σ_i k[i]·in[x + i·stride], summed in the order of i for every x, vectorised along x.
GLINT_LANE_CLONES void accumulateRow(double* out, const double* in, double k, int w) {
  for (int x = 0; x < w; ++x) out[x] += k * in[x];
}
GLINT_LANE_CLONES void horizontalRow(double* out, const double* pad, const double* k, int taps, int w) {
  for (int x = 0; x < w; ++x) out[x] = 0.0;
  for (int i = 0; i < taps; ++i) {
    const double ki = k[i];
    const double* p = pad + i;
    for (int x = 0; x < w; ++x) out[x] += ki * p[x];
  }
}

Plane convolve(PlanePool& pool, const Plane& img, int w, int h, const std::vector<double>& k, bool horizontal) {
  if (pool.straightforward) return convolveStraightforward(img, w, h, k, horizontal);
  const int r = static_cast<int>(k.size() / 2);
  Plane out = pool.take(img.size());
  if (horizontal) {
    tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& rows) {
      std::vector<double> pad(size_t(w) + 2 * size_t(r));
      for (int y = rows.begin(); y != rows.end(); ++y) {
        const double* row = &img[size_t(y) * w];
        for (int x = -r; x < w + r; ++x) pad[size_t(x + r)] = row[std::clamp(x, 0, w - 1)];
        horizontalRow(&out[size_t(y) * w], pad.data(), k.data(), 2 * r + 1, w);
      }
    });
    return out;
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y) {
      double* o = &out[size_t(y) * w];
      std::fill(o, o + w, 0.0);
      for (int i = -r; i <= r; ++i) {
        const double* src = &img[size_t(std::clamp(y + i, 0, h - 1)) * w];
        accumulateRow(o, src, k[size_t(i + r)], w);
      }
    }
  });
  return out;
}

// The horizontal pass with kh, then the vertical with kv (the intermediate plane recycled).
Plane separable(PlanePool& pool, const Plane& img, int w, int h, const std::vector<double>& kh, const std::vector<double>& kv) {
  Plane tmp = convolve(pool, img, w, h, kh, true);
  Plane out = convolve(pool, tmp, w, h, kv, false);
  pool.give(std::move(tmp));
  return out;
}

// The contrast sensitivity filters of FLIP §3.2 are, in the spatial domain, a sum of two
// Gaussians per channel (flipMap builds them); exp(−π²(x²+y²)/b) is separable.

// Per-pixel loops over frame-sized images, in parallel (each pixel alone: thread-count
// independent).
template <class F>
void forPixels(size_t n, F&& f) {
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 16384), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) f(i);
  });
}

// FLIP's opponent space (YyCxCz) of an sRGB image, per channel.
std::array<Plane, 3> flipOpponent(PlanePool& pool, const RgbImage& img) {
  const size_t n = size_t(img.width) * img.height;
  std::array<Plane, 3> ch;
  for (auto& c : ch) c = pool.take(n);
  forPixels(n, [&](size_t i) {
    Vec3d lin = {fromSrgb(img.rgb[3 * i]), fromSrgb(img.rgb[3 * i + 1]), fromSrgb(img.rgb[3 * i + 2])};
    Vec3d o = xyzToYCxCz(linearRgbToXyz(lin));
    for (int c = 0; c < 3; ++c) ch[size_t(c)][i] = o[size_t(c)];
  });
  return ch;
}

// Colour pipeline (§3.1–3.3): the opponent channels filtered by the CSFs, → linear RGB clamped →
// L*a*b* → Hunt.
FrameVector<Vec3d> flipFilteredLab(PlanePool& pool, const std::array<Plane, 3>& opponent, int w, int h, double ppd) {
  const size_t n = size_t(w) * h;
  std::array<Plane, 3> ch;
  // (a1, b1, a2, b2) for the achromatic, red-green and blue-yellow channels.
  const double p[3][4] = {{1.0, 0.0047, 0.0, 1e-5}, {1.0, 0.0053, 0.0, 1e-5}, {34.1, 0.04, 13.5, 0.025}};
  for (int c = 0; c < 3; ++c) {
    const double pi2 = std::numbers::pi * std::numbers::pi;
    int radius = static_cast<int>(std::ceil(3.0 * std::sqrt(std::max(p[c][1], p[c][3]) / (2.0 * pi2)) * ppd));
    // Build the 2D kernel as the two Gaussian terms, each separable, weights normalised jointly.
    std::vector<double> k1(2 * radius + 1), k2(2 * radius + 1);
    for (int i = -radius; i <= radius; ++i) {
      double x = i / ppd;
      k1[i + radius] = std::exp(-pi2 * x * x / p[c][1]);
      k2[i + radius] = std::exp(-pi2 * x * x / p[c][3]);
    }
    double s1 = 0, s2 = 0;
    for (double a : k1) for (double b : k1) s1 += a * b;
    for (double a : k2) for (double b : k2) s2 += a * b;
    double w1 = p[c][0] * (std::numbers::pi / p[c][1]) * s1, w2 = p[c][2] * (std::numbers::pi / p[c][3]) * s2;
    Plane t1 = separable(pool, opponent[size_t(c)], w, h, k1, k1);
    if (w2 > 0.0) {
      Plane t2 = separable(pool, opponent[size_t(c)], w, h, k2, k2);
      forPixels(n, [&](size_t i) { t1[i] = (w1 * t1[i] / s1 + w2 * t2[i] / s2) / (w1 + w2); });
      pool.give(std::move(t2));
    } else {
      forPixels(n, [&](size_t i) { t1[i] = t1[i] / s1; });
    }
    ch[size_t(c)] = std::move(t1);
  }
  FrameVector<Vec3d> lab(n);  // every element written below
  forPixels(n, [&](size_t i) {
    Vec3d rgb = xyzToLinearRgb(yCxCzToXyz({ch[0][i], ch[1][i], ch[2][i]}));
    for (double& v : rgb) v = std::clamp(v, 0.0, 1.0);
    lab[i] = hunt(labFromLinearRgb(rgb));
  });
  for (Plane& c : ch) pool.give(std::move(c));
  return lab;
}

// Feature pipeline (§3.4): edges and points of the achromatic channel, normalised to [0, 1],
// with Gaussian first and second derivatives of σ = 0.5·0.082°·ppd.
void flipFeatures(PlanePool& pool, const Plane& opponentY, int w, int h, double ppd, Plane& edges, Plane& points) {
  const size_t n = size_t(w) * h;
  Plane y = pool.take(n);
  forPixels(n, [&](size_t i) { y[i] = (opponentY[i] + 16.0) / 116.0; });
  const double sigma = 0.5 * 0.082 * ppd;
  const int fr = static_cast<int>(std::ceil(3.0 * sigma));
  std::vector<double> g(2 * fr + 1), d1(2 * fr + 1), d2(2 * fr + 1);
  for (int i = -fr; i <= fr; ++i) {
    double x = i, e = std::exp(-x * x / (2 * sigma * sigma));
    g[i + fr] = e;
    d1[i + fr] = -x * e;
    d2[i + fr] = (x * x / (sigma * sigma) - 1.0) * e;
  }
  auto normalise = [](std::vector<double>& k, bool zeroMean) {
    if (!zeroMean) { double s = 0; for (double v : k) s += v; for (double& v : k) v /= s; return; }
    double pos = 0, neg = 0;
    for (double v : k) (v > 0 ? pos : neg) += v;
    for (double& v : k) v = v > 0 ? v / pos : v / -neg;
  };
  normalise(g, false);
  normalise(d1, true);
  // The second derivative kernel: subtract its mean, then scale positive and negative parts.
  { double m = 0; for (double v : d2) m += v; m /= d2.size(); for (double& v : d2) v -= m; normalise(d2, true); }
  Plane gx = convolve(pool, y, w, h, g, true);  // shared by the two vertical derivatives
  Plane ey = convolve(pool, gx, w, h, d1, false);
  Plane py = convolve(pool, gx, w, h, d2, false);
  pool.give(std::move(gx));
  Plane ex = separable(pool, y, w, h, d1, g);
  Plane px = separable(pool, y, w, h, d2, g);
  pool.give(std::move(y));
  forPixels(n, [&](size_t i) {
    ex[i] = std::hypot(ex[i], ey[i]);
    px[i] = std::hypot(px[i], py[i]);
  });
  pool.give(std::move(ey));
  pool.give(std::move(py));
  edges = std::move(ex);
  points = std::move(px);
}

}  // namespace

namespace {
std::vector<float> flipMapWith(const RgbImage& test, const RgbImage& ref, double ppd, bool straightforward) {
  if (test.width != ref.width || test.height != ref.height) throw std::invalid_argument("FLIP: image sizes differ");
  const int w = test.width, h = test.height;
  const size_t n = size_t(w) * h;
  PlanePool pool;
  pool.straightforward = straightforward;
  const std::array<Plane, 3> oT = flipOpponent(pool, test), oR = flipOpponent(pool, ref);
  const FrameVector<Vec3d> labT = flipFilteredLab(pool, oT, w, h, ppd), labR = flipFilteredLab(pool, oR, w, h, ppd);
  const double qc = 0.7, pc = 0.4, pt = 0.95;
  const double cmax = std::pow(hyab(hunt(labFromLinearRgb({0, 1, 0})), hunt(labFromLinearRgb({0, 0, 1}))), qc);
  Plane eT, pT, eR, pR;
  flipFeatures(pool, oT[0], w, h, ppd, eT, pT);
  flipFeatures(pool, oR[0], w, h, ppd, eR, pR);

  std::vector<float> out(n);
  forPixels(n, [&](size_t i) {
    double ec = std::pow(hyab(labT[i], labR[i]), qc);
    double dc = ec < pc * cmax ? pt / (pc * cmax) * ec : pt + (ec - pc * cmax) / (cmax - pc * cmax) * (1.0 - pt);
    double df = std::pow(std::max(std::abs(eT[i] - eR[i]), std::abs(pT[i] - pR[i])) / std::numbers::sqrt2, 0.5);
    out[i] = static_cast<float>(std::clamp(std::pow(dc, 1.0 - df), 0.0, 1.0));
  });
  return out;
}
}  // namespace

std::vector<float> flipMap(const RgbImage& test, const RgbImage& ref, double ppd) { return flipMapWith(test, ref, ppd, false); }
std::vector<float> flipMapStraightforward(const RgbImage& test, const RgbImage& ref, double ppd) { return flipMapWith(test, ref, ppd, true); }

double meanSsim(const std::vector<float>& a, const std::vector<float>& b, int w, int h) {
  const int r = 5;
  const double sigma = 1.5, c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  std::vector<double> k(2 * r + 1);
  double s = 0;
  for (int i = -r; i <= r; ++i) s += k[i + r] = std::exp(-i * i / (2 * sigma * sigma));
  for (double& v : k) v /= s;
  const size_t n = size_t(w) * h;
  Plane A(n), B(n), AA(n), BB(n), AB(n);
  forPixels(n, [&](size_t i) {
    A[i] = a[i];
    B[i] = b[i];
    AA[i] = A[i] * A[i];
    BB[i] = B[i] * B[i];
    AB[i] = A[i] * B[i];
  });
  PlanePool pool;
  auto blur = [&](const Plane& x) { return separable(pool, x, w, h, k, k); };
  const Plane ma = blur(A), mb = blur(B), saa = blur(AA), sbb = blur(BB), sab = blur(AB);
  // The sum in a fixed order (rows in blocks of 64, then the blocks in order): the same total
  // whatever the thread count.
  const size_t blocks = (size_t(h) + 63) / 64;
  std::vector<double> partial(blocks, 0.0);
  tbb::parallel_for(size_t(0), blocks, [&](size_t bl) {
    double t = 0;
    for (size_t i = bl * 64 * size_t(w); i < std::min(n, (bl + 1) * 64 * size_t(w)); ++i) {
      double va = std::max(0.0, saa[i] - ma[i] * ma[i]), vb = std::max(0.0, sbb[i] - mb[i] * mb[i]), cov = sab[i] - ma[i] * mb[i];
      t += ((2 * ma[i] * mb[i] + c1) * (2 * cov + c2)) / ((ma[i] * ma[i] + mb[i] * mb[i] + c1) * (va + vb + c2));
    }
    partial[bl] = t;
  });
  double total = 0;
  for (double t : partial) total += t;
  return total / std::max<size_t>(n, 1);
}

namespace {
bool sameValue(float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// Non-finite channels: counted, and where the two images disagree about one, its tone-mapped
// value is set to the opposite extreme of the other's, so the LDR metrics see the largest error.
void markNonFinite(const RgbImage& test, const RgbImage& ref, RgbImage& tt, RgbImage& tr, ImageErrors& e) {
  const size_t n = size_t(test.width) * test.height;
  for (size_t i = 0; i < n; ++i) {
    bool t = false, r = false, mismatch = false;
    for (int c = 0; c < 3; ++c) {
      const size_t k = 3 * i + size_t(c);
      const float a = test.rgb[k], b = ref.rgb[k];
      t |= !std::isfinite(a);
      r |= !std::isfinite(b);
      if ((std::isfinite(a) && std::isfinite(b)) || sameValue(a, b)) continue;
      mismatch = true;
      if (!std::isfinite(a) && !std::isfinite(b)) { tt.rgb[k] = 1.0f; tr.rgb[k] = 0.0f; }
      else if (!std::isfinite(a)) tt.rgb[k] = tr.rgb[k] >= 0.5f ? 0.0f : 1.0f;
      else tr.rgb[k] = tt.rgb[k] >= 0.5f ? 0.0f : 1.0f;
    }
    e.nonFiniteTest += t;
    e.nonFiniteReference += r;
    e.nonFiniteMismatch += mismatch;
  }
}
// The value below which 99 % of `v` lies (nearest rank; 0 for an empty image). Reorders v.
double percentile99(std::vector<float>& v) {
  if (v.empty()) return 0.0;
  const size_t k = std::min(v.size() - 1, size_t(std::ceil(0.99 * double(v.size()))) - 1);
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}
}  // namespace

ImageErrors compareImages(const RgbImage& test, const RgbImage& ref, double threshold) {
  if (test.width != ref.width || test.height != ref.height)
    throw std::invalid_argument("image sizes differ: " + std::to_string(test.width) + "×" + std::to_string(test.height) + " vs " +
                                std::to_string(ref.width) + "×" + std::to_string(ref.height));
  ImageErrors e;
  const size_t n = size_t(test.width) * test.height;
  double se = 0, rel = 0, abs = 0;
  size_t finite = 0;
  std::vector<float> pixelAbs(n, 0.0f);  // each pixel's largest finite channel difference
  for (size_t i = 0; i < 3 * n; ++i) {
    if (!std::isfinite(test.rgb[i]) || !std::isfinite(ref.rgb[i])) continue;  // counted by markNonFinite
    double a = test.rgb[i], b = ref.rgb[i];
    double d = a - b;
    se += d * d;
    rel += d * d / (b * b + kRelMseEpsilon);
    abs += std::abs(d);
    e.maxAbs = std::max(e.maxAbs, std::abs(d));
    pixelAbs[i / 3] = std::max(pixelAbs[i / 3], float(std::abs(d)));
    ++finite;
  }
  e.rmse = std::sqrt(se / double(std::max<size_t>(finite, 1)));
  e.relMse = rel / double(std::max<size_t>(finite, 1));
  e.meanAbs = abs / double(std::max<size_t>(finite, 1));
  e.absP99 = percentile99(pixelAbs);
  RgbImage tt = toneMap(test), tr = toneMap(ref);
  markNonFinite(test, ref, tt, tr, e);
  double ldrSe = 0;
  size_t above = 0;
  std::vector<float> yt(n), yr(n);
  for (size_t i = 0; i < n; ++i) {
    double worst = 0;
    for (int c = 0; c < 3; ++c) {
      double d = double(tt.rgb[3 * i + c]) - tr.rgb[3 * i + c];
      ldrSe += d * d;
      worst = std::max(worst, std::abs(d));
    }
    above += worst > threshold;
    yt[i] = 0.2126f * tt.rgb[3 * i] + 0.7152f * tt.rgb[3 * i + 1] + 0.0722f * tt.rgb[3 * i + 2];
    yr[i] = 0.2126f * tr.rgb[3 * i] + 0.7152f * tr.rgb[3 * i + 1] + 0.0722f * tr.rgb[3 * i + 2];
  }
  double ldrMse = ldrSe / std::max<size_t>(3 * n, 1);
  e.psnr = ldrMse > 0 ? 10.0 * std::log10(1.0 / ldrMse) : 999.0;
  e.percentAbove = 100.0 * double(above) / std::max<size_t>(n, 1);
  std::vector<float> f = flipMap(tt, tr);
  double fs = 0;
  for (float v : f) fs += v;
  e.flip = fs / std::max<size_t>(n, 1);
  e.flipP99 = percentile99(f);
  e.ssim = meanSsim(yt, yr, test.width, test.height);
  return e;
}

}  // namespace glint
