#include "raster/shadow_map.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/lanes.h"
#include "scene/view.h"
#include "raster/rasterizer.h"
#include "raster/triangle_setup.h"

namespace glint {

namespace {

// Camera-from-render for a face: rows right, up, −forward; the origin at the face's origin.
Mat4 cameraFromRender(const ShadowMapFace& f) {
  Mat4 m(1.0f);
  for (int c = 0; c < 3; ++c) {
    m[c][0] = f.right[c];
    m[c][1] = f.up[c];
    m[c][2] = -f.forward[c];
  }
  m[3] = Vec4(-glm::dot(f.right, f.origin), -glm::dot(f.up, f.origin), glm::dot(f.forward, f.origin), 1.0f);
  return m;
}

Vec3 anyPerpendicular(const Vec3& f) {
  const Vec3 a = std::abs(f.y) < 0.9f ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
  return glm::normalize(glm::cross(glm::cross(f, a), f)) * -1.0f;  // an "up" roughly towards +Y
}

// shadowDistances' loop (file-local: see shade_batch.cpp on target_clones). The formula is computed
// for every lane and the +∞ picked in, so that the loop vectorises; its ∞ or NaN on those lanes
// (a division by d·(f − n) + n = 0) are discarded.
GLINT_LANE_CLONES void distancesOfDepths(const float* depth, int n, bool orthographic, float near, float far, float* distance) {
  const float none = std::numeric_limits<float>::infinity();
  for (int k = 0; k < n; ++k) {
    const float d = depth[k];
    const float t = orthographic ? far - d * (far - near) : near * far / (d * (far - near) + near);
    distance[k] = pick(d > 0.0f, t, none);
  }
}


void renderFace(ShadowMapFace& f, const std::vector<ShadowCaster>& casters, uint64_t& fragments, TriangleBins& bins) {
  Camera cam;
  cam.projection = f.orthographic ? Projection::Orthographic : Projection::Perspective;
  cam.fovYDegrees = float(glm::degrees(2.0 * std::atan(double(f.tanHalf))));
  cam.orthoHeight = 2.0f * f.halfExtent;
  cam.near = f.near;
  cam.far = f.far;
  const Mat4 clipFromRender = clipFromCamera(cam, 1.0f) * cameraFromRender(f);
  std::vector<DrawItem> draws;
  for (uint32_t i = 0; i < casters.size(); ++i) {
    const ShadowCaster& c = casters[i];
    if (c.mesh->triangleCount() == 0) continue;
    // Both faces cast: a one-sided or open mesh still blocks light (culling would leak light
    // through the back of a single plane).
    draws.push_back({c.mesh, clipFromRender * c.renderFromObject, i, true, mirrors(c.renderFromObject), nullptr, c.alphaMask});
  }
  PassState state;
  state.cullBackFaces = false;
  SetupCounters counters;
  setupAndBinInto(draws, state, Viewport{f.resolution, f.resolution}, counters, bins);
  const bool masked = std::any_of(draws.begin(), draws.end(), [](const DrawItem& d) { return d.alphaMask != nullptr; });
  // Not cleared here: every tile writes all of its texels (+∞ where nothing is), in parallel, so
  // the pages of a large map are first touched by the threads that fill them.
  f.distance.resize(size_t(f.resolution) * size_t(f.resolution));
  const float n = f.near, fa = f.far;
  std::atomic<uint64_t> frags{0};
  const float none = std::numeric_limits<float>::infinity();
  tbb::parallel_for(tbb::blocked_range<int>(0, bins.grid.count(), 1), [&](const tbb::blocked_range<int>& range) {
    std::unique_ptr<TileTarget> vis;  // 32 KiB, reused for the tiles of this range
    for (int tile = range.begin(); tile != range.end(); ++tile) {
      const TileRect r = tileRect(bins.grid, tile);
      if (bins.tileIsEmpty(tile)) {
        for (int y = r.y0; y < r.y1; ++y) std::fill_n(&f.distance[size_t(y) * size_t(f.resolution) + size_t(r.x0)], r.x1 - r.x0, none);
        continue;
      }
      if (!vis) vis = std::make_unique<TileTarget>();
      frags += rasterizeTile(bins, tile, state, *vis, masked ? &draws : nullptr);
      for (int y = r.y0; y < r.y1; ++y)
        shadowDistances(&vis->depth[vis->index(r.x0, y)], r.x1 - r.x0, f.orthographic, n, fa, &f.distance[size_t(y) * size_t(f.resolution) + size_t(r.x0)]);
    }
  });
  fragments += frags;
}

}  // namespace

void shadowDistances(const float* depth, int n, bool orthographic, float near, float far, float* distance) {
  distancesOfDepths(depth, n, orthographic, near, far, distance);
}

int shadowMapFaceCount(const Light& light) {
  // A perspective map covers a spot cone up to 85° (fov 170°); wider spots and point lights need
  // the six faces of a cube.
  if (light.type == LightType::Directional || (light.type == LightType::Spot && light.cutoffDegrees <= 85.0f)) return 1;
  return 6;
}

ShadowMap renderShadowMap(const Light& light, const Vec3& position, const std::vector<ShadowCaster>& casters, const Bounds3& bounds,
                          TriangleBins* reuseBins) {
  ShadowMap map;
  map.settings = light.shadowMap;
  const int res = light.shadowMap.resolution;
  const Vec3 ext = bounds.empty() ? Vec3(1.0f) : bounds.extent();
  const float diag = std::max(glm::length(ext), 1e-20f);
  auto farFrom = [&](const Vec3& o) {
    float far = 0.0f;
    for (int k = 0; k < 8; ++k) {
      Vec3 c{(k & 1) ? bounds.hi.x : bounds.lo.x, (k & 2) ? bounds.hi.y : bounds.lo.y, (k & 4) ? bounds.hi.z : bounds.lo.z};
      far = std::max(far, glm::length(c - o));
    }
    return std::max(far * 1.01f, 1e-20f);
  };
  if (light.type == LightType::Directional) {
    // Orthographic, fitted to the scene's bounds as seen along the light.
    ShadowMapFace f;
    f.orthographic = true;
    f.forward = glm::normalize(light.direction);
    f.up = anyPerpendicular(f.forward);
    f.right = glm::cross(f.forward, f.up);
    const Vec3 c = bounds.empty() ? Vec3(0.0f) : bounds.center();
    f.halfExtent = 0.5f * diag * 1.01f;
    f.origin = c - f.forward * (0.5f * diag * 1.02f);
    f.near = 0.005f * diag;
    f.far = 1.03f * diag;
    f.resolution = res;
    map.faces.push_back(std::move(f));
  } else if (shadowMapFaceCount(light) == 1) {
    ShadowMapFace f;
    f.forward = glm::normalize(light.direction);
    f.up = anyPerpendicular(f.forward);
    f.right = glm::cross(f.forward, f.up);
    f.origin = position;
    f.tanHalf = std::tan(glm::radians(std::max(light.cutoffDegrees, 0.01f)));
    f.far = farFrom(position);
    f.near = f.far * 1e-5f;
    f.resolution = res;
    map.faces.push_back(std::move(f));
  } else {
    // Point lights (and spots wider than 170°): six 90° faces.
    const float far = farFrom(position);
    for (const CubeFaceView& a : kCubeFaceViews) {
      ShadowMapFace f;
      f.forward = a.forward;
      f.up = a.up;
      f.right = glm::cross(f.forward, f.up);
      f.origin = position;
      f.tanHalf = 1.0f;
      f.far = far;
      f.near = far * 1e-5f;
      f.resolution = res;
      map.faces.push_back(std::move(f));
    }
  }
  TriangleBins ownBins;
  TriangleBins& bins = reuseBins ? *reuseBins : ownBins;  // one set-up storage for every face
  for (ShadowMapFace& f : map.faces) renderFace(f, casters, map.fragments, bins);
  return map;
}

namespace {

// Receiver-plane depth per tap (after Isidoro, "Shadow mapping: GPU-based tips and techniques",
// GDC 2006): each tap compares the depth its texel stores — the nearest surface along the ray
// through the texel's centre — with the depth of the receiver's own plane (through q, normal ng)
// along that same ray, so that a lit plane is lit under any kernel. Exactly: perspective rays
// d = forward + tan(fov/2)·(u·right + v·up) from the light give t = (ng·(q − o))/(ng·d);
// orthographic rays start at o + halfExtent·(u·right + v·up) along forward, t = (ng·(q − ray
// start))/(ng·forward); so t_tap = A/B with A and B linear in the texel's (u, v). (A slope
// measured along the map's axis and applied linearly in the tap's offset, as before, is wrong off
// the axis: a spot's or a cube face's taps then shadowed lit planes in bands growing with the
// kernel — 44 % of the light gone at pcf 9 at 80°, R10.)
// The comparison t_tap − bias ≤ stored is made as A ≤ (stored + bias)·B with B > 0 (signs flipped
// together): no division per tap, and an empty texel (stored = +∞) stays lit. Singular where a
// tap's ray runs parallel to the plane (B → 0) or meets it behind the light (perspective A/B ≤ 0):
// that tap falls back to the linear estimate t + i·∂t/∂i + j·∂t/∂j with the slopes capped like
// tan θ. An exact depth is also clamped to within 100 texels per tap of t (the same cap), so that
// a plane seen almost edge-on cannot reach far behind it.
struct ReceiverPlane {
  const ShadowMapFace& f;
  float t, texel, bias;
  float nq, nf, nr, nu;  // ng·(q − origin), ng·forward, ng·right, ng·up
  float k;               // how a ray's offset enters A (orthographic: −halfExtent) or B (tan(fov/2))
  float invRes;
  int px, py, h;         // the kernel's centre texel and half width

