// Ray-traced primary visibility (render.primary = "raytraced"): a whole-frame mode that replaces
// the rasterizer's visibility pass by one camera ray per pixel centre (technique/primary_pass.h),
// shaded as the raster pass shades. The renderer runs its tiles (RenderPlan::rayTracedPrimary:
// no visibility bins are set up); the module lists its pass and asks for the BVH.
#include "plan/render_plan.h"

namespace glint {

namespace {

class RayTracedPrimary : public Technique {
 public:
  std::string rayTracingReason() const override { return "ray-traced primary visibility (render.primary)"; }
  std::vector<PlannedPass> passes() const override {
    return {{"trace.primary", "render.primary is raytraced: one camera ray per pixel instead of the rasterizer"}};
  }
};

}  // namespace

std::shared_ptr<const Technique> makeRayTracedPrimary(const Scene& scene, const RenderPlan& plan) {
  (void)scene;
  return plan.rayTracedPrimary ? std::make_shared<RayTracedPrimary>() : nullptr;
}

}  // namespace glint
