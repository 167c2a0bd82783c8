// `glint scene-from MODEL.gltf`: a valid starting scene around a model — a camera framing its
// bounds, a key light, a fill (ambient) light and a ground plane under it.
#pragma once
#include <nlohmann/json.hpp>
#include <cstdint>
#include <string>

namespace glint {
// `modelPathFromScene` is how the scene file will name the model (relative to the scene).
// The model is read with a memory budget of `maxMemoryBytes` (0: 90 % of the machine's memory).
nlohmann::ordered_json sceneFromModel(const std::string& modelPath, const std::string& modelPathFromScene, uint64_t maxMemoryBytes = 0);
}  // namespace glint