  int clampTexel(int i) const { return std::clamp(i, 0, f.resolution - 1); }
  void ratio(int x, int y, float& A, float& B) const {  // t_tap = A/B at texel (x, y), unflipped
    const float along = k * ((float(2 * x + 1) * invRes - 1.0f) * nr + (1.0f - float(2 * y + 1) * invRes) * nu);
    A = f.orthographic ? nq + along : nq;
    B = f.orthographic ? nf : nf + along;
  }

  // The usual case, decided at the kernel's corners (A and B are linear in the texel, so t_tap is
  // monotonic along rows and columns and its extremes are at the corners): every tap's ray meets
  // the plane in front, within the cap of t. `sign` makes B positive.
  bool regular(float& sign) const {
    const int x0 = clampTexel(px - h), x1 = clampTexel(px + h), y0 = clampTexel(py - h), y1 = clampTexel(py + h);
    sign = 0.0f;
    bool ok = true;
    for (const auto& [cx, cy] : {std::pair{x0, y0}, std::pair{x1, y0}, std::pair{x0, y1}, std::pair{x1, y1}}) {
      float A, B;
      ratio(cx, cy, A, B);
      if (sign == 0.0f) sign = B < 0.0f ? -1.0f : 1.0f;
      A *= sign;
      B *= sign;
      ok = ok && B > 0.0f && (f.orthographic || A > 0.0f) && std::abs(A / B - t) <= 100.0f * texel;
    }
    return ok;
  }

