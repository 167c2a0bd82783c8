// Shading of one surface point, shared by every way of finding the point: the raster pass's
// visibility buffer, a reflection ray's hit, a ray-traced primary. Blinn-Phong over the lights
// (with ray-traced shadows for the lights that ask for them), plus mirror reflection traced
// recursively up to RenderSettings::maxDepth. Rays that escape return the background colour,
// which is the environment at infinity (R3's environment maps will replace it, on both paths).
#pragma once
#include "plan/render_plan.h"
#include "shading/blinn_phong.h"
#include "raster/sample_pattern.h"
#include "raster/shadow_map.h"
#include "shading/material_eval.h"
#include "shading/lightmap.h"
#include "trace/ray_tracer.h"

namespace glint {

// Per-instance data the shader needs, resolved once per frame (all instances, not only those in
// view: reflection rays reach the rest).
struct InstanceShading {
  const Mesh* mesh;
  const Material* material;
  Mat4 renderFromObject;
  Mat3 normalFromObject;
  bool mirrored;  // the transform reverses winding
  // The view's projection after the double transform, for the interpolation planes
  // (raster/barycentric_planes.h): what a pixel's point is, from the unsnapped vertices.
  DMat4 clipFromObject;
};

struct ShadeContext {
  const Scene* scene = nullptr;
  const View* view = nullptr;
  std::vector<InstanceShading> instances;
  std::vector<uint32_t> drawInstance;      // plan.draws[i].instance
  std::vector<ShadingLight> lights;        // in render space
  std::vector<char> tracedShadow;          // per light
  std::vector<char> tracedReflection;      // per material
  const RayTracer* tracer = nullptr;       // null unless the plan needs rays
  int maxDepth = 0;
  const EnvironmentMap* environment = nullptr;         // null: the film's background colour
  std::vector<const EnvironmentMap*> envmapReflection;  // per material: the map "envmap" reads (null: the environment)
  std::vector<char> envmapReflects;                     // per material: effective technique is EnvMap
  std::vector<const ShadowMap*> shadowMaps;             // per light: its map, null without one
  bool anyShadowMap = false;
  // Per light: its slot in the tile's screen-space shadows (stencil volumes, projected planar
  // shadows), or −1. Points not on the visibility buffer (reflection hits) trace a ray instead
  // when a BVH exists, and are unshadowed otherwise.
  std::vector<int> screenShadowSlot;
  bool anyScreenShadow = false;
  // Per light: its baked light maps (null without). A baked light's diffuse term and shadowing
  // come from the map; its specular term stays per pixel, weighted by the baked visibility.
  std::vector<const LightLightmaps*> lightmaps;
  bool anyLightmap = false;
  bool batchedShading = true;  // the shade pass may use ShadeBatch (shade_batch.h) where it applies
  // Per material, decided once the frame's passes are known (decideMaterialShading, shade_batch.h):
  // whether its pixels go through a ShadeBatch, whether it reads textures, and whether a texture
  // reads the object-space position (a batch interpolates it only then). The shade pass needs it.
  struct MaterialShading { bool batched, textured, objectSpace; };
  std::vector<MaterialShading> materialShading;
  // render.msaa: the samples per pixel and their positions (raster/multisample.h). The ray-traced
  // primaries trace the same positions.
  SamplePattern samplePattern;
};

// Radiance arriving from infinity along `dir`: the environment map, or the background colour.
Rgb environmentRadiance(const ShadeContext& ctx, const Vec3& dir);

// The camera ray through the centre of pixel (px, py), in render space; tMin is the near plane.
struct CameraRay {
  Vec3 origin{0.0f}, dir{0.0f, 0.0f, -1.0f};
  float tMin = 0.0f;
};
CameraRay cameraRay(const ShadeContext& ctx, int px, int py, int width, int height);
// The camera ray through film position (x, y) in pixels from the film's corner (a pixel's centre is
// at px + 0.5): a multisample position.
CameraRay cameraRayAt(const ShadeContext& ctx, float x, float y, int width, int height);

ShadeContext prepareShading(const Scene& scene, const RenderPlan& plan, const RayTracer* tracer);

// A point on a surface in render space. n (shading) and ng (geometric) are unit and face the
// side the point is seen from.
struct SurfaceSample {
  Vec3 position;
  Vec3 normal;
  Vec3 geometricNormal;
  const Material* material;
  float scale = 0.0f;     // largest coordinate magnitude of the triangle, for ray offsets
  bool backFace = false;  // seen from behind (the normals were flipped)
  // Texturing, filled only for textured materials: coordinates with their screen derivatives
  // (zero on reflection hits: those read the finest level) and the UV frame for normal maps.
  TexturePoint texture;
  SurfaceFrame frame;
  // Raster pixels only: the tile's screen-space shadow results at this pixel, lit(slot) =
  // screenLit[slot · screenStride] (null elsewhere).
  const uint8_t* screenLit = nullptr;
  size_t screenStride = 0;
  // Where on its mesh the point is: instance, triangle and barycentrics in the original triangle
  // (light-map lookups). instance is kNoInstance when unknown.
  static constexpr uint32_t kNoInstance = 0xffffffffu;
  uint32_t instance = kNoInstance, primitive = 0;
  Vec3 bary{1.0f / 3.0f};
};

struct TraceCounts {
  uint64_t shadowRays = 0, reflectionRays = 0, primaryRays = 0;
  void add(const TraceCounts& o) { shadowRays += o.shadowRays; reflectionRays += o.reflectionRays; primaryRays += o.primaryRays; }
};

// Where a light's visibility comes from at a point (per light and frame: the same for every
// raster pixel of a tile; `screenMasks` says whether the point has the tile's masks).
enum class VisibilitySource { ShadowMap, ScreenMask, Unshadowed, Ray };
VisibilitySource visibilitySource(const ShadeContext& ctx, size_t light, bool screenMasks);

// The shadow ray from a surface point towards a light: offset along the geometric normal on the
// light's side (relative to the triangle's magnitude `scale`), ending just short of the light.
struct ShadowRay {
  Vec3 origin, dir;
  float tFar;
};
ShadowRay shadowRay(const Vec3& position, const Vec3& geometricNormal, float scale, const Vec3& l, float distance);

// The visibility the shading of `s` uses for light `light` (the visibility AOV): a light map's
// baked value, 1 where the light does not reach or nothing shadows, else lightVisibility.
float surfaceLightVisibility(const ShadeContext& ctx, const SurfaceSample& s, size_t light, TraceCounts& counts);

// Visibility of light `light` from a surface point (1 lit, 0 shadowed, fractions from PCF) by
// the frame's technique for it: its shadow map, the tile's screen-space mask (stencil volumes,
// projected shadows), 1 for a light-mapped light off its baked objects, else a shadow ray when
// the light's shadows are ray-traced. `geometricNormal` is unit, on the side the point is seen
// from; `screenLit`/`screenStride` as in SurfaceSample; `l` unit towards the light at `distance`
// (infinite for directional lights).
float lightVisibility(const ShadeContext& ctx, size_t light, const Vec3& position, const Vec3& geometricNormal, float scale,
                      const uint8_t* screenLit, size_t screenStride, const Vec3& l, float distance, TraceCounts& counts);

// An area light's V by ray tracing: samples² stratified occlusion rays from the point to jittered
// points on the light's face (shading/area_light.h), the fraction that reach it.
float areaLightVisibility(const ShadeContext& ctx, size_t light, const Vec3& position, const Vec3& geometricNormal, float scale, const Vec3& dir,
                          TraceCounts& counts);

// Radiance leaving `s` towards the viewer (unit `toViewer`), before fog. `depth` counts the
// reflection bounces that led here.
Rgb shadeSurface(const ShadeContext& ctx, const SurfaceSample& s, const Vec3& toViewer, int depth, TraceCounts& counts);

// The surface a ray hit, oriented to face the ray.
SurfaceSample surfaceFromHit(const ShadeContext& ctx, const RayHit& hit, const Vec3& rayDir);

}  // namespace glint
