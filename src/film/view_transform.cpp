#include "film/view_transform.h"

#include <OpenColorIO/OpenColorIO.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/diagnostics.h"

namespace OCIO = OCIO_NAMESPACE;

namespace glint {

namespace {
constexpr const char* kConfig =
#include "glint_ocio.inc"
    ;
}  // namespace

struct ViewTransform::Impl {
  float scale = 1.0f;
  OCIO::ConstCPUProcessorRcPtr cpu;
};

ViewTransform::ViewTransform(DisplayView view, float exposureStops) : impl_(std::make_unique<Impl>()) {
  // 2^stops; the parser bounds stops to ±30, so the scale is finite and non-zero.
  impl_->scale = std::exp2(exposureStops);
  try {
    std::istringstream text(kConfig);
    const OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromStream(text);
    const OCIO::DisplayViewTransformRcPtr dv = OCIO::DisplayViewTransform::Create();
    dv->setSrc("Linear Rec.709");
    dv->setDisplay("sRGB");
    dv->setView(view == DisplayView::Filmic ? "Filmic" : "Standard");
    impl_->cpu = config->getProcessor(dv)->getDefaultCPUProcessor();
  } catch (const OCIO::Exception& e) {
    throw RenderError(std::string("OpenColorIO: the preview's view transform failed: ") + e.what());
  }
}

ViewTransform::~ViewTransform() = default;

void ViewTransform::apply(float* rgb, size_t pixels) const {
  const float scale = impl_->scale;
  for (size_t i = 0; i < 3 * pixels; ++i) rgb[i] = std::isfinite(rgb[i]) ? std::max(0.0f, rgb[i] * scale) : 0.0f;
  OCIO::PackedImageDesc desc(rgb, long(pixels), 1, 3);
  impl_->cpu->apply(desc);
  for (size_t i = 0; i < 3 * pixels; ++i) rgb[i] = std::isfinite(rgb[i]) ? std::clamp(rgb[i], 0.0f, 1.0f) : 0.0f;
}

}  // namespace glint
