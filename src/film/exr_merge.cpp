#include "film/exr_merge.h"

#include "core/image_module.h"

namespace glint {

// The merge reads its tiles with OpenImageIO: it runs in the image module (src/imageio/exr_merge.cpp).
MergeSummary mergeExrTiles(const std::vector<std::string>& tiles, const std::string& output) {
  return callImageModule<decltype(mergeExrTiles)>("glint_imageio_merge_exr_tiles", tiles, output);
}

}  // namespace glint
