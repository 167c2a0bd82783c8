// Fuzzes image decoding as a texture sees it (the JPEG and PNG structure checks, then
// OpenImageIO from memory, the header's size charged to a 1 GiB budget before any pixel is
// allocated): any input is an image or an InputError, never a crash or a decompression bomb.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/diagnostics.h"
#include "texture/texture_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<unsigned char> bytes(data, data + size);
  // The decoder is chosen as a glTF image's is: by the bytes' signature (".png" otherwise).
  const bool jpeg = size >= 2 && data[0] == 0xFF && data[1] == 0xD8;
  const bool exr = size >= 4 && data[0] == 0x76 && data[1] == 0x2F && data[2] == 0x31 && data[3] == 0x01;
  glint::MemoryBudget budget(size_t(1) << 30);
  const glint::LoadContext context{nullptr, &budget, nullptr};
  try {
    auto image = glint::decodeTextureImage(bytes, jpeg ? ".jpg" : exr ? ".exr" : ".png", "<fuzz>", glint::ColorSpaceRequest::Auto, true,
                                           glint::SourceLocation{"<fuzz>", 0, 0, ""}, context);
    if (image->width() > 1 || image->height() > 1) (void)image->level(1);  // the mip chain, as a filter would build it
  } catch (const glint::InputError&) {
  }
  return 0;
}
