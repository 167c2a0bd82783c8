#include "scene/scene_from_model.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>

#include "scene/gltf_cache.h"
#include "scene/gltf_import.h"
#include "texture/environment_layout.h"
#include "texture/texture_loader.h"

namespace glint {

namespace {

using Json = nlohmann::ordered_json;

Json arr(const Vec3& v) { return Json::array({v.x, v.y, v.z}); }

// The model's camera → the scene's camera and film size (glTF cameras look down −Z with +Y up,
// as Glint's do, so the node's matrix is the camera's transform).
void cameraFrom(const ModelCamera& c, const Bounds3& b, Json& j) {
  Json matrix = Json::array();
  for (int r = 0; r < 4; ++r)
    for (int col = 0; col < 4; ++col) matrix.push_back(c.modelFromCamera[col][r]);  // row by row, as the scene format writes it
  const double size = std::max(double(glm::length(b.extent())), 1e-6);
  const double near = c.znear > 0.0 ? c.znear : size * 1e-3;
  const double far = c.zfar > near ? c.zfar : std::max(near * 1e4, size * 100.0);  // zfar 0: glTF's infinite projection
  double aspect = 4.0 / 3.0;
  if (c.orthographic) {
    j["camera"] = {{"type", "orthographic"}, {"height", std::max(2.0 * c.ymag, 1e-6)}, {"near", c.znear}, {"far", std::max(far, c.znear + 1e-6)},
                   {"transform", {{"matrix", matrix}}}};
    if (c.xmag > 0.0 && c.ymag > 0.0) aspect = c.xmag / c.ymag;
  } else {
    j["camera"] = {{"type", "perspective"}, {"fov", std::clamp(c.yfovRadians * 180.0 / std::numbers::pi, 1.0, 170.0)}, {"near", near}, {"far", far},
                   {"transform", {{"matrix", matrix}}}};
    if (c.aspectRatio > 0.0) aspect = c.aspectRatio;
  }
  const int width = 800, height = std::clamp(int(std::lround(width / std::clamp(aspect, 0.05, 20.0))), 1, 16384);
  j["film"]["width"] = width;
  j["film"]["height"] = height;
}

// A camera framing the bounding sphere with a 40° vertical field of view, from the front and above.
void framingCamera(const Bounds3& b, Json& j) {
  const Vec3 c = b.center();
  const float radius = std::max(0.5f * glm::length(b.extent()), 1e-6f);
  const float dist = radius / std::sin(glm::radians(20.0f)) * 1.1f;
  const Vec3 eye = c + glm::normalize(Vec3(0.5f, 0.45f, 1.0f)) * dist;
  j["camera"] = {{"type", "perspective"}, {"fov", 40}, {"near", dist * 0.01f}, {"far", dist * 10.0f},
                 {"look_at", {{"eye", arr(eye)}, {"target", arr(c)}, {"up", {0, 1, 0}}}}};
}

// The environment's mean radiance over the sphere (Fibonacci directions): the fill light's
// intensity, so the ambient term is what the environment would give a white diffuse surface
// lit from every side.
Rgb meanRadiance(const std::string& path, const LoadContext& context) {
  EnvironmentMap env;
  env.image = loadTextureImage(path, ColorSpaceRequest::Auto, true, SourceLocation{path, 0, 0, ""}, context);
  const ResolvedLayout layout = resolveEnvironmentLayout(*env.image, "", path, SourceLocation{path, 0, 0, ""});
  env.layout = layout.layout;
  if (layout.sideBySideCube) env.image = verticalCubeFrom(*env.image);
  const int n = 4096;
  Rgb sum(0.0f);
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n, r = std::sqrt(std::max(0.0, 1.0 - z * z)), phi = i * std::numbers::pi * (3.0 - std::sqrt(5.0));
    sum += lookupEnvironment(env, Vec3(float(r * std::cos(phi)), float(z), float(r * std::sin(phi))));
  }
  return sum / float(n);
}

std::string describeMaterial(const Material& m) {
  if (m.pbr.enabled) {
    std::vector<std::string> parts;
    if (m.pbr.baseColor.bound()) parts.push_back("base colour");
    if (m.pbr.metallicRoughness.bound()) parts.push_back("metallic-roughness");
    if (m.pbr.occlusion.bound()) parts.push_back("occlusion");
    std::string list;
    for (const auto& p : parts) list += (list.empty() ? "" : ", ") + p;
    return fmt::format("metallic-roughness per point ({}{}textures; factors base [{:.3g}, {:.3g}, {:.3g}], metallic {:.3g}, roughness {:.3g})",
                       list, list.empty() ? "vertex colours, no " : " ", m.pbr.baseColorFactor.x, m.pbr.baseColorFactor.y, m.pbr.baseColorFactor.z,
                       m.pbr.metallicFactor, m.pbr.roughnessFactor);
  }
  return fmt::format("constant: diffuse [{:.3g}, {:.3g}, {:.3g}], specular [{:.3g}, {:.3g}, {:.3g}], shininess {:.4g}", m.diffuse.x, m.diffuse.y,
                     m.diffuse.z, m.specular.x, m.specular.y, m.specular.z, m.shininess);
}

std::vector<std::string> summarize(const std::string& modelPath, const Scene& scratch, const LoadedModel& model, const std::string& cameraNote) {
  std::vector<std::string> out;
  out.push_back(fmt::format("model {}: {} meshes, {} triangles in {} instances, {} textures decoded, {} lights", modelPath, scratch.meshes.size(),
                            model.triangles, model.parts.size(), scratch.textures.size(), model.lights.size()));
  for (const Material& m : scratch.materials) out.push_back(fmt::format("material {}: {}", m.name, describeMaterial(m)));
  out.push_back(cameraNote);
  for (const std::string& w : scratch.warnings.messages) out.push_back("note: " + w);
  return out;
}

}  // namespace

