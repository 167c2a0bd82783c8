#include "core/image_module.h"

#include "core/code_module.h"

namespace glint {
namespace {

constexpr CodeModule kImageModule{"image module", "libglint_imageio.so",
#ifdef GLINT_IMAGEIO_BUILD_PATH
                                  GLINT_IMAGEIO_BUILD_PATH,
#else
                                  nullptr,
#endif
                                  "it reads and writes image files through OpenImageIO"};

}  // namespace

void* imageModuleFunction(const char* name) { return codeModuleFunction(kImageModule, name); }

bool imageModuleLoaded() { return codeModuleLoaded(kImageModule); }

}  // namespace glint
