// Soft shadows from a depth map for an area light of side L (the side of its equal-area square),
// docs/SOFT_SHADOWS.md. All three read the same perspective faces as hard shadow maps:
//   light-sized PCF: a kernel L wide at the receiver, the penumbra an occluder halfway to the
//     light casts (the fixed-penumbra classic: too wide near contact, too narrow far from it);
//   PCSS (Fernando 2005): the blockers' mean distance d_b over the part of the map the light sees
//     through the point, then a kernel as wide as the penumbra w = L·(d_r − d_b)/d_b;
//   VSM (Donnelly and Lauritzen 2006): the mean μ and variance σ² of the depths under the
//     light-sized kernel from summed-area tables, and Chebyshev's bound σ²/(σ² + (z − μ)²).
// Each tap compares with the receiver's own plane along the tap's ray (as shadow_map.cpp's
// ReceiverPlane), so that a lit plane is lit under every kernel.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>

#include "core/hash.h"
#include "raster/shadow_map.h"

namespace glint {

namespace {

// The receiver's plane through q (normal ng) as seen along the rays of a perspective face, at
// continuous texel coordinates (x, y ∈ [0, res]; texel i spans [i, i + 1)).
struct PlaneDepth {
  const ShadowMapFace& f;
  float nq, nf, nr, nu;  // ng·(q − origin), ng·forward, ng·right, ng·up
  float t;               // the point's own depth: the fallback where the tap's ray misses the plane
  float bias;
  float invRes;

  // t along the ray through (x, y) = nq / (nf + tanHalf·(u·nr + v·nu)); singular where that ray
  // runs parallel to the plane or meets it behind the light (the denominator or the ratio ≤ 0):
  // there, the point's own depth.
  float at(float x, float y) const {
    const float u = 2.0f * x * invRes - 1.0f, v = 1.0f - 2.0f * y * invRes;
    const float B = nf + f.tanHalf * (u * nr + v * nu);
    const float d = nq / B;
    return B != 0.0f && d > 0.0f && std::isfinite(d) ? d : t;
  }
  const float& stored(int x, int y) const {
    const int r = f.resolution;
    return f.distance[size_t(std::clamp(y, 0, r - 1)) * size_t(r) + size_t(std::clamp(x, 0, r - 1))];
  }
  bool lit(int x, int y) const { return at(float(x) + 0.5f, float(y) + 0.5f) - bias <= stored(x, y); }

  // Bilinear PCF: the four texels around (x, y), weighted by distance.
  float bilinear(float x, float y) const {
    const float sx = x - 0.5f, sy = y - 0.5f;
    const float fx0 = std::floor(sx), fy0 = std::floor(sy);
    const int x0 = int(fx0), y0 = int(fy0);
    const float wx = sx - fx0, wy = sy - fy0;
    const float top = (1.0f - wx) * float(lit(x0, y0)) + wx * float(lit(x0 + 1, y0));
    const float bottom = (1.0f - wx) * float(lit(x0, y0 + 1)) + wx * float(lit(x0 + 1, y0 + 1));
    return (1.0f - wy) * top + wy * bottom;
  }