  // Then each tap is one multiply and compare: A and B split into a row term and a column term
  // (k·v·nu and k·u·nr), the column terms and clamped columns tabled once (pcf ≤ 15).
  int litRegular(float sign) const {
    constexpr int kMaxTaps = 16;
    float colTerm[kMaxTaps];
    int colX[kMaxTaps];
    const int taps = std::min(2 * h + 1, kMaxTaps);
    for (int i = 0; i < taps; ++i) {
      colX[i] = clampTexel(px - h + i);
      colTerm[i] = sign * k * ((float(2 * colX[i] + 1) * invRes - 1.0f) * nr);
    }
    const float sq = sign * nq, sf = sign * nf;
    int lit = 0;
    for (int j = -h; j <= h; ++j) {
      const int y = clampTexel(py + j);
      const float* row = &f.distance[size_t(y) * size_t(f.resolution)];
      const float rowTerm = sign * k * ((1.0f - float(2 * y + 1) * invRes) * nu);
      for (int i = 0; i < taps; ++i) {
        const float along = rowTerm + colTerm[i];
        const float A = f.orthographic ? sq + along : sq, B = f.orthographic ? sf : sf + along;
        lit += A <= (row[colX[i]] + bias) * B;
      }
    }
    return lit;
  }

  // Near the singular cases, tap by tap.
  int litGeneral() const {
    const float slopeRight = std::abs(nf) > 0.0f ? -nr / nf : 0.0f, slopeUp = std::abs(nf) > 0.0f ? nu / nf : 0.0f;
    const float dtdi = std::clamp(slopeRight, -100.0f, 100.0f) * texel, dtdj = std::clamp(slopeUp, -100.0f, 100.0f) * texel;
    int lit = 0;
    for (int j = -h; j <= h; ++j) {
      const int y = clampTexel(py + j);
      const float* row = &f.distance[size_t(y) * size_t(f.resolution)];
      for (int i = -h; i <= h; ++i) {
        float A, B;
        ratio(clampTexel(px + i), y, A, B);
        if (B < 0.0f) { A = -A; B = -B; }
        const float c = row[clampTexel(px + i)] + bias;  // the tap is lit where its receiver depth ≤ c
        const float cap = 100.0f * texel * float(std::abs(i) + std::abs(j) + 1);
        const bool exact = B > 0.0f && (f.orthographic || A > 0.0f) && std::isfinite(A);
        lit += exact ? (A <= c * B || t + cap <= c) && t - cap <= c : t + float(i) * dtdi + float(j) * dtdj <= c;
      }
    }
    return lit;
  }
};

}  // namespace

float shadowMapVisibility(const ShadowMap& map, const Vec3& p, const Vec3& ng, const Vec3& l) {
  const ShadowMapFace* face = &map.faces[0];
  if (map.faces.size() == 6) face = &map.faces[size_t(cubeFaceOf(p - map.faces[0].origin))];
  const ShadowMapFace& f = *face;
  const ShadowMapSettings& s = map.settings;
  const float res = float(f.resolution);
  float t = glm::dot(p - f.origin, f.forward);
  if (!f.orthographic && !(t > 0.0f)) return 1.0f;  // behind the light: not in this map
  // Size of one texel at the point, in scene units.
  const float texel = f.orthographic ? 2.0f * f.halfExtent / res : 2.0f * t * f.tanHalf / res;
  const Vec3 q = p + ng * (s.normalOffset * texel);
  t = glm::dot(q - f.origin, f.forward);
  if (!f.orthographic && !(t > 0.0f)) return 1.0f;
  const float scale = f.orthographic ? f.halfExtent : t * f.tanHalf;
  const float nx = glm::dot(q - f.origin, f.right) / scale, ny = glm::dot(q - f.origin, f.up) / scale;
  if (!(std::abs(nx) <= 1.0f && std::abs(ny) <= 1.0f)) return 1.0f;  // outside the map: unshadowed
  const float c = std::clamp(glm::dot(ng, l), 0.0f, 1.0f);
  // tan θ = sin/cos, singular at grazing light (cos → 0): capped at 100 (θ ≈ 89.4°). A cap of 20
  // (87°) left acne on a plane lit 1° above its horizon (tests/unit/test_extreme.cpp, case 1).
  const float tanTheta = c > 0.0f ? std::min(std::sqrt(std::max(0.0f, 1.0f - c * c)) / c, 100.0f) : 100.0f;
  const ReceiverPlane plane{f, t, texel, (s.bias + s.slopeBias * tanTheta) * texel,
                            glm::dot(ng, q - f.origin), glm::dot(ng, f.forward), glm::dot(ng, f.right), glm::dot(ng, f.up),
                            f.orthographic ? -f.halfExtent : f.tanHalf, 1.0f / res,
                            std::clamp(int((nx + 1.0f) * 0.5f * res), 0, f.resolution - 1),
                            std::clamp(int((1.0f - ny) * 0.5f * res), 0, f.resolution - 1), s.pcf / 2};
  float sign = 1.0f;
  const int lit = plane.regular(sign) ? plane.litRegular(sign) : plane.litGeneral();
  return float(lit) / float((2 * plane.h + 1) * (2 * plane.h + 1));
}

}  // namespace glint
