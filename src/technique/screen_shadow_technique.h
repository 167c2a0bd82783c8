// What the two screen-space shadow modules (stencil volumes, projected planar shadows) share:
// both build their geometry per frame with prepareScreenShadows (raster/screen_shadows.h), take
// one lit mask per light in each tile, and run their stencil passes per tile after the tile's
// visibility pass. The shader's lookup: the tile's lit mask at ShadeContext::screenShadowSlot[light].
#pragma once
#include <string>
#include <vector>

#include "raster/screen_shadows.h"
#include "technique/frame.h"

namespace glint {

class PreparedScreenShadows : public PreparedTechnique {
 public:
  ScreenShadows shadows;
  int firstSlot = 0;
  bool hasTileStep() const override { return !shadows.empty(); }
  uint64_t tileStep(const TileStep& t) const override {
    return resolveScreenShadows(shadows, t.visibility, t.drawInstance, t.tile, t.vis, t.stencil, t.lit + size_t(firstSlot) * TileTarget::kPixels, t.sample);
  }
  // Each light's pass reason gets what its set-up chose and counted.
  void report(RenderStats&, std::vector<PlannedPass>& ownPasses) const override {
    for (const ScreenShadowLight& slot : shadows.lights)
      for (PlannedPass& p : ownPasses)
        if (p.light == int(slot.light)) p.reason += ": " + slot.summary;
  }
};

// Sets up `technique`'s lights (none when primaries are ray traced: there is no visibility buffer
// to run on, and those lights' points trace shadow rays instead, see prepareShading) and binds
// their slots into the shading context.
inline std::unique_ptr<PreparedTechnique> prepareScreenShadowLights(Frame& frame, ShadowTechnique technique, const std::string& phase) {
  if (frame.plan.rayTracedPrimary) return nullptr;
  std::vector<ShadowTechnique> only(frame.plan.shadowTechnique.size(), ShadowTechnique::None);
  for (uint32_t i : lightsUsing(frame.plan, technique)) only[i] = technique;
  auto out = std::make_unique<PreparedScreenShadows>();
  out->shadows = prepareScreenShadows(frame.scene, frame.plan.view, frame.plan.viewport, only);
  out->firstSlot = frame.takeScreenSlots(int(out->shadows.lights.size()));
  for (size_t s = 0; s < out->shadows.lights.size(); ++s) frame.shading.screenShadowSlot[out->shadows.lights[s].light] = out->firstSlot + int(s);
  frame.shading.anyScreenShadow |= !out->shadows.empty();
  frame.endPhase(phase);
  return out;
}

// Stencil volumes and projected shadows are built from triangles, not texels: an alpha-masked
// caster casts them as if opaque (shadow maps and rays cut its holes). Said in their reasons.
inline std::string opaqueCastersNote(const RenderPlan& plan) {
  return plan.alphaMasks.empty() ? std::string()
                                 : fmt::format("; the {} alpha-masked instance(s) cast as opaque (a volume or a flattened occluder is made of triangles, not texels)",
                                               plan.alphaMasks.size());
}

// Nor do they apply to an area light: a volume or a flattened occluder is a yes/no test against
// one point, the light's centre, so the shadows stay hard. Said in their reasons.
inline std::string hardFromAreaNote(const Light& light) {
  return light.area.present() ? "; the area light's shadows stay hard, cast from its centre (a shadow volume has no penumbra: use pcss, vsm, a light map or raytraced)"
                              : std::string();
}

}  // namespace glint
