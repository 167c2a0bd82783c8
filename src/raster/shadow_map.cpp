#include "raster/shadow_map.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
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

ShadowView shadowViewOf(const Camera& camera, const View& view, int width, int height) {
  ShadowView v;
  const Mat3 axes = Mat3(glm::mat3(camera.worldFromCamera));  // render space is world space translated
  v.right = glm::normalize(axes[0]);
  v.up = glm::normalize(axes[1]);
  v.forward = view.forward;
  v.orthographic = camera.projection == Projection::Orthographic;
  v.tanHalfY = std::tan(glm::radians(camera.fovYDegrees) * 0.5f);
  v.aspect = float(width) / float(std::max(height, 1));
  v.orthoHalfHeight = 0.5f * camera.orthoHeight;
  v.near = camera.near;
  v.far = camera.far;
  v.eyeWorld = -DVec3(view.renderFromWorld[3]);
  return v;
}

namespace {

// The practical split scheme (Zhang et al. 2006): z_i = λ·n·(f/n)^(i/N) + (1 − λ)·(n + (f − n)·i/N).
// n > 0 (the camera's near plane, at least 10⁻⁶ of f): the logarithmic term's singularity at n = 0.
std::vector<float> cascadeSplits(float n, float f, int count, float lambda) {
  std::vector<float> z(size_t(count) + 1);
  n = std::max(n, 1e-6f * f);
  for (int i = 0; i <= count; ++i) {
    const double s = double(i) / count;
    z[size_t(i)] = float(lambda * n * std::pow(double(f) / n, s) + (1.0 - lambda) * (n + (f - n) * s));
  }
  z.front() = n;
  z.back() = f;
  return z;
}

// The eight corners (render space) of the view between depths z0 and z1.
std::array<Vec3, 8> sliceCorners(const ShadowView& v, float z0, float z1) {
  std::array<Vec3, 8> c;
  for (int k = 0; k < 8; ++k) {
    const float z = (k & 4) ? z1 : z0, sx = (k & 1) ? 1.0f : -1.0f, sy = (k & 2) ? 1.0f : -1.0f;
    const float halfH = v.orthographic ? v.orthoHalfHeight : z * v.tanHalfY, halfW = halfH * v.aspect;
    c[size_t(k)] = z * v.forward + sx * halfW * v.right + sy * halfH * v.up;
  }
  return c;
}

// Directional maps fitted to the view: the view's depth range clipped to the scene's, split into
// cascades; each cascade an
// orthographic map around the bounding sphere of its slice of the frustum (its size then does not
// change as the camera turns), its centre snapped to whole texels in world-anchored light
// coordinates (the map does not swim as the camera moves), shrunk to the scene's own square when
// that is smaller; depth from the scene's nearest point towards the light (every caster that can
// shadow the slice) to the slice's farthest receiver.
void fitCascades(const Light& light, const Bounds3& bounds, const ShadowView& v, ShadowMap& map) {
  const ShadowMapSettings& s = light.shadowMap;
  const Vec3 fwd = glm::normalize(light.direction), up = anyPerpendicular(fwd), right = glm::cross(fwd, up);
  const Bounds3 b = bounds.empty() ? Bounds3{Vec3(-1.0f), Vec3(1.0f)} : bounds;
  // The depth range to split: from the camera's near plane (or the scene's bounds, if they start
  // further) to its far plane or the farthest corner of the bounds, whichever is nearer. Distances
  // from the eye, not depths along the view: the splits, and so the cascades' sizes, do not change
  // as the camera turns.
  float farthest = 0.0f;
  Bounds3 light3;  // the scene's bounds in light coordinates (right, up, forward)
  for (int k = 0; k < 8; ++k) {
    const Vec3 c{(k & 1) ? b.hi.x : b.lo.x, (k & 2) ? b.hi.y : b.lo.y, (k & 4) ? b.hi.z : b.lo.z};
    farthest = std::max(farthest, glm::length(c));
    light3.extend(Vec3(glm::dot(c, right), glm::dot(c, up), glm::dot(c, fwd)));
  }
  const float nearest = glm::length(glm::max(glm::max(b.lo, -b.hi), Vec3(0.0f)));  // 0 with the eye inside
  const float n = std::max(v.near, nearest), f = std::max(std::min(v.far, farthest), n * 1.001f + 1e-20f);
  const std::vector<float> z = cascadeSplits(n, f, s.cascades, s.splitLambda);
  const float diag = std::max(glm::length(b.extent()), 1e-20f);
  const float margin = 0.01f * diag;
  const Vec3 sceneCentre = light3.center(), sceneHalf = 0.5f * light3.extent();
  map.viewForward = v.forward;
  for (int i = 0; i < s.cascades; ++i) {
    const std::array<Vec3, 8> corners = sliceCorners(v, z[size_t(i)], z[size_t(i) + 1]);
    Vec3 centre(0.0f);
    for (const Vec3& c : corners) centre += c / 8.0f;
    float radius = 0.0f, deepest = -std::numeric_limits<float>::max();
    for (const Vec3& c : corners) {
      radius = std::max(radius, glm::length(c - centre));
      deepest = std::max(deepest, glm::dot(c, fwd));
    }
    ShadowMapFace face;
    face.orthographic = true;
    face.forward = fwd;
    face.up = up;
    face.right = right;
    face.resolution = s.resolution;
    float cx, cy;
    if (std::max(sceneHalf.x, sceneHalf.y) <= radius) {  // the whole scene is smaller: cover it
      face.halfExtent = std::max(sceneHalf.x, sceneHalf.y) * 1.01f + 1e-20f;
      cx = sceneCentre.x;
      cy = sceneCentre.y;
    } else {
      // Rounded up to a step of an eighth of an octave: a slice's sphere grows and shrinks a little
      // as the camera moves (the scene's extent bounds the splits), and a map whose size did too
      // would move its texel grid; this way it keeps its size, at up to 9 % of its texels.
      face.halfExtent = float(std::exp2(std::ceil(std::log2(double(radius) * 1.01) * 8.0) / 8.0));
      const double texel = 2.0 * double(face.halfExtent) / s.resolution;
      // Snapped in world-anchored coordinates: render space moves with the eye.
      const double ex = glm::dot(v.eyeWorld, DVec3(right)), ey = glm::dot(v.eyeWorld, DVec3(up));
      cx = float(std::floor((glm::dot(centre, right) + ex) / texel) * texel - ex);
      cy = float(std::floor((glm::dot(centre, up) + ey) / texel) * texel - ey);
    }
    const float zNear = light3.lo.z - margin, zFar = std::min(light3.hi.z, deepest) + margin;
    face.origin = cx * right + cy * up + zNear * fwd;
    face.near = 0.5f * margin;
    face.far = std::max(zFar - zNear, face.near * 2.0f);
    map.faces.push_back(std::move(face));
    map.cascadeFar.push_back(z[size_t(i) + 1]);
  }
}

}  // namespace

