// Percentage-closer soft shadows ("pcss", Fernando 2005; docs/SOFT_SHADOWS.md): a depth map from
// the area light's centre, as "shadowmap" draws it, read with a blocker search and a kernel as
// wide as the penumbra the blockers' mean distance predicts (raster/soft_shadow.cpp).
#include "technique/depth_map_shadows.h"

namespace glint {

std::shared_ptr<const Technique> makePcssShadows(const Scene& scene, const RenderPlan& plan) {
  return makeDepthMapShadows(scene, lightsUsing(plan, ShadowTechnique::Pcss), SoftShadow::Kind::Pcss);
}

}  // namespace glint
