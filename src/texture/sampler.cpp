#include "texture/sampler.h"
#include "texture/texture.h"

#include "core/lanes.h"
#include "core/libm_lanes.h"

#include <algorithm>
#include <cmath>

namespace glint {

int wrapTexel(int i, int n, WrapMode mode) {
  switch (mode) {
    case WrapMode::Clamp: return std::clamp(i, 0, n - 1);
    case WrapMode::Repeat: {
      // Power-of-two levels (every level of a power-of-two texture): the two's-complement mask
      // is the non-negative remainder, without the integer division of `%`.
      if ((n & (n - 1)) == 0) return i & (n - 1);
      int r = i % n;
      return r < 0 ? r + n : r;
    }
    case WrapMode::Mirror: {  // GL_MIRRORED_REPEAT: period 2n, the second half reversed
      int r = i % (2 * n);
      if (r < 0) r += 2 * n;
      return r < n ? r : 2 * n - 1 - r;
    }
  }
  return 0;
}

namespace {

// Reduce a coordinate to one period of its wrap before scaling by the level size, so that huge
// UVs (1e30) neither overflow the integer texel index nor lose the fraction twice. Repeat has
// period 1, mirror period 2; clamp only needs a bounded value.
float reduce(float u, WrapMode mode) {
  if (!std::isfinite(u)) return 0.0f;
  switch (mode) {
    case WrapMode::Repeat: return u - std::floor(u);
    case WrapMode::Mirror: return u - 2.0f * std::floor(0.5f * u);
    case WrapMode::Clamp: return std::clamp(u, -1.0f, 2.0f);
  }
  return u;
}

Vec4 fetch(const TextureImage& img, const MipLevel& l, const SamplerSettings& s, int x, int y) {
  return img.texel(l, wrapTexel(x, l.width, s.wrapU), wrapTexel(y, l.height, s.wrapV));
}

Vec4 nearest(const TextureImage& img, const MipLevel& l, const SamplerSettings& s, Vec2 uv) {
  const float x = reduce(uv.x, s.wrapU) * float(l.width), y = reduce(uv.y, s.wrapV) * float(l.height);
  return fetch(img, l, s, int(std::floor(x)), int(std::floor(y)));
}

Vec4 bilinear(const TextureImage& img, const MipLevel& l, const SamplerSettings& s, Vec2 uv) {
  // Texel centres sit at half-integers: (i + ½) / w.
  const float x = reduce(uv.x, s.wrapU) * float(l.width) - 0.5f, y = reduce(uv.y, s.wrapV) * float(l.height) - 0.5f;
  const float x0 = std::floor(x), y0 = std::floor(y);
  const float fx = x - x0, fy = y - y0;
  const int ix = int(x0), iy = int(y0);
  Vec4 q[4];
  img.quad(l, wrapTexel(ix, l.width, s.wrapU), wrapTexel(ix + 1, l.width, s.wrapU), wrapTexel(iy, l.height, s.wrapV),
           wrapTexel(iy + 1, l.height, s.wrapV), q);
  const Vec4 &a = q[0], &b = q[1], &c = q[2], &d = q[3];
  return (a * (1.0f - fx) + b * fx) * (1.0f - fy) + (c * (1.0f - fx) + d * fx) * fy;
}

// Footprint axis lengths in level-0 texels. hypot of finite floats in double: the squares and
// their sum cannot overflow or lose the smaller term's significance, and the square root rounded
// to float equals glibc's hypotf on finite arguments (checked bit for bit on 8.2 M random pairs
// spanning 2^-60…2^60), without the library call (derivatives are finite here: finiteOrZero).
double texelLengthSquared(const TextureImage& img, Vec2 d) {
  const double x = double(d.x * float(img.width())), y = double(d.y * float(img.height()));
  return x * x + y * y;
}
float texelLength(const TextureImage& img, Vec2 d) { return float(std::sqrt(texelLengthSquared(img, d))); }

// ρ = max(|dx|, |dy|) in level-0 texels, with one square root: the rounded square root is
// monotonic, so the root of the larger square is exactly the larger of the two roots.
inline float footprintRho(const TextureImage& img, Vec2 dx, Vec2 dy) {
  return float(std::sqrt(std::max(texelLengthSquared(img, dx), texelLengthSquared(img, dy))));
}
// λ = log2 ρ, given ρ and its log2 (std::log2, or log2Lanes' lane: the same bits). ρ = 0 (no
// derivatives) is pure magnification: −∞, handled as λ ≤ 0 by every filter; so is a NaN ρ.
inline float lodOfRho(float rho, float log2Rho) { return pick(rho > 0.0f, log2Rho, -std::numeric_limits<float>::infinity()); }

UvDerivatives finiteOrZero(UvDerivatives d) {
  if (!isFinite(d.dx) || !isFinite(d.dy)) return {};
  return d;
}

// The levels trilinear filtering reads at λ, for a chain of levels 0…last: `level`, and when f > 0
// also level + 1 with weight f.
struct TrilinearLevels {
  int level = 0;
  float f = 0.0f;
};
// Written with picks, branch-free, so that levelLanes' loop of it vectorises; λ is clamped before
// its floor or ceil is taken as an int (a NaN or huge λ takes an end instead).
[[gnu::always_inline]] inline TrilinearLevels trilinearLevels(float lambda, int last) {
  // λ ≤ 0 magnifies: OpenGL switches to the magnification filter, bilinear on level 0.
  const bool magnify = !(lambda > 0.0f) | (last == 0), top = lambda >= float(last);
  const bool end = magnify | top;
  const float inside = pick(end, 0.0f, lambda);
  const int d1 = int(std::floor(inside));
  return {magnify ? 0 : (top ? last : d1), pick(end, 0.0f, inside - float(d1))};
}

// The level nearest_mip reads. OpenGL: d = 0 for λ ≤ ½, else ⌈λ + ½⌉ − 1, clamped to the last level.
[[gnu::always_inline]] inline int nearestMipLevel(float lambda, int last) {
  const bool base = !(lambda > 0.5f), top = lambda >= float(last);
  const float inside = pick(base | top, 1.0f, lambda);
  const int d = std::min(last, int(std::ceil(inside + 0.5f)) - 1);
  return base ? 0 : (top ? last : d);
}

Vec4 trilinearAt(const TextureImage& img, const SamplerSettings& s, Vec2 uv, float lambda) {
  const TrilinearLevels t = trilinearLevels(lambda, img.levelCount() - 1);
  const Vec4 a = bilinear(img, img.level(t.level), s, uv);
  if (t.f == 0.0f) return a;
  return a * (1.0f - t.f) + bilinear(img, img.level(t.level + 1), s, uv) * t.f;
}

Vec4 nearestMip(const TextureImage& img, const SamplerSettings& s, Vec2 uv, float lambda) {
  return bilinear(img, img.level(nearestMipLevel(lambda, img.levelCount() - 1)), s, uv);
}

Vec4 anisotropic(const TextureImage& img, const SamplerSettings& s, Vec2 uv, const UvDerivatives& d) {
  // EXT_texture_filter_anisotropic: N = min(⌈Pmax/Pmin⌉, maxAniso) probes along the major
  // axis, each trilinear at λ = log2(Pmax / N). Pmin = 0 (a degenerate footprint) takes the
  // largest N; Pmax = 0 is magnification.
  const float px = texelLength(img, d.dx), py = texelLength(img, d.dy);
  const float pmax = std::max(px, py), pmin = std::min(px, py);
  if (!(pmax > 0.0f)) return bilinear(img, img.level(0), s, uv);
  const int maxN = std::max(1, s.maxAnisotropy);
  const float ratio = pmin > 0.0f ? pmax / pmin : float(maxN);
  // Both lengths infinite (hostile derivatives) make the ratio ∞/∞ = NaN, which no int holds: one
  // probe, as the conversion's x86 result (INT_MIN, clamped to 1) gave before clang's UBSan saw it.
  const int n = ratio >= 1.0f ? (ratio < float(maxN) ? int(std::ceil(ratio)) : maxN) : 1;
  const float lambda = std::log2(pmax / float(n)) + s.lodBias;
  const Vec2 axis = px >= py ? d.dx : d.dy;
  Vec4 sum(0.0f);
  for (int i = 0; i < n; ++i) sum += trilinearAt(img, s, uv + axis * ((float(i) + 0.5f) / float(n) - 0.5f), lambda);
  return sum / float(n);
}

// The Gaussian of the EWA filter, exp(−α r²) − exp(−α) so that it reaches 0 at the ellipse's
// edge (r² = 1); α = 2 as in pbrt.
constexpr float kEwaAlpha = 2.0f;

Vec4 ewaLevel(const TextureImage& img, const SamplerSettings& s, int k, Vec2 uv, Vec2 a0, Vec2 a1) {
  const MipLevel& l = img.level(k);
  const float w = float(l.width), h = float(l.height);
  // Texel space of this level, texel centres at integers.
  const float cs = reduce(uv.x, s.wrapU) * w - 0.5f, ct = reduce(uv.y, s.wrapV) * h - 0.5f;
  a0 *= Vec2(w, h);
  a1 *= Vec2(w, h);
  // Implicit ellipse A s² + B s t + C t² = F; the +1 keeps at least one texel under the filter
  // (a reconstruction term: the ellipse never shrinks below a texel).
  float A = a0.y * a0.y + a1.y * a1.y + 1.0f;
  float B = -2.0f * (a0.x * a0.y + a1.x * a1.y);
  float C = a0.x * a0.x + a1.x * a1.x + 1.0f;
  const float F = A * C - 0.25f * B * B;
  if (!(F > 0.0f) || !std::isfinite(F)) return bilinear(img, l, s, uv);
  A /= F; B /= F; C /= F;
  // Bounding box of the ellipse: |s| ≤ 2·sqrt(C/det)… with det = 4AC − B² (normalised).
  const float det = 4.0f * A * C - B * B;
  const float hs = 2.0f * std::sqrt(C / det), ht = 2.0f * std::sqrt(A / det);
  // The level is chosen so that the minor axis spans ~1 texel and the eccentricity is clamped,
  // so the box is at most about 2·maxAniso × 2 texels; clamp anyway against hostile input.
  const float limit = 4.0f * float(std::max(1, s.maxAnisotropy)) + 4.0f;
  const float rs = std::isfinite(hs) ? std::min(hs, limit) : limit, rt = std::isfinite(ht) ? std::min(ht, limit) : limit;
  const int s0 = int(std::ceil(cs - rs)), s1 = int(std::floor(cs + rs));
  const int t0 = int(std::ceil(ct - rt)), t1 = int(std::floor(ct + rt));
  Vec4 sum(0.0f);
  float weights = 0.0f;
  const float edge = std::exp(-kEwaAlpha);
  for (int it = t0; it <= t1; ++it) {
    const float tt = float(it) - ct;
    for (int is = s0; is <= s1; ++is) {
      const float ss = float(is) - cs;
      const float r2 = A * ss * ss + B * ss * tt + C * tt * tt;
      if (r2 < 1.0f) {
        const float weight = std::exp(-kEwaAlpha * r2) - edge;
        sum += weight * fetch(img, l, s, is, it);
        weights += weight;
      }
    }
  }
  return weights > 0.0f ? sum / weights : bilinear(img, l, s, uv);
}

Vec4 ewa(const TextureImage& img, const SamplerSettings& s, Vec2 uv, const UvDerivatives& d) {
  Vec2 major = d.dx, minor = d.dy;
  float majorLen = texelLength(img, major), minorLen = texelLength(img, minor);
  if (minorLen > majorLen) { std::swap(major, minor); std::swap(majorLen, minorLen); }
  if (!(majorLen > 0.0f)) return bilinear(img, img.level(0), s, uv);
  const float maxAniso = float(std::max(1, s.maxAnisotropy));
  // Clamp the eccentricity (as pbrt): widen the minor axis so that major/minor ≤ maxAniso. A
  // degenerate minor axis (0) becomes the perpendicular of the major one at that ratio.
  if (minorLen * maxAniso < majorLen) {
    const float target = majorLen / maxAniso;
    if (minorLen > 0.0f) minor *= target / minorLen;
    else {
      Vec2 perp(-major.y * float(img.width()) / float(img.height()), major.x * float(img.height()) / float(img.width()));
      const float pl = texelLength(img, perp);
      minor = pl > 0.0f ? perp * (target / pl) : Vec2(0.0f);
    }
    minorLen = target;
  }
  const float lod = std::max(0.0f, std::log2(std::max(minorLen, 1e-30f)) + s.lodBias);
  const int last = img.levelCount() - 1;
  if (lod >= float(last)) return ewaLevel(img, s, last, uv, major, minor);
  const int k = int(std::floor(lod));
  const float f = lod - float(k);
  const Vec4 a = ewaLevel(img, s, k, uv, major, minor);
  if (f == 0.0f) return a;
  return a * (1.0f - f) + ewaLevel(img, s, k + 1, uv, major, minor) * f;
}

}  // namespace

float textureLod(const TextureImage& image, const UvDerivatives& d) {
  const float rho = footprintRho(image, d.dx, d.dy);
  return lodOfRho(rho, std::log2(rho));
}

Vec4 sampleTexture(const TextureImage& image, const SamplerSettings& s, Vec2 uv, const UvDerivatives& derivatives) {
  if (!isFinite(uv)) uv = Vec2(0.0f);
  const UvDerivatives d = finiteOrZero(derivatives);
  switch (s.filter) {
    case FilterMode::Nearest: return nearest(image, image.level(0), s, uv);
    case FilterMode::Bilinear: return bilinear(image, image.level(0), s, uv);
    case FilterMode::NearestMip: return nearestMip(image, s, uv, textureLod(image, d) + s.lodBias);
    case FilterMode::Trilinear: return trilinearAt(image, s, uv, textureLod(image, d) + s.lodBias);
    case FilterMode::Anisotropic: return anisotropic(image, s, uv, d);
    case FilterMode::Ewa: return ewa(image, s, uv, d);
  }
  return Vec4(0.0f);
}

namespace {

constexpr int K = kMaxTextureLanes;

// The lane arrays below are written and read for lanes k < n only, which GCC's flow analysis
// cannot follow through the calls: its may-be-uninitialised warning is off for these functions.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

// bilinear() for lanes k < n, lane k reading level *levels[k] at the finite (u[k], v[k]): the
// same operations, the texel decode dispatched once for all lanes and the weighting as vector
// loops. res[c][k] is channel c (RGBA), written for lanes k < n only. `uniform`, where not null,
// is the level every lane reads (levels is then not read): its size is broadcast rather than
// read through each lane's pointer, a third of this function's time in a magnified frame.
// (File-local: see shade_batch.cpp on target_clones.)
GLINT_LANE_CLONES void bilinearLanes(const TextureImage& img, const SamplerSettings& s, int n,
                                     const MipLevel* const* levels, const MipLevel* uniform, const float* __restrict u,
                                     const float* __restrict v, float* const (&res)[4]) {
  // Only lanes k < n are written and read. (Not zeroed: a 256-byte clear is a `rep stos`, which
  // costs more than the loops of a short batch.)
  alignas(64) int x0[K], x1[K], y0[K], y1[K];
  alignas(64) int ws[K], hs[K];
  alignas(64) const uint8_t* base[K];
  alignas(64) float fx[K], fy[K];
  if (uniform) {
    const int w = uniform->width, h = uniform->height;
    const uint8_t* p = uniform->bytes.data();
    for (int k = 0; k < n; ++k) {
      ws[k] = w;
      hs[k] = h;
      base[k] = p;
    }
  } else
    for (int k = 0; k < n; ++k) {
      ws[k] = levels[k]->width;
      hs[k] = levels[k]->height;
      base[k] = levels[k]->bytes.data();
    }
  // Repeat on a power-of-two texture (every level a power of two): the same operations as below
  // (reduce: u − ⌊u⌋ of a finite u; wrapTexel: the mask), as a loop GCC vectorises.
  const bool pow2 = (img.width() & (img.width() - 1)) == 0 && (img.height() & (img.height() - 1)) == 0;
  if (pow2 && s.wrapU == WrapMode::Repeat && s.wrapV == WrapMode::Repeat) {
    for (int k = 0; k < n; ++k) {
      const float x = (u[k] - std::floor(u[k])) * float(ws[k]) - 0.5f, y = (v[k] - std::floor(v[k])) * float(hs[k]) - 0.5f;
      const float xf = std::floor(x), yf = std::floor(y);
      fx[k] = x - xf;
      fy[k] = y - yf;
      const int ix = int(xf), iy = int(yf);
      x0[k] = ix & (ws[k] - 1);
      x1[k] = (ix + 1) & (ws[k] - 1);
      y0[k] = iy & (hs[k] - 1);
      y1[k] = (iy + 1) & (hs[k] - 1);
    }
  }
  else for (int k = 0; k < n; ++k) {
    const int w = ws[k], h = hs[k];
    const float x = reduce(u[k], s.wrapU) * float(w) - 0.5f, y = reduce(v[k], s.wrapV) * float(h) - 0.5f;
    const float xf = std::floor(x), yf = std::floor(y);
    fx[k] = x - xf;
    fy[k] = y - yf;
    const int ix = int(xf), iy = int(yf);
    x0[k] = wrapTexel(ix, w, s.wrapU);
    x1[k] = wrapTexel(ix + 1, w, s.wrapU);
    y0[k] = wrapTexel(iy, h, s.wrapV);
    y1[k] = wrapTexel(iy + 1, h, s.wrapV);
  }
  // The quad's texel numbers y·w + x, in 32 bits as a vector loop (a level has ≤ 2^32 texels).
  alignas(64) uint32_t at[4][K];
  for (int k = 0; k < n; ++k) {
    const uint32_t row0 = uint32_t(y0[k]) * uint32_t(ws[k]), row1 = uint32_t(y1[k]) * uint32_t(ws[k]);
    at[0][k] = row0 + uint32_t(x0[k]);
    at[1][k] = row0 + uint32_t(x1[k]);
    at[2][k] = row1 + uint32_t(x0[k]);
    at[3][k] = row1 + uint32_t(x1[k]);
  }
  alignas(64) float q[4][4][K];
  img.quads(n, base, at, q);
  for (int c = 0; c < 4; ++c) {
    float* __restrict out = res[c];
    for (int k = 0; k < n; ++k) {
      const float gx = 1.0f - fx[k], gy = 1.0f - fy[k];
      out[k] = (q[0][c][k] * gx + q[1][c][k] * fx[k]) * gy + (q[2][c][k] * gx + q[3][c][k] * fx[k]) * fy[k];
    }
  }
}

// trilinearAt's blend a·(1 − f) + b·f of the lanes listed in `which` (b holds them packed).
GLINT_LANE_CLONES void blendLanes(int m, const int* which, const float* f, const float (&b)[4][K],
                                  float* const (&a)[4]) {
  for (int c = 0; c < 4; ++c)
    for (int j = 0; j < m; ++j) {
      const int k = which[j];
      a[c][k] = a[c][k] * (1.0f - f[j]) + b[c][j] * f[j];
    }
}

// textureLod + bias lane by lane: ρ in a vector loop (finiteOrZero, texelLengthSquared's
// doubles, the one square root), then log2 of all lanes at once (core/libm_lanes: libm's bits).
// Returns false, λ not computed, where every lane magnifies: with ρ ≤ 1 (or NaN) and a bias ≤ 0,
// λ = log2 ρ + bias ≤ 0 (log2 rises and log2 1 = 0 exactly; ρ = 0 or NaN gives −∞), which both
// trilinearLevels and nearestMipLevel take as level 0 alone. (A texture seen no smaller than its
// texels, the usual close-up, then skips the logarithms.)
GLINT_LANE_CLONES bool lodLanes(const TextureImage& img, const SamplerSettings& s, int n,
                                const TextureLanes& in, float* lambda) {
  alignas(64) float rho[K];
  uint32_t minified = 0;  // lanes with ρ > 1, an integer sum: a bool `|=` leaves the loop scalar
  for (int k = 0; k < n; ++k) {
    const bool fa = finiteLane(in.dudx[k]), fb = finiteLane(in.dvdx[k]), fc = finiteLane(in.dudy[k]), fd = finiteLane(in.dvdy[k]);
    const bool finite = fa & fb & fc & fd;  // finiteOrZero
    rho[k] = footprintRho(img, Vec2(pick(finite, in.dudx[k], 0.0f), pick(finite, in.dvdx[k], 0.0f)),
                          Vec2(pick(finite, in.dudy[k], 0.0f), pick(finite, in.dvdy[k], 0.0f)));
    minified += uint32_t(rho[k] > 1.0f);
  }
  if (minified == 0 && s.lodBias <= 0.0f) return false;
  alignas(64) float lg[K];
  log2Lanes(n, rho, lg);
  for (int k = 0; k < n; ++k) lambda[k] = lodOfRho(rho[k], lg[k]) + s.lodBias;
  return true;
}

// sampleTexture's sanitising of the lanes' UVs, then each lane's level(s) as trilinearAt and
// nearestMip choose them (trilinearLevels, nearestMipLevel, inlined), in one vector loop. lo[k]
// is read by every lane; f[k] > 0 where lane k also reads lo[k] + 1 (trilinear only). Returns the
// deepest level any lane reads.
GLINT_LANE_CLONES int levelLanes(const TextureImage& image, const SamplerSettings& s, int n, const TextureLanes& in, float* u, float* v,
                                 int* lo, float* f) {
  for (int k = 0; k < n; ++k) {
    const bool fu = finiteLane(in.u[k]), fv = finiteLane(in.v[k]);
    const bool finite = fu & fv;
    u[k] = pick(finite, in.u[k], 0.0f);
    v[k] = pick(finite, in.v[k], 0.0f);
  }
  alignas(64) float lambdas[K];
  if (s.filter == FilterMode::Bilinear || !lodLanes(image, s, n, in, lambdas)) {  // level 0 alone
    for (int k = 0; k < n; ++k) { lo[k] = 0; f[k] = 0.0f; }
    return 0;
  }
  const int last = image.levelCount() - 1;
  int deepest = 0;
  if (s.filter == FilterMode::NearestMip) {
    for (int k = 0; k < n; ++k) {
      lo[k] = nearestMipLevel(lambdas[k], last);
      f[k] = 0.0f;
      deepest = std::max(deepest, lo[k]);
    }
    return deepest;
  }
  for (int k = 0; k < n; ++k) {
    const TrilinearLevels t = trilinearLevels(lambdas[k], last);
    lo[k] = t.level;
    f[k] = t.f;
    deepest = std::max(deepest, t.level + (t.f != 0.0f ? 1 : 0));
  }
  return deepest;
}

}  // namespace

void sampleTextureLanes(const TextureImage& image, const SamplerSettings& s, int n, const TextureLanes& in, TexelLanes& out) {
  n = std::clamp(n, 0, K);
  const bool laneWise = s.filter == FilterMode::Bilinear || s.filter == FilterMode::NearestMip || s.filter == FilterMode::Trilinear;
  if (!laneWise) {
    for (int k = 0; k < n; ++k) {
      const Vec4 t = sampleTexture(image, s, Vec2(in.u[k], in.v[k]), {Vec2(in.dudx[k], in.dvdx[k]), Vec2(in.dudy[k], in.dvdy[k])});
      out.r[k] = t.x; out.g[k] = t.y; out.b[k] = t.z; out.a[k] = t.w;
    }
    return;
  }
  alignas(64) float u[K], v[K], fl[K];
  alignas(64) int lo[K];
  const int deepest = levelLanes(image, s, n, in, u, v, lo, fl);
  // The lanes that blend two levels, packed (branch-free: each lane is written, kept if f > 0).
  alignas(64) int two[K];
  int twoCount = 0;
  alignas(64) float f[K];
  for (int k = 0; k < n; ++k) {
    two[twoCount] = k;
    f[twoCount] = fl[k];
    twoCount += fl[k] != 0.0f ? 1 : 0;
  }
  // Level pointers; asking for a level above 0 builds the pyramid, as sampleTexture would.
  const MipLevel* byLevel[32];
  for (int j = 0; j <= deepest; ++j) byLevel[j] = &image.level(j);
  alignas(64) const MipLevel* levels[K];  // lanes k < n (not zeroed: see bilinearLanes)
  const MipLevel* uniform = deepest == 0 ? byLevel[0] : nullptr;  // every lane on level 0
  if (!uniform)
    for (int k = 0; k < n; ++k) levels[k] = byLevel[lo[k]];
  float* const a[4] = {out.r, out.g, out.b, out.a};
  bilinearLanes(image, s, n, levels, uniform, u, v, a);
  if (twoCount > 0) {
    alignas(64) float u2[K], v2[K], b[4][K];  // lanes j < twoCount
    float* const bs[4] = {b[0], b[1], b[2], b[3]};
    for (int j = 0; j < twoCount; ++j) {
      const int k = two[j];
      levels[j] = byLevel[lo[k] + 1];
      u2[j] = u[k];
      v2[j] = v[k];
    }
    bilinearLanes(image, s, twoCount, levels, nullptr, u2, v2, bs);
    blendLanes(twoCount, two, f, b, a);
  }
}

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

Vec4 LookupTable::sample(const Vec3& c) const {
  // Entry centres at (i + ½)/n; clamped to the first and last entry beyond them.
  int i0[3] = {0, 0, 0}, i1[3] = {0, 0, 0};
  float f[3] = {0.0f, 0.0f, 0.0f};
  for (int a = 0; a < 3; ++a) {
    if (a >= dims) break;
    const float x = std::isfinite(c[a]) ? std::clamp(c[a], 0.0f, 1.0f) * float(size[a]) - 0.5f : 0.0f;
    const float x0 = std::floor(x);
    f[a] = x - x0;
    i0[a] = std::clamp(int(x0), 0, size[a] - 1);
    i1[a] = std::clamp(int(x0) + 1, 0, size[a] - 1);
  }
  auto entry = [&](int x, int y, int z) {
    const float* v = &values[((size_t(z) * size_t(size[1]) + size_t(y)) * size_t(size[0]) + size_t(x)) * size_t(channels)];
    return channels == 1 ? Vec4(v[0], v[0], v[0], 1.0f) : Vec4(v[0], v[1], v[2], 1.0f);
  };
  Vec4 sum(0.0f);
  for (int k = 0; k < 8; ++k) {
    const int bx = k & 1, by = (k >> 1) & 1, bz = (k >> 2) & 1;
    const float w = (bx ? f[0] : 1.0f - f[0]) * (by ? f[1] : 1.0f - f[1]) * (bz ? f[2] : 1.0f - f[2]);
    if (w == 0.0f) continue;
    sum += w * entry(bx ? i1[0] : i0[0], by ? i1[1] : i0[1], bz ? i1[2] : i0[2]);
  }
  return sum;
}

}  // namespace glint
