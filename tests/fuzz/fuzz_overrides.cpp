// Fuzzes the -D override path on its own (input format: override_input.h). fuzz_scene mutates
// mostly the JSON; here every mutation lands in the override syntax (paths with indices, names,
// brackets, created objects) and in the values it injects into an otherwise valid scene. Any
// input is either a scene or a located InputError, never a crash, hang or undefined behaviour.
#include "core/diagnostics.h"
#include "override_input.h"
#include "plan/render_plan.h"
#include "technique/registry.h"
#include "one_thread.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    glint::Scene s = glint::fuzz::sceneFromOverrideInput(data, size, std::string(GLINT_SOURCE_DIR) + "/scenes");
    glint::RenderPlan plan = glint::makeRenderPlan(s);
    (void)glint::estimateFrameBytes(s, plan);
  } catch (const glint::InputError&) {
    // The expected outcome for most inputs: a located error.
  }
  return 0;
}
