// Variance shadow maps ("vsm", Donnelly and Lauritzen 2006; docs/SOFT_SHADOWS.md): the area
// light's depth map turned into summed-area tables of z and z², so that a kernel of any width
// costs four reads; the light-sized kernel, Chebyshev's bound, light-bleeding reduction
// (raster/soft_shadow.cpp). Chosen over EVSM and moment shadow maps because its one filter is
// exact box filtering at any width, with the least state (two moments), and its failure — light
// bleeding where occluders overlap in depth — is the one the sweep can show and the
// light_bleeding cut trades against.
#include "technique/depth_map_shadows.h"

namespace glint {

std::shared_ptr<const Technique> makeVarianceShadows(const Scene& scene, const RenderPlan& plan) {
  return makeDepthMapShadows(scene, lightsUsing(plan, ShadowTechnique::Vsm), SoftShadow::Kind::Vsm);
}

}  // namespace glint
