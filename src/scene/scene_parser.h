// Scene file (JSON, format version 1, schema/scene.schema.json) → Scene.
#pragma once
#include <string>
#include <vector>

#include "scene/json_reader.h"
#include "scene/overrides.h"
#include "scene/scene.h"

namespace glint {

class GltfCache;
class ImageCache;

constexpr int kSceneFormatVersion = 1;
// Film limits: beyond these a scene is refused before anything is allocated.
constexpr int kMaxFilmSide = 16384;

struct ParseOptions {
  std::vector<Override> overrides;
  bool sandbox = false;  // file references may not leave the scene's folder
  // --max-memory: what loading may hold (decoded images, meshes, instances), charged before each
  // allocation (core/memory MemoryBudget); 0: 90 % of the machine's memory.
  uint64_t maxMemoryBytes = 0;
  // Decoded images shared with other loads (a compare sweep's variants); null: decode each file.
  // Images inside glTF files are decoded with their model, and shared with it through `models`.
  ImageCache* images = nullptr;
  // glTF models shared with other loads likewise (their meshes, materials, images); null: read each file.
  GltfCache* models = nullptr;
};

// Reads, overrides, validates and loads everything the scene names (glTF files). Throws
// InputError naming file:line:column and the JSON path on the first problem. A glTF model
// (isModelFile) stands for the starting scene `glint scene-from` writes around it.
Scene loadScene(const std::string& path, const ParseOptions& options = {});
// Whether `path` names a glTF model (.gltf or .glb, any case) rather than a scene file.
bool isModelFile(const std::string& path);

// A compare block's sweep ("vary", "variants", "groups"), read from an object; and a sweep file
// for `glint compare --variants FILE` (the same keys at its top). Throw InputError like loadScene.
std::vector<SweepGroup> parseSweepGroups(ObjectReader& r);
std::vector<SweepGroup> loadSweepFile(const std::string& path);
// Same for a document already in memory; `origin` names it in messages, `baseDir` resolves paths.
Scene parseScene(JsonSource& doc, const std::string& baseDir, const ParseOptions& options = {});

}  // namespace glint
