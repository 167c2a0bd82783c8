// Fuzzes the scene parser with -D overrides: any input is either a scene or a located InputError,
// never a crash, a hang, undefined behaviour or an unexpected exception. Input: optional lines
// "#D key=value" (each a -D override), then the scene's JSON. The parser runs sandboxed in
// scenes/ (file references cannot leave it), then the plan and its memory estimate are made.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/diagnostics.h"
#include "plan/render_plan.h"
#include "scene/json_source.h"
#include "scene/overrides.h"
#include "scene/scene_parser.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  glint::ParseOptions options;
  options.sandbox = true;
  try {
    while (text.rfind("#D ", 0) == 0) {
      const size_t end = text.find('\n');
      options.overrides.push_back(glint::parseOverride(text.substr(3, end == std::string::npos ? std::string::npos : end - 3)));
      text = end == std::string::npos ? std::string() : text.substr(end + 1);
    }
    glint::JsonSource doc = glint::JsonSource::parse(text, "<fuzz>");
    glint::Scene scene = glint::parseScene(doc, std::string(GLINT_SOURCE_DIR) + "/scenes", options);
    glint::RenderPlan plan = glint::makeRenderPlan(scene);
    (void)glint::estimateFrameBytes(scene, plan);
  } catch (const glint::InputError&) {
    // The expected outcome for most inputs: a located error.
  }
  return 0;
}
