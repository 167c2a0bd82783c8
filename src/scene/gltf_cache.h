// Loaded glTF models shared by several scene loads: a compare sweep parses one scene per variant,
// and its variants place the same models. A file is read, decoded (its images too) and repaired
// once; every later load of it appends the same meshes (shared, immutable), copies of the same
// materials and textures (whose images are shared) and the same warnings to its own Scene, so the
// Scene is what loadGltf would have built.
//
// Keyed by the opened file's identity (device, inode, size, modification time: a file rewritten
// between loads is read again), the material prefix (the shape's name, which names the materials)
// and the sandbox folder (which decides what the file may read). A reuse still opens the file
// (the sandbox and the regular-file check apply), records the files the first load read and is
// charged the memory the first load was charged. The files a .gltf names (.bin, images)
// are not part of the key: a sweep is one run, and its loads follow one another. Nor is the
// shape's place in the scene file: a replayed warning about an unreadable image inside the model
// names the first load's place, which in a sweep (one scene file) is the same. One loader at a
// time, as ImageCache.
#pragma once
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "scene/gltf_import.h"

namespace glint {

class GltfCache {
 public:
  // loadGltf's result and its additions to `scene`, read from the file on the first request.
  LoadedModel load(const std::string& path, const std::string& prefix, Scene& scene, const SourceLocation& where,
                   const LoadContext& context = {});

  size_t read() const { return read_; }      // files read and decoded
  size_t reused() const { return reused_; }  // loads answered without reading

 private:
  // What one load added to its Scene, with indices relative to where they started (meshes,
  // materials and textures are appended in order, so they are offsets from the Scene's sizes).
  struct Entry {
    LoadedModel model;
    std::vector<std::shared_ptr<const Mesh>> meshes;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    std::vector<std::string> warnings;
    std::vector<FileIdentity> files;  // the buffers and images the model named
    uint64_t bytesCharged = 0;
  };
  using Key = std::tuple<uint64_t, uint64_t, uint64_t, int64_t, std::string, std::string>;
  std::map<Key, Entry> models_;
  size_t read_ = 0, reused_ = 0;
};

}  // namespace glint