ShadowMap renderShadowMap(const Light& light, const Vec3& position, const std::vector<ShadowCaster>& casters, const Bounds3& bounds,
                          TriangleBins* reuseBins, const ShadowView* view) {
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
  if (light.type == LightType::Directional && view && light.shadowMap.fit == ShadowMapSettings::Fit::View) {
    fitCascades(light, bounds, *view, map);
  } else if (light.type == LightType::Directional) {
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
// tan θ. Exact depths are not clamped: far from t they are what the plane really is along that ray
// (a plane lit at grazing angles changes depth by hundreds of texels per texel), and on a convex
// receiver the surface lies behind its tangent plane along every tap's ray, so they never shadow
// it; a concave crease can (a tap's ray meets the other surface in front of this one's plane).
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

  // The usual case, decided at the kernel's corners (A and B are linear in the texel, so B keeps
  // its sign over the kernel when it has it at the corners): every tap's ray meets the plane in
  // front of the light. `sign` makes B positive.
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
      ok = ok && B > 0.0f && (f.orthographic || A > 0.0f);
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
        const bool exact = B > 0.0f && (f.orthographic || A > 0.0f) && std::isfinite(A);
        lit += exact ? A <= c * B : t + float(i) * dtdi + float(j) * dtdj <= c;
      }
    }
    return lit;
  }
};

}  // namespace

namespace {

// One face's lookup; `outside` is what a point outside the face's square gets.
float faceVisibility(const ShadowMapFace& f, const ShadowMapSettings& s, const Vec3& p, const Vec3& ng, const Vec3& l, float outside = 1.0f) {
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
  if (!(std::abs(nx) <= 1.0f && std::abs(ny) <= 1.0f)) return outside;  // outside the map: unshadowed, or not covered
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

}  // namespace

float shadowMapVisibility(const ShadowMap& map, const Vec3& p, const Vec3& ng, const Vec3& l) {
  if (map.soft.kind != SoftShadow::Kind::None)
    return softShadowVisibility(map, map.faces.size() == 6 ? size_t(cubeFaceOf(p - map.faces[0].origin)) : 0, p, ng, l);
  if (map.faces.size() == 6) return faceVisibility(map.faces[size_t(cubeFaceOf(p - map.faces[0].origin))], map.settings, p, ng, l);
  if (map.cascadeFar.empty()) return faceVisibility(map.faces[0], map.settings, p, ng, l);
  // Cascades: the first whose depth range holds the point (beyond the last: the last). In the
  // band at a cascade's far end, blend linearly into the next one's lookup. A point outside its
  // cascade's square (a reflection ray's hit out of view) is not covered: kShadowMapNotCovered.
  const float d = glm::dot(p, map.viewForward);
  size_t k = 0;
  while (k + 1 < map.cascadeFar.size() && d > map.cascadeFar[k]) ++k;
  const float v = faceVisibility(map.faces[k], map.settings, p, ng, l, kShadowMapNotCovered);
  if (v < 0.0f || k + 1 == map.cascadeFar.size() || !(map.settings.cascadeBlend > 0.0f)) return v;
  const float start = k == 0 ? 0.0f : map.cascadeFar[k - 1];
  const float band = map.settings.cascadeBlend * (map.cascadeFar[k] - start);
  const float w = band > 0.0f ? (d - (map.cascadeFar[k] - band)) / band : 0.0f;
  if (!(w > 0.0f)) return v;
  const float next = faceVisibility(map.faces[k + 1], map.settings, p, ng, l, kShadowMapNotCovered);
  return next < 0.0f ? v : v + (next - v) * std::min(w, 1.0f);
}

}  // namespace glint