SceneFromResult sceneFromModel(const std::string& modelPath, const SceneFromOptions& o) {
  Scene scratch;
  MemoryBudget budget(o.maxMemoryBytes ? o.maxMemoryBytes : defaultMemoryLimit());
  // The sandbox is the scene's: the folder the scene (here the model) is in.
  std::unique_ptr<Sandbox> sandbox;
  if (o.sandbox) {
    const std::string dir = std::filesystem::path(modelPath).parent_path().string();
    sandbox = std::make_unique<Sandbox>(dir.empty() ? "." : dir);
  }
  const LoadContext context{sandbox.get(), &budget, nullptr};
  // Prefix "model" is the shape the scene names it by, so that a later load of the scene finds it
  // in `models`. The location is "model", not the path: the loader's messages name the file.
  const SourceLocation where{"model", 0, 0, ""};
  LoadedModel model = o.models ? o.models->load(modelPath, "model", scratch, where, context) : loadGltf(modelPath, "model", scratch, where, context);
  Bounds3 b = model.bounds;
  if (b.empty()) b.extend(Vec3(-1.0f)), b.extend(Vec3(1.0f));
  const Vec3 c = b.center();
  const float radius = std::max(0.5f * glm::length(b.extent()), 1e-6f);
  Json j;
  if (!o.schemaPathFromScene.empty()) j["$schema"] = o.schemaPathFromScene;
  j["glint"] = 1;
  j["film"] = {{"width", 800}, {"height", 600}, {"background", {0.05, 0.05, 0.07}}};
  std::string cameraNote;
  if (o.camera >= 0 && size_t(o.camera) < model.cameras.size()) {
    cameraFrom(model.cameras[size_t(o.camera)], b, j);
    cameraNote = fmt::format("camera: the model's camera {} \"{}\" ({} of {})", o.camera, model.cameras[size_t(o.camera)].name,
                             model.cameras[size_t(o.camera)].orthographic ? "orthographic" : "perspective", model.cameras.size());
  } else {
    framingCamera(b, j);
    cameraNote = model.cameras.empty() ? "camera: framing the model's bounds (it has no camera)"
                                       : fmt::format("camera: framing the model's bounds (its {} camera(s) not used)", model.cameras.size());
  }
  j["shapes"] = {{"model", {{"type", "gltf"}, {"file", o.modelPathFromScene}}}};
  j["objects"] = Json::array({{{"name", "model"}, {"shape", "model"}}});
  if (o.ground) {
    // A little below the lowest point (a thousandth of the model's size): a flat model lying on
    // the ground does not z-fight with it.
    j["materials"] = {{"ground", {{"diffuse", {0.6, 0.6, 0.6}}, {"ambient", {0.6, 0.6, 0.6}}, {"specular", 0.0}}}};
    j["objects"].push_back({{"name", "ground"}, {"shape", {{"type", "plane"}, {"size", radius * 8.0f}}}, {"material", "ground"},
                            {"transform", {{"translate", arr(Vec3(c.x, b.lo.y - 1e-3f * radius, c.z))}}}});
  }
  // The key light is directional with a shadow map: shadows without ray tracing (no BVH is built).
  const Vec3 towardsKey = glm::normalize(Vec3(-0.6f, 1.0f, 0.8f));
  Json fill = {{"name", "fill"}, {"type", "ambient"}, {"intensity", 0.25}};
  if (!o.environmentPath.empty()) {
    const Rgb mean = meanRadiance(o.environmentPath, context);
    fill["intensity"] = arr(mean);
    j["environment"] = {{"file", o.environmentPathFromScene}};
  }
  j["lights"] = Json::array({fill, {{"name", "key"}, {"type", "directional"}, {"direction", arr(-towardsKey)}, {"intensity", 1.0},
                                    {"shadow", {{"technique", "shadowmap"}, {"resolution", 2048}}}}});
  SceneFromResult result;
  result.scene = std::move(j);
  result.summary = summarize(modelPath, scratch, model, cameraNote);
  if (!o.environmentPath.empty())
    result.summary.push_back(fmt::format("environment {}: the background, and the fill light's intensity (its mean radiance)", o.environmentPath));
  return result;
}

}  // namespace glint
