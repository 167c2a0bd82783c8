// Fuzzes the glTF path (Glint's checks, tinygltf, then Glint's import: accessors, nodes,
// materials, embedded images, mesh repair): the input is a .glb or a .gltf (told apart by its
// magic number, as Glint does), loaded as a scene's only object under a 1 GiB memory budget. Any
// input is a scene or a located InputError, never a crash or an allocation past the budget.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/diagnostics.h"
#include "plan/render_plan.h"
#include "technique/registry.h"
#include "scene/json_source.h"
#include "scene/scene_parser.h"
#include "one_thread.h"

namespace {

// The model's directory: made exclusively (mkdtemp: a fixed or guessable name could be planted,
// e.g. as a symlink elsewhere) and removed when the fuzzer exits. Empty if it could not be made.
const std::string& modelDirectory() {
  static const std::string dir = [] {
    std::string name = (std::filesystem::temp_directory_path() / "glint-fuzz-gltf-XXXXXX").string();
    if (!mkdtemp(name.data())) return std::string();
    return name;
  }();
  static const bool removeAtExit = [] {
    return std::atexit([] {
      std::error_code ignored;
      if (!dir.empty()) std::filesystem::remove_all(dir, ignored);
    }) == 0;
  }();
  (void)removeAtExit;
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& dir = modelDirectory();
  if (dir.empty()) return 0;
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
