#include "texture/image_cache.h"

#include <filesystem>

namespace glint {

std::shared_ptr<const TextureImage> ImageCache::load(const std::string& path, ColorSpaceRequest space, bool asColor, const SourceLocation& where) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path canonical = fs::weakly_canonical(path, ec);
  const std::string name = ec ? path : canonical.string();
  const uintmax_t size = fs::file_size(name, ec);
  // A file that cannot be inspected is not cached: loadTextureImage reports why it cannot be read.
  if (ec) return loadTextureImage(path, space, asColor, where);
  const long long mtime = fs::last_write_time(name, ec).time_since_epoch().count();
  if (ec) return loadTextureImage(path, space, asColor, where);
  const Key key{name, space, asColor, size, mtime};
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
