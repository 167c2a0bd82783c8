// The depth-map shadow technique shared by "shadowmap" and the soft modules that read its maps
// differently ("pcss", "vsm"): the maps are drawn alike; SoftShadow::Kind picks the lookup.
#pragma once
#include <memory>
#include <vector>

#include "plan/render_plan.h"
#include "plan/technique.h"
#include "raster/shadow_map.h"

namespace glint {

// Null when `lights` is empty.
std::shared_ptr<const Technique> makeDepthMapShadows(const Scene& scene, std::vector<uint32_t> lights, SoftShadow::Kind soft);

}  // namespace glint
