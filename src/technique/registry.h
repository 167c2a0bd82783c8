// The built-in technique table (techniques.def) and the plan made with it.
#pragma once
#include "plan/render_plan.h"

namespace glint {

const TechniqueRegistry& builtinTechniques();

// makeRenderPlan with the built-in techniques.
inline RenderPlan makeRenderPlan(const Scene& scene) { return makeRenderPlan(scene, builtinTechniques()); }

}  // namespace glint
