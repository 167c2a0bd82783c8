// Ray-traced reflections ("raytraced", and every reflection under --reference): the mirror ray is
// traced recursively up to render.max_depth (shading/surface_shader.cpp). Only materials that
// instances use and that reflect anything count. The shader reads ShadeContext::tracedReflection
// and ::tracer, which prepareShading fills from the plan; the module asks for the BVH.
#include <fmt/format.h>

#include "plan/render_plan.h"

namespace glint {

namespace {

class RayTracedReflections : public Technique {
 public:
  RayTracedReflections(size_t materials, int maxDepth) : materials_(materials), maxDepth_(maxDepth) {}
  std::string rayTracingReason() const override {
    return fmt::format("ray-traced reflections on {} material{} (max depth {})", materials_, materials_ == 1 ? "" : "s", maxDepth_);
  }
  std::vector<PlannedPass> passes() const override {
    return {{"trace.reflections", fmt::format("{} material(s) with reflectivity and reflection \"raytraced\"", materials_)}};
  }

 private:
  size_t materials_;
  int maxDepth_;
};

}  // namespace

std::shared_ptr<const Technique> makeRayTracedReflections(const Scene& scene, const RenderPlan& plan) {
  std::vector<char> used(scene.materials.size(), 0);
  for (const Instance& inst : scene.instances) used[inst.material] = 1;
  size_t materials = 0;
  for (size_t i = 0; i < scene.materials.size(); ++i) materials += plan.tracedReflection[i] && used[i];
  return materials ? std::make_shared<RayTracedReflections>(materials, scene.render.maxDepth) : nullptr;
}

}  // namespace glint
