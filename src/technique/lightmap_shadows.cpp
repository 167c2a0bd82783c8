// Light maps ("lightmap", docs/SHADOWS.md): per light, an atlas per receiving object whose texels
// hold the light's diffuse factor and visibility, baked with Embree rays (technique/lightmap_bake.h)
// or read from the disk cache. The shader's lookup: ShadeContext::lightmaps[light], by triangle
// and barycentrics (shading/lightmap.h), so ray hits read it too.
#include <fmt/format.h>

#include "core/checked_math.h"
#include "technique/frame.h"
#include "technique/lightmap_bake.h"

namespace glint {

namespace {

class PreparedLightmaps : public PreparedTechnique {
 public:
  std::vector<LightmapJob> jobs;
  uint64_t rays = 0;
  void report(RenderStats& stats, std::vector<PlannedPass>& ownPasses) const override {
    int own = 0, rejected = 0;
    for (const LightmapJob& j : jobs) {
      stats.lightmapsLoaded += j.loaded;
      stats.lightmapsShared += j.shared;
      stats.lightmapsBaked += !j.loaded;
      for (const auto& m : j.maps->perInstance) stats.lightmapTexels += m ? m->texels.size() : 0;
      own += j.texcoord1Used;
      rejected += j.texcoord1Rejected;
    }
    stats.lightmapRays += rays;
    for (PlannedPass& p : ownPasses)
      p.reason += fmt::format(": {} texels; {} light(s) from the cache, {} baked; {} object(s) on their TEXCOORD_1 unwrap{}", stats.lightmapTexels,
                              stats.lightmapsLoaded, stats.lightmapsBaked, own,
                              rejected ? fmt::format(", {} TEXCOORD_1 set(s) not an unwrap (overlapping or outside [0, 1]²): automatic charts", rejected) : "");
  }
};

class LightmapShadows : public Technique {
 public:
  LightmapShadows(const Scene& scene, std::vector<uint32_t> lights) : lights_(std::move(lights)) {
    for (uint32_t i : lights_) {
      const Light& l = scene.lights[i];
      passes_.push_back({"shadow.lightmap", fmt::format("light {} is light-mapped: diffuse lighting and shadows baked with Embree rays at {:g} texels per unit, {}×{} samples per texel, into {} (cached on disk)",
                                                        l.name, l.lightmap.density, l.lightmap.samples, l.lightmap.samples,
                                                        l.lightmap.receivers.empty() ? std::string("every object") : fmt::format("{} object part(s)", l.lightmap.receivers.size())),
                         int(i)});
    }
  }
  std::vector<PlannedPass> passes() const override { return passes_; }
  uint64_t frameBytes(const Scene& scene, const RenderPlan& plan) const override;
  std::unique_ptr<PreparedTechnique> prepare(Frame& frame) const override;

 private:
  std::vector<uint32_t> lights_;
  std::vector<PlannedPass> passes_;
};

// The atlases (at most max_size² texels of 16 bytes per baked object, usually far fewer), and the
// bake's own BVH when the plan has none.
uint64_t LightmapShadows::frameBytes(const Scene& scene, const RenderPlan& plan) const {
  uint64_t bytes = 0;
  for (uint32_t li : lights_) {
    const Light& l = scene.lights[li];
    if (!plan.needsRayTracing)
      for (const Instance& inst : scene.instances) bytes += scene.meshes[inst.mesh]->triangleCount() * (12 + 96) + 256;
    const uint64_t cap = uint64_t(l.lightmap.maxSize) * uint64_t(l.lightmap.maxSize) * 16;
    const uint64_t baked = l.lightmap.receivers.empty() ? scene.instances.size() : l.lightmap.receivers.size();
    // Automatic charts: at least 9 texels per triangle, and twice the area × density² (a
    // triangle's chart is its bounding rectangle), bounded by the cap.
    const double density2 = double(l.lightmap.density) * double(l.lightmap.density);
    for (size_t k = 0; k < baked; ++k) {
      const Instance& inst = scene.instances[l.lightmap.receivers.empty() ? uint32_t(k) : l.lightmap.receivers[k]];
      const Mesh& m = *scene.meshes[inst.mesh];
      double area = 0.0;
      for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        const DVec3 a(inst.worldFromObject * DVec4(DVec3(m.positions[m.indices[t]]), 1.0)), b(inst.worldFromObject * DVec4(DVec3(m.positions[m.indices[t + 1]]), 1.0)),
            c(inst.worldFromObject * DVec4(DVec3(m.positions[m.indices[t + 2]]), 1.0));
        area += 0.5 * glm::length(glm::cross(b - a, c - a));
      }
      const double texels = std::max(double(m.triangleCount()) * 9.0, 2.0 * area * density2);
      bytes = saturatingAdd(bytes, std::min<uint64_t>(cap, uint64_t(std::min(texels * 16.0, 1e18))));
    }
  }
  return bytes;
}

// Atlases, then the disk cache, then a bake of what it lacked (with a BVH of its own, released
// after the bake, when no other pass needs one).
std::unique_ptr<PreparedTechnique> LightmapShadows::prepare(Frame& frame) const {
  auto out = std::make_unique<PreparedLightmaps>();
  out->jobs = prepareLightmaps(frame.scene, frame.plan, frame.shading, frame.options);
  bool bake = false;
  for (const LightmapJob& j : out->jobs) bake |= !j.loaded;
  frame.endPhase("lightmap.prepare");
  if (bake) {
    std::shared_ptr<const RayTracer> tracer = frame.tracer();
    out->rays = bakeLightmaps(out->jobs, frame.scene, frame.shading, *tracer, frame.options);
    frame.endPhase("lightmap.bake");
  }
  for (const LightmapJob& j : out->jobs) frame.shading.lightmaps[j.light] = j.maps.get();
  frame.shading.anyLightmap = !out->jobs.empty();
  return out;
}

}  // namespace

std::shared_ptr<const Technique> makeLightmapShadows(const Scene& scene, const RenderPlan& plan) {
  std::vector<uint32_t> lights = lightsUsing(plan, ShadowTechnique::Lightmap);
  return lights.empty() ? nullptr : std::make_shared<LightmapShadows>(scene, std::move(lights));
}

}  // namespace glint
