// Decoded texture images shared by several scene loads: a compare sweep parses one scene per
// variant, and its variants name the same files. An image is decoded once and every load gets the
// same immutable TextureImage (its mip pyramid, built lazily, is shared too).
//
// Keyed by the opened file's identity (device, inode, size, modification time: a file rewritten
// between loads is decoded again), the colour-space request and whether the image is read as a
// colour (both decide the decoding). Each load still opens the file (so the sandbox and the
// regular-file check apply to it) and is charged the image's memory. One loader at a time: a sweep
// parses its variants in turn.
#pragma once
#include <map>
#include <memory>
#include <string>
#include <tuple>

#include "texture/texture_loader.h"

namespace glint {

class ImageCache {
 public:
  // loadTextureImage's result, decoded on the first request for this key.
  std::shared_ptr<const TextureImage> load(const std::string& path, ColorSpaceRequest space, bool asColor, const SourceLocation& where,
                                           const LoadContext& context = {});

  size_t decoded() const { return decoded_; }  // files decoded
  size_t reused() const { return reused_; }    // requests answered without decoding

 private:
  using Key = std::tuple<uint64_t, uint64_t, uint64_t, int64_t, ColorSpaceRequest, bool>;
  std::map<Key, std::shared_ptr<const TextureImage>> images_;
  size_t decoded_ = 0, reused_ = 0;
};

}  // namespace glint
