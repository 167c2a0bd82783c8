// Which passes a scene needs, and why: the flattened, immutable description the renderer
// executes (Tungsten's Scene → TraceableScene step). The plan decides the effective technique per
// light and material, then asks each registered technique module (plan/technique.h) whether the
// scene uses it: the modules it returns, in registry order, are the program the renderer runs,
// and the pass list, the BVH decision and the memory estimate are made from them. Nothing is
// built that no pass uses: no Embree device or BVH without ray-traced effects, no shadow map for a
// light that casts none.
#pragma once
#include "core/pixel_window.h"
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "plan/planned_pass.h"
#include "plan/technique.h"
#include "raster/pass_state.h"
#include "raster/sample_pattern.h"
#include "scene/scene.h"
#include "scene/view.h"

namespace glint {

// A technique the scene uses, with the range of the plan's passes it put there.
struct PlanStep {
  std::string name;  // its registry name
  std::shared_ptr<const Technique> technique;
  size_t firstPass = 0, passCount = 0;  // its entries in RenderPlan::passes
};

struct RenderPlan {
  View view;
  Viewport viewport;
  SamplePattern samplePattern;  // render.msaa's positions; the visibility pass runs once per sample
  std::vector<DrawItem> draws;       // instances that survived instance-level frustum culling
  // Per scene instance: its alpha mask (scene/alpha_mask.h), null for opaque materials; the
  // masks live in `alphaMasks` (a deque: pointers stay valid as it grows and when the plan moves).
  std::vector<const AlphaMask*> instanceAlphaMask;
  std::deque<AlphaMask> alphaMasks;
  size_t instancesCulled = 0;
  PassState visibilityState;
  std::vector<PlanStep> steps;       // the techniques in use, in the order their prepare steps run
  std::vector<PlannedPass> passes;   // visibility, the steps' passes, shading, AOVs
  bool needsRayTracing = false;      // builds an Embree BVH when true (some step asks for it)
  std::string rayTracingReason;
  std::vector<char> tracedShadow;      // per light: effective technique is RayTraced
  std::vector<char> shadowMapped;      // per light: effective technique is ShadowMap
  std::vector<ShadowTechnique> shadowTechnique;  // per light: the effective technique
  std::vector<char> tracedReflection;  // per material: effective technique is RayTraced
  std::vector<char> envmapReflection;  // per material: effective technique is EnvMap
  bool rayTracedPrimary = false;
  std::string techniqueSummary;  // which technique made each effect, for the output's metadata
};

// The technique actually used: a reference render replaces every approximation by RayTraced;
// "none" stays none (the scene asked for no shadow / no reflection).
ShadowTechnique effectiveShadow(const Light& light, const RenderSettings& render);
ReflectionTechnique effectiveReflection(const Material& material, const RenderSettings& render);

// The plan with the techniques of `registry` that the scene uses (technique/registry.h has the
// built-in table, and makeRenderPlan(scene) with it).
RenderPlan makeRenderPlan(const Scene& scene, const TechniqueRegistry& registry);

// The lights whose effective shadow technique is `technique` (what a module's factory asks).
inline std::vector<uint32_t> lightsUsing(const RenderPlan& plan, ShadowTechnique technique) {
  std::vector<uint32_t> out;
  for (uint32_t i = 0; i < plan.shadowTechnique.size(); ++i)
    if (plan.shadowTechnique[i] == technique) out.push_back(i);
  return out;
}

// Bytes the passes of `plan` will allocate (film, output staging, per-frame triangle setup and
// bins, the BVH, and each step's Technique::frameBytes: shadow maps, volumes, flattened occluders,
// light-map atlases, reflection maps), an estimate made before anything is allocated; the meshes
// and textures themselves are already in memory. Refused above --max-memory. With a crop window,
// the film and its staging count only the tiles the window touches.
uint64_t estimateFrameBytes(const Scene& scene, const RenderPlan& plan, const PixelWindow& crop = {});

}  // namespace glint
