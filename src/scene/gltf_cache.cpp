#include "scene/gltf_cache.h"

#include <fmt/format.h>

namespace glint {

namespace {
// Shifts a binding's texture index from one Scene's numbering to another's; unbound stays −1.
void shiftTexture(TextureBinding& b, int by) {
  if (b.bound()) b.texture += by;
}
void shiftTextures(Material& m, int by) {
  for (TextureBinding& b : m.maps) shiftTexture(b, by);
  shiftTexture(m.normalMap, by);
  shiftTexture(m.heightMap, by);
}
// Parts name meshes and materials by index; −1 (the model's default material) stays.
void shiftParts(LoadedModel& model, int meshesBy, int materialsBy) {
  for (ModelPart& p : model.parts) {
    p.mesh = uint32_t(int64_t(p.mesh) + meshesBy);
    if (p.material >= 0) p.material += materialsBy;
  }
}
}  // namespace

LoadedModel GltfCache::load(const std::string& path, const std::string& prefix, Scene& scene, const SourceLocation& where,
                            const LoadContext& context) {
  FileIdentity id;
  {
    const InputFile file = InputFile::open(path, context.sandbox, where);  // closed again: loadGltf reopens it on a miss
    id = file.identity();
  }
  const Key key{id.device, id.inode, id.size, id.mtimeNs, prefix, context.sandbox ? context.sandbox->canonical() : std::string()};
  const int meshBase = int(scene.meshes.size()), materialBase = int(scene.materials.size()), textureBase = int(scene.textures.size());

  if (auto it = models_.find(key); it != models_.end()) {
    ++reused_;
    const Entry& e = it->second;
    context.record(id);
    for (const FileIdentity& f : e.files) context.record(f);
    context.charge(e.bytesCharged, fmt::format("glTF {} (shared)", path), where);
    scene.meshes.insert(scene.meshes.end(), e.meshes.begin(), e.meshes.end());
    for (Material m : e.materials) {
      shiftTextures(m, textureBase);
      scene.materials.push_back(std::move(m));
    }
    scene.textures.insert(scene.textures.end(), e.textures.begin(), e.textures.end());
    for (const std::string& w : e.warnings) scene.warnings.add(w);
    LoadedModel model = e.model;
    shiftParts(model, meshBase, materialBase);
    return model;
  }

  const size_t warningBase = scene.warnings.messages.size();
  const uint64_t usedBefore = context.budget ? context.budget->used() : 0;
  std::vector<FileIdentity> files;
  LoadContext recording = context;
  recording.filesRead = &files;
  LoadedModel model = loadGltf(path, prefix, scene, where, recording);  // throws: nothing is cached
  for (const FileIdentity& f : files) context.record(f);
  ++read_;
  Entry e;
  e.files.assign(files.begin() + (files.empty() ? 0 : 1), files.end());  // the first is the model file itself, recorded on every load
  e.bytesCharged = context.budget ? context.budget->used() - usedBefore : 0;
  e.meshes.assign(scene.meshes.begin() + meshBase, scene.meshes.end());
  e.materials.assign(scene.materials.begin() + materialBase, scene.materials.end());
  for (Material& m : e.materials) shiftTextures(m, -textureBase);
  e.textures.assign(scene.textures.begin() + textureBase, scene.textures.end());
  e.warnings.assign(scene.warnings.messages.begin() + ptrdiff_t(warningBase), scene.warnings.messages.end());
  e.model = model;
  shiftParts(e.model, -meshBase, -materialBase);
  models_.emplace(key, std::move(e));
  return model;
}

}  // namespace glint
