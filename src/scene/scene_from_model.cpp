#include "scene/scene_from_model.h"

#include "scene/gltf_import.h"

namespace glint {

nlohmann::ordered_json sceneFromModel(const std::string& modelPath, const std::string& modelPathFromScene, uint64_t maxMemoryBytes) {
  Scene scratch;
  MemoryBudget budget(maxMemoryBytes ? maxMemoryBytes : defaultMemoryLimit());
  LoadedModel model = loadGltf(modelPath, "model", scratch, SourceLocation{modelPath, 0, 0, ""}, LoadContext{nullptr, &budget, nullptr});
  Bounds3 b = model.bounds;
  if (b.empty()) b.extend(Vec3(-1.0f)), b.extend(Vec3(1.0f));
  Vec3 c = b.center();
  float radius = std::max(0.5f * glm::length(b.extent()), 1e-6f);
  // Frame the bounding sphere with a 40° vertical field of view, from the front and above.
  float dist = radius / std::sin(glm::radians(20.0f)) * 1.1f;
  Vec3 dir = glm::normalize(Vec3(0.5f, 0.45f, 1.0f));
  Vec3 eye = c + dir * dist;
  auto arr = [](Vec3 v) { return nlohmann::ordered_json::array({v.x, v.y, v.z}); };
  nlohmann::ordered_json j;
  j["$schema"] = "https://glint.invalid/schema/scene.schema.json";
  j["glint"] = 1;
  j["film"] = {{"width", 800}, {"height", 600}, {"background", {0.05, 0.05, 0.07}}};
  j["camera"] = {{"type", "perspective"}, {"fov", 40}, {"near", dist * 0.01f}, {"far", dist * 10.0f},
                 {"look_at", {{"eye", arr(eye)}, {"target", arr(c)}, {"up", {0, 1, 0}}}}};
  j["materials"] = {{"ground", {{"diffuse", {0.6, 0.6, 0.6}}, {"ambient", {0.6, 0.6, 0.6}}, {"specular", 0.0}}}};
  j["shapes"] = {{"model", {{"type", "gltf"}, {"file", modelPathFromScene}}}};
  j["objects"] = nlohmann::ordered_json::array(
      {{{"name", "model"}, {"shape", "model"}},
       {{"name", "ground"}, {"shape", {{"type", "plane"}, {"size", radius * 8.0f}}}, {"material", "ground"},
        {"transform", {{"translate", arr(Vec3(c.x, b.lo.y, c.z))}}}}});
  Vec3 key = c + glm::normalize(Vec3(-0.6f, 1.0f, 0.8f)) * dist;
  j["lights"] = nlohmann::ordered_json::array(
      {{{"name", "fill"}, {"type", "ambient"}, {"intensity", 0.25}},
       {{"name", "key"}, {"type", "point"}, {"position", arr(key)}, {"intensity", 1.0}}});
  return j;
}

}  // namespace glint
