// glTF 2.0 (.gltf, .glb, data-URI embedded) through tinygltf, onto Glint's Scene.
// Mapping (documented in docs/GLTF.md):
//   node hierarchy → one Instance per (node, primitive), transforms composed root to leaf;
//   the same glTF mesh under several nodes shares one Glint Mesh (instancing);
//   TRIANGLES / TRIANGLE_STRIP / TRIANGLE_FAN → triangle lists; POINTS and LINES skipped with a warning;
//   missing NORMAL → computed from faces; TEXCOORD_0 kept (float or normalized integers);
//   pbrMetallicRoughness → Blinn-Phong (see materialFromPbr); KHR_lights_punctual → lights.
#pragma once
#include <string>
#include <vector>

#include "core/load_context.h"
#include "scene/scene.h"

namespace glint {

struct ModelPart {
  uint32_t mesh = 0;      // index into Scene::meshes
  int material = -1;      // index into Scene::materials, −1: the model's default material
  DMat4 modelFromMesh{1.0};
  std::string name;
};

// A glTF camera placed by its node (model space), as `glint scene-from` turns it into a scene camera.
struct ModelCamera {
  std::string name;
  bool orthographic = false;
  double yfovRadians = 0.0, aspectRatio = 0.0;  // perspective; aspect 0: not given
  double xmag = 0.0, ymag = 0.0;                // orthographic half extents
  double znear = 0.0, zfar = 0.0;               // zfar 0: infinite (perspective)
  DMat4 modelFromCamera{1.0};                    // looks down its −Z, +Y up (as Glint's cameras)
};

struct LoadedModel {
  std::vector<ModelPart> parts;
  std::vector<Light> lights;  // in model space
  std::vector<ModelCamera> cameras;  // in the order their nodes are reached
  Bounds3 bounds;             // of all parts, in model space
  size_t triangles = 0;
};

// Loads `path`, appending its meshes and materials to `scene` (materials named
// "<prefix>/<glTF name or index>"). Throws InputError (with `where` for context) on a file
// that cannot be read or is malformed beyond repair; repairs are added to scene.warnings.
// Every file is opened through `context` (scene/gltf_files: regular files, beneath its sandbox,
// recorded), and what the model declares (accessor sizes, images, instances) is charged to its
// budget before it is allocated (scene/gltf_accessors).
LoadedModel loadGltf(const std::string& path, const std::string& prefix, Scene& scene, const SourceLocation& where,
                     const LoadContext& context = {});

// The glTF metallic-roughness → Blinn-Phong mapping, exposed for tests.
Material materialFromPbr(const std::string& name, Rgb baseColor, float metallic, float roughness, Rgb emissive, bool doubleSided);

}  // namespace glint
