#include "plan/render_plan.h"

#include <fmt/format.h>

#include "core/checked_math.h"
#include "raster/clipper.h"
#include "raster/pass_state.h"

namespace glint {

uint64_t estimateFrameBytes(const Scene& scene, const RenderPlan& plan, const PixelWindow& crop) {
  // A crop touches only the film's pages under the 64-pixel tiles it overlaps (rendered whole):
  // the film's pages elsewhere are reserved, never written, and never become memory
  // (core/large_buffer: no zeroing pass). What a strip of a huge frame needs is its strip's.
  const PixelWindow w = crop.within(scene.film.width, scene.film.height);
  const int t = TileGrid::kTileSize;
  const uint64_t touchedWidth = uint64_t(std::min(scene.film.width, (w.x1 + t - 1) / t * t) - w.x0 / t * t);
  const uint64_t touchedHeight = uint64_t(std::min(scene.film.height, (w.y1 + t - 1) / t * t) - w.y0 / t * t);
  const uint64_t pixels = touchedWidth * touchedHeight;
  const uint64_t channels = 3 + (scene.film.alpha ? 1 : 0) + (scene.film.depthAov ? 1 : 0) + (scene.film.normalAov ? 3 : 0);
  uint64_t bytes = pixels * channels * 4;  // the film
  bytes += pixels * channels * (4 + 2);    // EXR staging (float) and the half copy the writer makes
  uint64_t drawTriangles = 0, drawVertices = 0;
  for (const DrawItem& d : plan.draws) {
    drawTriangles += d.mesh->triangleCount();
    drawVertices += d.mesh->positions.size();
  }
  bytes += drawVertices * 20 + drawTriangles * (64 + 4);  // screen vertices; setup triangles and bin entries
  if (plan.needsRayTracing) {
    std::vector<char> counted(scene.meshes.size(), 0);
    for (const Instance& inst : scene.instances) {
      if (counted[inst.mesh]) continue;
      counted[inst.mesh] = 1;
      const Mesh& m = *scene.meshes[inst.mesh];
      bytes += m.positions.size() * 16 + m.triangleCount() * (12 + 96);  // Embree's copy and its BVH
    }
    bytes += scene.instances.size() * 256;
  }
  // What each technique allocates per frame: its own estimate.
  for (const PlanStep& step : plan.steps) bytes = saturatingAdd(bytes, step.technique->frameBytes(scene, plan));
  return bytes;
}

ShadowTechnique effectiveShadow(const Light& light, const RenderSettings& render) {
  if (light.type == LightType::Ambient || light.shadow == ShadowTechnique::None) return ShadowTechnique::None;
  return render.reference ? ShadowTechnique::RayTraced : light.shadow;
}

ReflectionTechnique effectiveReflection(const Material& material, const RenderSettings& render) {
  if (material.reflection == ReflectionTechnique::None) return ReflectionTechnique::None;
  return render.reference ? ReflectionTechnique::RayTraced : material.reflection;
}

namespace {

// "primary=raster; reference=false; shadow[key]=raytraced; reflection[mirror]=raytraced; max_depth=4"
std::string techniqueSummary(const Scene& scene, const RenderPlan& plan) {
  std::vector<char> materialUsed(scene.materials.size(), 0);
  for (const Instance& inst : scene.instances) materialUsed[inst.material] = 1;
  std::string s = fmt::format("primary={}; reference={}", plan.rayTracedPrimary ? "raytraced" : "raster", scene.render.reference);
  for (size_t i = 0; i < scene.lights.size(); ++i)
    if (scene.lights[i].type != LightType::Ambient)
      s += fmt::format("; shadow[{}]={}", scene.lights[i].name,
                       plan.tracedShadow[i]   ? std::string("raytraced")
                       : plan.shadowMapped[i] ? fmt::format("shadowmap({})", scene.lights[i].shadowMap.resolution)
                       : plan.shadowTechnique[i] == ShadowTechnique::Stencil    ? std::string("stencil")
                       : plan.shadowTechnique[i] == ShadowTechnique::Projective ? std::string("projective")
                       : plan.shadowTechnique[i] == ShadowTechnique::Lightmap   ? fmt::format("lightmap({:g})", scene.lights[i].lightmap.density)
                       : plan.shadowTechnique[i] == ShadowTechnique::Pcss       ? fmt::format("pcss({})", scene.lights[i].shadowMap.resolution)
                       : plan.shadowTechnique[i] == ShadowTechnique::Vsm        ? fmt::format("vsm({})", scene.lights[i].shadowMap.resolution)
                                                                                : std::string("none"));
  for (size_t i = 0; i < scene.materials.size(); ++i)
    if (materialUsed[i] && scene.materials[i].reflectivity != Rgb(0.0f))
      s += fmt::format("; reflection[{}]={}", scene.materials[i].name, plan.tracedReflection[i] ? "raytraced" : plan.envmapReflection[i] ? "envmap" : "none");
  return s + fmt::format("; max_depth={}", scene.render.maxDepth);
}

}  // namespace

RenderPlan makeRenderPlan(const Scene& scene, const TechniqueRegistry& registry) {
  RenderPlan plan;
  plan.viewport = {scene.film.width, scene.film.height};
  plan.samplePattern = standardSamplePattern(scene.render.msaa);
  plan.viewport.sampleMin = plan.samplePattern.minOffset();  // bins hold what any sample may see
  plan.viewport.sampleMax = plan.samplePattern.maxOffset();
  plan.view = makeView(scene.camera, scene.film.width, scene.film.height);

  plan.instanceAlphaMask.assign(scene.instances.size(), nullptr);
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    if (std::optional<AlphaMask> mask = alphaMaskOf(scene, scene.materials[inst.material], *scene.meshes[inst.mesh])) {
      plan.alphaMasks.push_back(*mask);
      plan.instanceAlphaMask[i] = &plan.alphaMasks.back();
    }
  }
  for (uint32_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    const Mesh& mesh = *scene.meshes[inst.mesh];
    if (mesh.triangleCount() == 0) continue;
    Mat4 clipFromObject = Mat4(DMat4(plan.view.clipFromRender) * plan.view.renderFromWorld * inst.worldFromObject);
    // Whole-instance frustum culling: all 8 box corners outside one plane.
    uint32_t all = ~0u;
    const Bounds3& b = mesh.bounds;
    for (int k = 0; k < 8; ++k) {
      Vec3 c{(k & 1) ? b.hi.x : b.lo.x, (k & 2) ? b.hi.y : b.lo.y, (k & 4) ? b.hi.z : b.lo.z};
      all &= frustumOutcode(clipFromObject * Vec4(c, 1.0f));
    }
    if (all != 0) { ++plan.instancesCulled; continue; }
    bool mirrored = glm::determinant(DMat3(inst.worldFromObject)) < 0.0;
    plan.draws.push_back({&mesh, clipFromObject, i, scene.materials[inst.material].twoSided, mirrored, nullptr, plan.instanceAlphaMask[i]});
  }

