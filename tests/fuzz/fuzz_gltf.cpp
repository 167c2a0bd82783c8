// Fuzzes the glTF path (Glint's checks, tinygltf, then Glint's import: accessors, nodes,
// materials, embedded images, mesh repair): the input is a .glb or a .gltf (told apart by its
// magic number, as Glint does), loaded as a scene's only object under a 1 GiB memory budget. Any
// input is a scene or a located InputError, never a crash or an allocation past the budget.
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

#include "core/diagnostics.h"
#include "core/scratch_directory.h"
#include "plan/render_plan.h"
#include "technique/registry.h"
#include "scene/json_source.h"
#include "scene/scene_parser.h"
#include "one_thread.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // The model's directory, removed when the fuzzer exits (a static's destructor).
  static const glint::ScratchDirectory scratch("glint-fuzz-gltf");
  const std::string& dir = scratch.path();
  {
    std::ofstream out(dir + "/model.glb", std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    glint::JsonSource doc = glint::JsonSource::parse(R"({"glint": 1, "objects": [{"shape": {"type": "gltf", "file": "model.glb"}}]})", "<fuzz>");
    glint::ParseOptions options;
    options.maxMemoryBytes = size_t(1) << 30;
    glint::Scene scene = glint::parseScene(doc, dir, options);
    glint::RenderPlan plan = glint::makeRenderPlan(scene);
    (void)glint::estimateFrameBytes(scene, plan);
  } catch (const glint::InputError&) {
  }
  return 0;
}
