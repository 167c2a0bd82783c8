#include "colorio/view_processor.h"

#include <OpenColorIO/OpenColorIO.h>

#include <sstream>

namespace OCIO = OCIO_NAMESPACE;

namespace glint::colorio {
struct Processor {
  OCIO::ConstCPUProcessorRcPtr cpu;
};
}  // namespace glint::colorio

namespace {
constexpr const char* kConfig =
#include "glint_ocio.inc"
    ;
}  // namespace

// Parsing the config is most of a processor's cost (2 of a preview's 3.5 ms): only what needs
// OpenColorIO's values builds one (film/view_transform.cpp).
glint::colorio::Processor* glint_colorio_make_processor(const char* view, std::string* error) {
  try {
    std::istringstream text(kConfig);
    const OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromStream(text);
    const OCIO::DisplayViewTransformRcPtr dv = OCIO::DisplayViewTransform::Create();
    dv->setSrc("Linear Rec.709");
    dv->setDisplay("sRGB");
    dv->setView(view);
    return new glint::colorio::Processor{config->getProcessor(dv)->getDefaultCPUProcessor()};
  } catch (const OCIO::Exception& e) {
    *error = e.what();
    return nullptr;
  }
}

void glint_colorio_apply(const glint::colorio::Processor* processor, float* rgb, size_t pixels) {
  OCIO::PackedImageDesc desc(rgb, long(pixels), 1, 3);
  processor->cpu->apply(desc);
}

void glint_colorio_release(glint::colorio::Processor* processor) { delete processor; }

const char* glint_colorio_version() { return OCIO::GetVersion(); }
