// Which passes a scene needs, and why: the flattened, immutable description the renderer
// executes (Tungsten's Scene → TraceableScene step). Nothing is built that no pass uses: no
// Embree device or BVH without ray-traced effects, no shadow map for a light that casts none.
#pragma once
#include <deque>
#include <string>
#include <vector>

#include "plan/view.h"
#include "raster/pass_state.h"
#include "scene/scene.h"

namespace glint {

struct PlannedPass {
  std::string name;    // e.g. "raster.visibility"
  std::string reason;  // why the scene needs it
  int light = -1;      // the light a per-light pass serves (index into Scene::lights), else −1
};

struct RenderPlan {
  View view;
  Viewport viewport;
  std::vector<DrawItem> draws;       // instances that survived instance-level frustum culling
  // Per scene instance: its alpha mask (scene/alpha_mask.h), null for opaque materials; the
  // masks live in `alphaMasks` (a deque: pointers stay valid as it grows and when the plan moves).
  std::vector<const AlphaMask*> instanceAlphaMask;
  std::deque<AlphaMask> alphaMasks;
  size_t instancesCulled = 0;
  PassState visibilityState;
  std::vector<PlannedPass> passes;
  bool needsRayTracing = false;      // builds an Embree BVH when true
  std::string rayTracingReason;
  std::vector<char> tracedShadow;      // per light: effective technique is RayTraced
  std::vector<char> shadowMapped;      // per light: effective technique is ShadowMap
  std::vector<ShadowTechnique> shadowTechnique;  // per light: the effective technique
  bool screenShadows = false;          // some light uses stencil volumes or projected shadows
  std::vector<char> tracedReflection;  // per material: effective technique is RayTraced
  std::vector<char> envmapReflection;  // per material: effective technique is EnvMap
  bool rayTracedPrimary = false;
  std::string techniques;  // which technique made each effect, for the output's metadata
};

// The technique actually used: a reference render replaces every approximation by RayTraced;
// "none" stays none (the scene asked for no shadow / no reflection).
ShadowTechnique effectiveShadow(const Light& light, const RenderSettings& render);
ReflectionTechnique effectiveReflection(const Material& material, const RenderSettings& render);

RenderPlan makeRenderPlan(const Scene& scene);

// Bytes the passes of `plan` will allocate (film, output staging, per-frame triangle setup and
// bins, the BVH, shadow maps, shadow volumes, flattened occluders, light-map atlases), an estimate
// made before anything is allocated; the meshes and textures themselves are already in memory.
// Refused above --max-memory.
uint64_t estimateFrameBytes(const Scene& scene, const RenderPlan& plan);

}  // namespace glint
