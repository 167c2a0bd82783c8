// Stencil shadow volumes ("stencil", docs/SHADOWS.md): per light, the casters' silhouettes
// extruded to infinity with caps (raster/shadow_volume.cpp), counted per tile in a stencil
// buffer against the tile's visible depth, z-pass or z-fail. Per tile; the lit mask is the lookup.
#include <fmt/format.h>

#include "technique/screen_shadow_technique.h"

namespace glint {

namespace {

class StencilShadows : public Technique {
 public:
  StencilShadows(const Scene& scene, const RenderPlan& plan) : lights_(lightsUsing(plan, ShadowTechnique::Stencil)) {
    for (uint32_t i : lights_) {
      const Light& l = scene.lights[i];
      passes_.push_back({"shadow.stencil", fmt::format("light {} casts stencil shadow volumes ({}, {}-bit wrapping counters){}", l.name,
                                                       l.stencil.mode == StencilMode::Auto    ? "z-pass or z-fail chosen per frame"
                                                       : l.stencil.mode == StencilMode::ZPass ? "z-pass"
                                                                                              : "z-fail",
                                                       l.stencil.bits, opaqueCastersNote(plan) + hardFromAreaNote(l)),
                         int(i)});
    }
  }
  std::vector<PlannedPass> passes() const override { return passes_; }
  // Caps and sides: about four triangles per caster triangle, set up like the camera pass's.
  uint64_t frameBytes(const Scene& scene, const RenderPlan&) const override {
    const uint64_t triangles = scene.triangleCount();
    return uint64_t(lights_.size()) * triangles * 4 * (64 + 4 + 2 * 16);
  }
  std::unique_ptr<PreparedTechnique> prepare(Frame& frame) const override {
    return prepareScreenShadowLights(frame, ShadowTechnique::Stencil, "shadow.stencil.setup");
  }

 private:
  std::vector<uint32_t> lights_;
  std::vector<PlannedPass> passes_;
};

}  // namespace

std::shared_ptr<const Technique> makeStencilShadows(const Scene& scene, const RenderPlan& plan) {
  return lightsUsing(plan, ShadowTechnique::Stencil).empty() ? nullptr : std::make_shared<StencilShadows>(scene, plan);
}

}  // namespace glint