  // A square kernel `width` texels wide around (cx, cy): taps × taps bilinear taps, at most two
  // texels apart while they can be (taps = ⌈width/2⌉, at most maxTaps). A wider kernel has its
  // taps jittered within their cells by a hash of the point (`jitter`), so that a sparse grid
  // leaves noise rather than copies of the occluder's edge.
  float kernel(float cx, float cy, float width, int maxTaps, uint32_t jitter) const {
    if (!(width > 1.0f)) return bilinear(cx, cy);
    width = std::min(width, 2.0f * float(f.resolution));  // a light larger than the map's view (or +∞): the whole map, and ints stay in range
    const int taps = std::clamp(int(std::ceil(width * 0.5f)), 1, maxTaps);
    const float step = width / float(taps), first = -0.5f * width;
    const bool sparse = step > 2.0f;
    float sum = 0.0f;
    for (int j = 0; j < taps; ++j)
      for (int i = 0; i < taps; ++i) {
        float ox = 0.5f, oy = 0.5f;
        if (sparse) {
          jitter = pcgHash(jitter);
          ox = float(jitter & 0xffffu) * (1.0f / 65536.0f);
          oy = float(jitter >> 16) * (1.0f / 65536.0f);
        }
        sum += bilinear(cx + first + (float(i) + ox) * step, cy + first + (float(j) + oy) * step);
      }
    return sum / float(taps * taps);
  }
};

// PCSS's blocker search: `n` × `n` texels over a square `width` texels wide; the mean distance
// of those in front of the receiver's plane (less the bias), or 0 when none is.
float meanBlocker(const PlaneDepth& pd, float cx, float cy, float width, int n, int& blockers) {
  const float step = width / float(n), first = -0.5f * width + 0.5f * step;
  double sum = 0.0;
  blockers = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int x = int(std::floor(cx + first + float(i) * step)), y = int(std::floor(cy + first + float(j) * step));
      const float d = pd.stored(x, y);
      if (!(pd.at(float(x) + 0.5f, float(y) + 0.5f) - pd.bias > d)) continue;
      sum += d;
      ++blockers;
    }
  return blockers ? float(sum / blockers) : 0.0f;
}

// Chebyshev's one-sided bound over the kernel's box, from the moment sums.
float varianceVisibility(const FaceMoments& m, const ShadowMapFace& f, float cx, float cy, float width, float z, float minVariance, float bleeding) {
  const int r = f.resolution;
  const float half = 0.5f * std::clamp(width, 1.0f, 2.0f * float(r));  // NaN-free: width > 0; capped so that the rounding stays in int range
  const int x0 = std::clamp(int(std::lround(cx - half)), 0, r - 1), y0 = std::clamp(int(std::lround(cy - half)), 0, r - 1);
  const int x1 = std::clamp(int(std::lround(cx + half)), x0 + 1, r), y1 = std::clamp(int(std::lround(cy + half)), y0 + 1, r);
  const size_t w = size_t(r) + 1;
  const DVec2 s = m.sums[size_t(y1) * w + size_t(x1)] - m.sums[size_t(y0) * w + size_t(x1)] - m.sums[size_t(y1) * w + size_t(x0)] + m.sums[size_t(y0) * w + size_t(x0)];
  const double area = double(x1 - x0) * double(y1 - y0);  // ≥ 1 by the clamps
  const double mean = s.x / area;
  if (!(double(z) > mean)) return 1.0f;
  const double variance = std::max(s.y / area - mean * mean, double(minVariance));  // cancellation can make it negative
  const double dz = double(z) - mean;
  const double pMax = variance / (variance + dz * dz);  // > 0: variance ≥ minVariance > 0
  // Light-bleeding reduction: bounds below `bleeding` are shadow, the rest rescaled to [0, 1].
  return float(std::clamp((pMax - double(bleeding)) / (1.0 - double(bleeding)), 0.0, 1.0));
}

}  // namespace

void prepareSoftShadow(ShadowMap& map, SoftShadow soft) {
  map.soft = soft;
  if (soft.kind == SoftShadow::Kind::LightPcf) return;  // reads the depths alone
  map.moments.assign(map.faces.size(), {});
  for (size_t k = 0; k < map.faces.size(); ++k) {
    const ShadowMapFace& f = map.faces[k];
    FaceMoments& m = map.moments[k];
    const size_t r = size_t(f.resolution), w = r + 1;
    float nearest = std::numeric_limits<float>::infinity();
    for (size_t i = 0; i < r * r; ++i) nearest = std::min(nearest, f.distance[i]);
    m.nearest = nearest;
    if (soft.kind != SoftShadow::Kind::Vsm) continue;
    // Row prefix sums in parallel, then the column pass row by row (each row adds the one above,
    // in parallel over column blocks: contiguous, where a walk down each column strides a whole
    // row per step). Each entry is a sum of the same terms in the same order whatever the thread
    // count.
    m.sums.resize(w * w);  // huge pages, first touched by the passes below (which write every entry)
    for (size_t x = 0; x < w; ++x) m.sums[x] = DVec2(0.0);
    const double invFar = 1.0 / double(f.far);  // far > 0: fitted to the casters' bounds
    tbb::parallel_for(size_t(0), r, [&](size_t y) {
      DVec2 run(0.0);
      m.sums[(y + 1) * w] = run;
      for (size_t x = 0; x < r; ++x) {
        const float d = f.distance[y * r + x];
        const double z = std::isfinite(d) ? std::min(double(d) * invFar, 1.0) : 1.0;
        run += DVec2(z, z * z);
        m.sums[(y + 1) * w + x + 1] = run;
      }
    });
    tbb::parallel_for(tbb::blocked_range<size_t>(1, w, 512), [&](const tbb::blocked_range<size_t>& cols) {
      for (size_t y = 2; y < w; ++y) {
        DVec2* row = &m.sums[y * w];
        const DVec2* above = &m.sums[(y - 1) * w];
        for (size_t x = cols.begin(); x != cols.end(); ++x) row[x] += above[x];
      }
    });
  }
}

