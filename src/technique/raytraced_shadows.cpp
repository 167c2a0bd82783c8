// Ray-traced shadows ("raytraced", and every shadow under --reference): an Embree occlusion ray
// from each shaded point to the light (shading/surface_shader.cpp, TracedVisibility; batched as
// packets of 8 in shade_batch). The module only asks for the frame's BVH: the shader reads
// ShadeContext::tracedShadow and ::tracer, which prepareShading fills from the plan.
#include <fmt/format.h>

#include "plan/render_plan.h"

namespace glint {

namespace {

class RayTracedShadows : public Technique {
 public:
  explicit RayTracedShadows(size_t lights) : lights_(lights) {}
  std::string rayTracingReason() const override { return fmt::format("ray-traced shadows for {} light{}", lights_, lights_ == 1 ? "" : "s"); }
  std::vector<PlannedPass> passes() const override { return {{"trace.shadows", rayTracingReason()}}; }

 private:
  size_t lights_;
};

}  // namespace

std::shared_ptr<const Technique> makeRayTracedShadows(const Scene& scene, const RenderPlan& plan) {
  (void)scene;
  const size_t lights = size_t(std::count(plan.tracedShadow.begin(), plan.tracedShadow.end(), 1));
  return lights ? std::make_shared<RayTracedShadows>(lights) : nullptr;
}

}  // namespace glint
