// Fuzzes image decoding as a texture sees it (the JPEG, PNG, Radiance, BMP and PNM structure checks, then the direct
// PNG, JPEG, OpenEXR and Radiance decoders, and OpenImageIO from memory for what they leave; the
// header's size charged to a 1 GiB budget before any pixel is allocated): any input is an image
// or an InputError, never a crash or a decompression bomb. A decoded image is then read as an
// environment would be: its layout resolved unstated and stated as each layout (R8: a stated
// layout that does not fit is an InputError, not a crash), looked up along a few directions and
// (as resolved unstated) converted to tiny maps of every layout.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/diagnostics.h"
#include "texture/environment_layout.h"
#include "texture/image_checks.h"
#include "texture/texture_loader.h"
#include "one_thread.h"

namespace {

void environmentOf(const std::shared_ptr<const glint::TextureImage>& image) {
  std::vector<std::string> stated{""};
  for (const std::string& name : glint::layoutNames()) stated.push_back(name);
  for (const std::string& layout : stated) {
    try {
      const glint::ResolvedLayout r = glint::resolveEnvironmentLayout(*image, layout, "<fuzz>", glint::SourceLocation{"<fuzz>", 0, 0, ""});
      glint::EnvironmentMap env;
      env.layout = r.layout;
      env.image = r.sideBySideCube ? glint::verticalCubeFrom(*image) : image;
      for (const glint::Vec3& d : {glint::Vec3(0, 0, 1), glint::Vec3(0, 0, -1), glint::Vec3(1, 1, 1), glint::Vec3(0, -1, 0)})
        (void)glint::lookupEnvironment(env, d);
      if (layout.empty())  // each layout's conversion once, from the resolved one
        for (const std::string& to : glint::layoutNames()) (void)glint::convertEnvironment(env, glint::layoutFromName(to), 2);
    } catch (const glint::InputError&) {
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<unsigned char> bytes(data, data + size);
  // The decoder is chosen as a texture file's is: by the bytes' signature (".png" otherwise).
  const char* extension = glint::isJpeg(bytes) ? ".jpg" : glint::isExr(bytes) ? ".exr" : glint::isRadiance(bytes) ? ".hdr" : ".png";
  glint::MemoryBudget budget(size_t(1) << 30);
  const glint::LoadContext context{nullptr, &budget, nullptr};
  try {
    auto image = glint::decodeTextureImage(bytes, extension, "<fuzz>", glint::ColorSpaceRequest::Auto, true,
                                           glint::SourceLocation{"<fuzz>", 0, 0, ""}, context);
    if (image->width() > 1 || image->height() > 1) (void)image->level(1);  // the mip chain, as a filter would build it
    if (image->width() <= 64 && image->height() <= 64) environmentOf(image);  // conversions of large images are slow, not different
  } catch (const glint::InputError&) {
  }
  return 0;
}
