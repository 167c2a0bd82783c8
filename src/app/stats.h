// --stats: what the render did, as JSON.
#pragma once
#include <nlohmann/json.hpp>

#include "render/renderer.h"

namespace glint {
nlohmann::json statsToJson(const RenderStats& stats, const std::vector<std::pair<std::string, double>>& outerPhases);
}
