#include "texture/image_cache.h"

#include "core/file_identity.h"

namespace glint {

std::shared_ptr<const TextureImage> ImageCache::load(const std::string& path, ColorSpaceRequest space, bool asColor, const SourceLocation& where) {
  const std::optional<FileIdentity> file = fileIdentity(path);
  if (!file) return loadTextureImage(path, space, asColor, where);  // not cached: the loader says why it cannot read it
  const Key key{file->path, space, asColor, file->size, file->mtime};
  if (auto it = images_.find(key); it != images_.end()) {
    ++reused_;
    return it->second;
  }
  auto image = loadTextureImage(path, space, asColor, where);
  ++decoded_;
  images_.emplace(key, image);
  return image;
}

}  // namespace glint
