// Projected planar shadows ("projective", docs/SHADOWS.md): per light, the casters flattened onto
// the receiver's plane by shadowProjectionMatrix (raster/projective_shadow.cpp) and drawn through
// the stencil per tile, where the receiver is the visible surface. The lit mask is the lookup.
#include <fmt/format.h>

#include "technique/screen_shadow_technique.h"

namespace glint {

namespace {

class ProjectiveShadows : public Technique {
 public:
  ProjectiveShadows(const Scene& scene, const RenderPlan& plan) : lights_(lightsUsing(plan, ShadowTechnique::Projective)) {
    for (uint32_t i : lights_) {
      const Light& l = scene.lights[i];
      passes_.push_back({"shadow.projective", fmt::format("light {} casts projected planar shadows onto {}{}", l.name, l.projective.receiver, opaqueCastersNote(plan) + hardFromAreaNote(l)), int(i)});
    }
  }
  std::vector<PlannedPass> passes() const override { return passes_; }
  // Flattened occluders: about two triangles per caster triangle after slab clipping, set up.
  uint64_t frameBytes(const Scene& scene, const RenderPlan&) const override {
    const uint64_t triangles = scene.triangleCount();
    return uint64_t(lights_.size()) * triangles * 2 * (64 + 4 + 12 * 3);
  }
  std::unique_ptr<PreparedTechnique> prepare(Frame& frame) const override {
    return prepareScreenShadowLights(frame, ShadowTechnique::Projective, "shadow.projective.setup");
  }

 private:
  std::vector<uint32_t> lights_;
  std::vector<PlannedPass> passes_;
};

}  // namespace

std::shared_ptr<const Technique> makeProjectiveShadows(const Scene& scene, const RenderPlan& plan) {
  return lightsUsing(plan, ShadowTechnique::Projective).empty() ? nullptr : std::make_shared<ProjectiveShadows>(scene, plan);
}

}  // namespace glint
