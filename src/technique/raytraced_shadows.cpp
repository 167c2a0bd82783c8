// Ray-traced shadows ("raytraced", and every shadow under --reference): an Embree occlusion ray
// from each shaded point to the light (shading/surface_shader.cpp, TracedVisibility; batched as
// packets of 8 in shade_batch). The shader reads ShadeContext::tracedShadow and ::tracer, which
// prepareShading fills from the plan, so a single-sampled frame needs no step of this module.
//
// Multisampled (render.msaa), a hard shadow's edge is resolved per sample, as a stencil volume's
// is: each of a pixel's samples traces its own ray from its own point, and the resolve splits the
// pixel's samples by the answers (raster/multisample.h). So the reference's shadow edges are
// antialiased exactly where the screen-space techniques' are, and a comparison differs only by
// technique. The answers are the lights' screen-space masks; ray-traced primaries trace them per
// sample themselves (technique/primary_pass.cpp). Area lights keep one set of rays per fragment:
// their visibility is already a fraction.
#include <fmt/format.h>

#include <atomic>

#include "plan/render_plan.h"
#include "shading/shade_pass.h"
#include "technique/frame.h"

namespace glint {

namespace {

// Whether light i's shadows are traced rays in this frame and hard (one ray per point).
bool hardTracedShadow(const Scene& scene, const RenderPlan& plan, size_t i) {
  const Light& l = scene.lights[i];
  if (l.type == LightType::Ambient || l.area.present()) return false;
  const ShadowTechnique t = plan.shadowTechnique[i];
  // Under ray-traced primaries there is no visibility buffer: screen-space techniques trace too.
  return plan.tracedShadow[i] || (plan.rayTracedPrimary && (t == ShadowTechnique::Stencil || t == ShadowTechnique::Projective));
}

class PreparedSampleShadows : public PreparedTechnique {
 public:
  const ShadeContext* ctx = nullptr;
  std::vector<uint32_t> lights;
  int firstSlot = 0;
  bool rasterFrame = true;
  mutable std::atomic<uint64_t> rays{0};
  bool hasTileStep() const override { return rasterFrame; }
  uint64_t tileStep(const TileStep& t) const override {
    rays += traceSampleShadows(*ctx, t.visibility, t.vis, t.sample, lights, t.lit + size_t(firstSlot) * TileTarget::kPixels).shadowRays;
    return 0;  // rays, not fragments: counted in report
  }
  void report(RenderStats& stats, std::vector<PlannedPass>& ownPasses) const override {
    stats.shadowRays += rays.load();
    for (PlannedPass& p : ownPasses) p.reason += fmt::format("; per sample for {} hard light{} (render.msaa)", lights.size(), lights.size() == 1 ? "" : "s");
  }
};

class RayTracedShadows : public Technique {
 public:
  explicit RayTracedShadows(size_t lights) : lights_(lights) {}
  std::string rayTracingReason() const override { return fmt::format("ray-traced shadows for {} light{}", lights_, lights_ == 1 ? "" : "s"); }
  std::vector<PlannedPass> passes() const override { return {{"trace.shadows", rayTracingReason()}}; }
  // Multisampled only: the hard lights' per-sample rays, as screen-space masks.
  std::unique_ptr<PreparedTechnique> prepare(Frame& frame) const override {
    if (frame.plan.samplePattern.count == 1 || !frame.shading.tracer) return nullptr;
    auto out = std::make_unique<PreparedSampleShadows>();
    for (size_t i = 0; i < frame.scene.lights.size(); ++i)
      if (hardTracedShadow(frame.scene, frame.plan, i) && frame.shading.screenShadowSlot[i] < 0) out->lights.push_back(uint32_t(i));
    if (out->lights.empty()) return nullptr;
    out->ctx = &frame.shading;
    out->rasterFrame = !frame.plan.rayTracedPrimary;
    out->firstSlot = frame.takeScreenSlots(int(out->lights.size()));
    for (size_t k = 0; k < out->lights.size(); ++k) frame.shading.screenShadowSlot[out->lights[k]] = out->firstSlot + int(k);
    frame.shading.anyScreenShadow = true;
    return out;
  }

 private:
  size_t lights_;
};

}  // namespace

std::shared_ptr<const Technique> makeRayTracedShadows(const Scene& scene, const RenderPlan& plan) {
  size_t lights = size_t(std::count(plan.tracedShadow.begin(), plan.tracedShadow.end(), 1));
  if (plan.samplePattern.count > 1)  // and the screen-space lights that trace under ray-traced primaries
    for (size_t i = 0; i < scene.lights.size(); ++i) lights += !plan.tracedShadow[i] && hardTracedShadow(scene, plan, i) ? 1 : 0;
  return lights ? std::make_shared<RayTracedShadows>(lights) : nullptr;
}

}  // namespace glint