float softShadowVisibility(const ShadowMap& map, size_t face, const Vec3& p, const Vec3& ng, const Vec3& l) {
  const ShadowMapFace& f = map.faces[face];
  const ShadowMapSettings& s = map.settings;
  const float res = float(f.resolution);
  const float t = glm::dot(p - f.origin, f.forward);
  if (f.orthographic || !(t > 0.0f)) return 1.0f;  // behind the light: not in this map
  const float texel = 2.0f * t * f.tanHalf / res;  // one texel's size at the point
  const float scale = t * f.tanHalf;
  const float nx = glm::dot(p - f.origin, f.right) / scale, ny = glm::dot(p - f.origin, f.up) / scale;
  if (!(std::abs(nx) <= 1.0f && std::abs(ny) <= 1.0f)) return 1.0f;
  const float c = std::clamp(glm::dot(ng, l), 0.0f, 1.0f);
  // tan θ, capped at 100 as in the hard lookup (singular at grazing light, c → 0).
  const float tanTheta = c > 0.0f ? std::min(std::sqrt(std::max(0.0f, 1.0f - c * c)) / c, 100.0f) : 100.0f;
  const PlaneDepth pd{f, glm::dot(ng, p - f.origin), glm::dot(ng, f.forward), glm::dot(ng, f.right), glm::dot(ng, f.up), t,
                      (s.bias + s.slopeBias * tanTheta) * texel, 1.0f / res};
  const float cx = (nx + 1.0f) * 0.5f * res, cy = (1.0f - ny) * 0.5f * res;
  const float L = map.soft.lightSide;
  const uint32_t jitter = pcgHash(std::bit_cast<uint32_t>(p.x) ^ pcgHash(std::bit_cast<uint32_t>(p.y) ^ pcgHash(std::bit_cast<uint32_t>(p.z))));
  switch (map.soft.kind) {
    case SoftShadow::Kind::LightPcf: return pd.kernel(cx, cy, L / texel, s.filterTaps, jitter);
    case SoftShadow::Kind::Vsm: {
      // z and the minimum variance in the table's units (distance / far); the floor is a quarter
      // texel's depth, so that a plane facing the light is not its own occluder.
      const float invFar = 1.0f / f.far;
      const float minVariance = (0.25f * texel * invFar) * (0.25f * texel * invFar);
      return varianceVisibility(map.moments[face], f, cx, cy, L / texel, (t - pd.bias) * invFar, minVariance, s.lightBleeding);
    }
    case SoftShadow::Kind::Pcss: {
      // The search square: the light's cross-section, seen from p, at the nearest caster's depth
      // z_n, L·(t − z_n)/z_n wide at the receiver. No caster in front of p: lit.
      const float zn = map.moments[face].nearest;
      if (!(zn < t)) return 1.0f;
      const float search = std::min(L * (t - zn) / zn / texel, res);  // zn > 0: casters lie past the near plane
      int blockers = 0;
      const float db = meanBlocker(pd, cx, cy, std::max(search, 1.0f), s.blockerSearch, blockers);
      if (blockers == 0) return 1.0f;
      if (blockers == s.blockerSearch * s.blockerSearch) return 0.0f;  // the whole cross-section is blocked: umbra
      const float penumbra = L * std::max(t - db, 0.0f) / db;  // db > 0: a stored distance
      return pd.kernel(cx, cy, penumbra / texel, s.filterTaps, jitter);
    }
    case SoftShadow::Kind::None: break;
  }
  return 1.0f;
}

}  // namespace glint
