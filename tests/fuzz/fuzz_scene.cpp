// Fuzzes the scene parser with -D overrides: any input is either a scene or a located InputError,
// never a crash, a hang, undefined behaviour or an unexpected exception. Input: optional lines
// "#D key=value" (each a -D override), then the scene's JSON. The parser runs sandboxed in
// scenes/ (file references cannot leave it), then the plan and its memory estimate are made.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/diagnostics.h"
#include "scene_input.h"
#include "plan/render_plan.h"
#include "technique/registry.h"
#include "one_thread.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    glint::Scene scene = glint::fuzz::sceneFromFuzzInput(data, size, std::string(GLINT_SOURCE_DIR) + "/scenes");
    glint::RenderPlan plan = glint::makeRenderPlan(scene);
    (void)glint::estimateFrameBytes(scene, plan);
  } catch (const glint::InputError&) {
    // The expected outcome for most inputs: a located error.
  }
  return 0;
}
