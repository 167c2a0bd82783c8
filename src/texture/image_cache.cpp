#include "texture/image_cache.h"

#include <fmt/format.h>

namespace glint {

std::shared_ptr<const TextureImage> ImageCache::load(const std::string& path, ColorSpaceRequest space, bool asColor, const SourceLocation& where,
                                                     const LoadContext& context) {
  const InputFile file = context.open(path, where);
  const FileIdentity& id = file.identity();
  const Key key{id.device, id.inode, id.size, id.mtimeNs, space, asColor};
  if (auto it = images_.find(key); it != images_.end()) {
    ++reused_;
    const TextureImage& image = *it->second;
    context.charge(textureBytesWithMips(image.width(), image.height(), image.channels(), image.format()),
                   fmt::format("texture \"{}\" (shared, decoded with its mip levels)", path), where);
    return it->second;
  }
  auto image = loadTextureImage(file, space, asColor, where, context);
  ++decoded_;
  images_.emplace(key, image);
  return image;
}

}  // namespace glint
