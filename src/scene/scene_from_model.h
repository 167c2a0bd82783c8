// `glint scene-from MODEL.gltf`: a valid starting scene around a model — the model's own camera
// (or one framing its bounds), a key light with shadows, a fill light, a ground plane just under
// it, optionally an environment — and a summary of what was imported and how.
#pragma once
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace glint {

class GltfCache;

struct SceneFromOptions {
  std::string modelPathFromScene;  // how the scene file names the model (relative to the scene)
  int camera = 0;                  // which of the model's cameras (in node order); −1: frame the bounds
  bool ground = true;              // a ground plane a little below the lowest point
  std::string environmentPath;     // an environment image to light and show (empty: none) …
  std::string environmentPathFromScene;  // … and how the scene names it
  std::string schemaPathFromScene;  // "$schema" (empty: left out)
  uint64_t maxMemoryBytes = 0;      // the model's memory budget; 0: 90 % of the machine's memory
  bool sandbox = false;             // --sandbox: the files the model names may not leave its folder
  // Keeps the loaded model for a later load of the scene (loadScene of a .gltf/.glb reads it once);
  // null: not kept.
  GltfCache* models = nullptr;
};

struct SceneFromResult {
  nlohmann::ordered_json scene;
  std::vector<std::string> summary;  // what was imported and how each material was mapped; what was ignored
};

SceneFromResult sceneFromModel(const std::string& modelPath, const SceneFromOptions& options);

}  // namespace glint
