// Shadow maps: a depth-only raster pass from the light, and the lookup that decides whether a
// point is lit. The map stores, per texel, the distance along the light's axis to the nearest
// surface (+∞ where there is none), and biases are in texels, the size of one map texel at the
// point, so that they do not depend on the scene's scale:
//   lit  ⇔  t_p − bias ≤ t_map,   bias = (bias + slope_bias · tan θ) · texel,
// θ the angle between the surface normal and the light direction (tan θ capped at 100: at grazing
// light no bias can help, and the light's own n·l term is ≈ 0 there), texel the size of one map
// texel at the point. normal_offset moves the looked-up point along the normal by that many
// texels first. PCF averages pcf × pcf nearest-texel comparisons.
#pragma once
#include <vector>

#include "core/large_buffer.h"
#include "core/math.h"
#include "raster/pass_state.h"
#include "raster/triangle_setup.h"
#include "scene/scene.h"
#include "scene/view.h"

namespace glint {

struct ShadowMapFace {
  Vec3 origin{0.0f};                      // render space
  Vec3 forward{0, 0, -1}, right{1, 0, 0}, up{0, 1, 0};
  bool orthographic = false;
  float tanHalf = 1.0f;                   // perspective: tan(fov / 2)
  float halfExtent = 1.0f;                // orthographic: half width = half height
  float near = 0.01f, far = 100.0f;
  int resolution = 0;
  FrameVector<float> distance;            // resolution², row 0 at the top (+up); huge pages, first touched by the pass
};

// How a map is read for an area light (raster/soft_shadow.cpp, docs/SOFT_SHADOWS.md): PCF with
// the kernel as wide as the light, PCSS's blocker search and variable kernel, or variance
// shadow maps over the face's moment sums. `lightSide`: the side of the light's equal-area square.
struct SoftShadow {
  enum class Kind : uint8_t { None, LightPcf, Pcss, Vsm };
  Kind kind = Kind::None;
  float lightSide = 0.0f;
};

// A variance shadow map's face: summed-area tables of z and z², z = distance/far (empty texels
// at the far plane), (res + 1)² entries in double (a float table loses the variance to
// cancellation past a few hundred texels). Also PCSS's nearest caster distance.
struct FaceMoments {
  FrameVector<DVec2> sums;  // sums[y·(res+1) + x]: over texels [0, x) × [0, y)
  float nearest = 0.0f;     // smallest stored distance (+∞: an empty face)
};

struct ShadowMap {
  ShadowMapSettings settings;
  SoftShadow soft;
  std::vector<FaceMoments> moments;  // per face: "vsm" (sums) and "pcss" (nearest)
  std::vector<ShadowMapFace> faces;  // 1, 6 (±X, ±Y, ±Z) for point lights and wide spots, or one per cascade
  uint64_t fragments = 0;
  // Cascades (directional, fit view): face k covers view depths up to cascadeFar[k] along
  // viewForward (render space, the eye at the origin); empty for the other maps.
  std::vector<float> cascadeFar;
  Vec3 viewForward{0.0f, 0.0f, -1.0f};
};

// The camera as a directional map fitted to the view needs it, in render space (the eye at the
// origin): its axes, projection and frustum, and the eye's world position (texel snapping is done
// in world-anchored coordinates, so that moving the camera does not move the texel grid).
struct ShadowView {
  Vec3 right{1, 0, 0}, up{0, 1, 0}, forward{0, 0, -1};
  bool orthographic = false;
  float tanHalfY = 1.0f, aspect = 1.0f, orthoHalfHeight = 1.0f;
  float near = 0.1f, far = 1000.0f;
  DVec3 eyeWorld{0.0};
};
ShadowView shadowViewOf(const Camera& camera, const View& view, int width, int height);

// One instance as the depth pass sees it.
struct ShadowCaster {
  const Mesh* mesh;
  Mat4 renderFromObject;
  const AlphaMask* alphaMask = nullptr;  // an alpha-masked caster lets light through its cut-outs
};

// 1 (directional; spot up to an 85° cutoff) or 6 (point; wider spot).
int shadowMapFaceCount(const Light& light);

// A face's distances along its axis from `n` rasterized depths: the inverse of plan/view.h's
// reversed-Z projection, perspective d = near(far − t)/((far − near)t) or orthographic
// d = (far − t)/(far − near); +∞ (nothing) where d ≤ 0 (cleared, or at the far plane) or NaN.
void shadowDistances(const float* depth, int n, bool orthographic, float near, float far, float* distance);

// Renders the map of `light` (render-space position, unit direction) over `casters`, whose
// render-space bounds are `sceneBounds` (directional maps are fitted to them). Tiles in parallel.
// The faces' set-up goes into `reuseBins` when given (storage kept for the caller's next maps:
// no fresh pages to fault, as with RenderOptions::reuseBins), else into storage of its own.
// A directional light with fit "view" needs `view` (null: fitted to the scene, as "scene").
ShadowMap renderShadowMap(const Light& light, const Vec3& position, const std::vector<ShadowCaster>& casters, const Bounds3& sceneBounds,
                          TriangleBins* reuseBins = nullptr, const ShadowView* view = nullptr);

// What a map fitted to the view returns for a point outside it (a reflection ray's hit out of the
// camera's view): the caller decides (a shadow ray where a BVH exists, else lit).
constexpr float kShadowMapNotCovered = -1.0f;

// Fraction of the light reaching render-space point `p` with unit geometric normal `ng` on the
// light's side, unit `l` towards the light: 1 lit, 0 shadowed; kShadowMapNotCovered outside a map
// fitted to the view (points outside the other maps are lit).
float shadowMapVisibility(const ShadowMap& map, const Vec3& p, const Vec3& ng, const Vec3& l);

// Sets the map's soft lookup, and fills map.moments where it needs them: the nearest distance
// per face ("pcss", "vsm"), and for "vsm" the moment sums. In parallel over rows; deterministic.
void prepareSoftShadow(ShadowMap& map, SoftShadow soft);

// The soft lookup (map.soft.kind ≠ None): a face's visibility fraction for point `p`, as
// shadowMapVisibility.
float softShadowVisibility(const ShadowMap& map, size_t face, const Vec3& p, const Vec3& ng, const Vec3& l);

}  // namespace glint