  // The effective technique of every light and material: what the modules below look at.
  for (const Light& l : scene.lights) {
    const ShadowTechnique t = effectiveShadow(l, scene.render);
    plan.tracedShadow.push_back(t == ShadowTechnique::RayTraced);
    plan.shadowMapped.push_back(t == ShadowTechnique::ShadowMap && !scene.instances.empty());
    plan.shadowTechnique.push_back(scene.instances.empty() ? ShadowTechnique::None : t);
  }
  for (const Material& m : scene.materials) {
    const ReflectionTechnique t = effectiveReflection(m, scene.render);
    plan.tracedReflection.push_back(t == ReflectionTechnique::RayTraced && m.reflectivity != Rgb(0.0f) && scene.render.maxDepth > 0);
    plan.envmapReflection.push_back(t == ReflectionTechnique::EnvMap && m.reflectivity != Rgb(0.0f));
  }
  plan.rayTracedPrimary = scene.render.rayTracedPrimary;
  plan.techniqueSummary = techniqueSummary(scene, plan);

  // Visibility comes first: the rasterizer's pass, or the ray-traced primary mode's (its module).
  if (!plan.rayTracedPrimary)
    plan.passes.push_back({"raster.visibility", fmt::format("primary visibility: {} of {} instances in view, depth test reversed-Z, back faces culled unless two-sided",
                                                          plan.draws.size(), scene.instances.size())});
  // The techniques the scene uses, asked in registry order; their passes follow visibility.
  std::vector<std::string> whyRays;
  for (const TechniqueEntry& entry : registry) {
    std::shared_ptr<const Technique> t = entry.make(scene, plan);
    if (!t) continue;
    PlanStep step{entry.name, t, plan.passes.size(), 0};
    for (PlannedPass& p : t->passes()) plan.passes.push_back(std::move(p));
    step.passCount = plan.passes.size() - step.firstPass;
    if (std::string why = t->rayTracingReason(); !why.empty()) whyRays.push_back(std::move(why));
    plan.steps.push_back(std::move(step));
  }
  plan.passes.push_back({"shade", fmt::format("Blinn-Phong with {} lights{}", scene.lights.size(), scene.fog.mode == FogMode::None ? "" : ", fog")});
  if (scene.film.depthAov) plan.passes.push_back({"aov.depth", "film.aovs asks for depth"});
  if (scene.film.normalAov) plan.passes.push_back({"aov.normal", "film.aovs asks for normal"});

  plan.needsRayTracing = !whyRays.empty() && !scene.instances.empty();
  if (plan.needsRayTracing) {
    std::string why;
    for (const auto& w : whyRays) why += (why.empty() ? "" : "; ") + w;
    plan.rayTracingReason = "Embree BVH built: " + why;
  } else {
    plan.rayTracingReason = "no light or material asks for a ray-traced effect: no Embree device, no BVH";
  }
  return plan;
}

}  // namespace glint
