// Fuzzes the whole render of hostile scenes, shrunk to a tiny film: fuzz_scene's input format
// ("#D key=value" lines, then the scene's JSON), parsed sandboxed, then rendered at no more than
// 16×16 pixels, one thread, under a 96 MiB memory limit (so that absurd shadow maps, atlases or
// probes are refused by the estimate, as --max-memory does, rather than attempted). Any input is
// either an InputError (or a RenderError) or a film whose every pixel is finite — never a crash, a hang, undefined
// behaviour, or NaN/Inf in the output.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "app/renderer.h"
#include "core/diagnostics.h"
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
    scene.film.width = std::min(scene.film.width, 16);
    scene.film.height = std::min(scene.film.height, 16);
    scene.render.supersample = std::min(scene.render.supersample, 2);
    glint::RenderOptions render;
    render.threads = 1;
    render.maxMemoryBytes = 96ull << 20;
    glint::RenderResult r = glint::renderScene(scene, render);
    for (const glint::Rgb& c : r.film.color)
      if (!glint::isFinite(c)) std::abort();  // the shade pass must have repaired it
  } catch (const glint::InputError&) {
    // The expected outcome for many inputs: a located error (or the memory limit).
  } catch (const glint::RenderError&) {
    // A clear error the CLI reports (for example Embree refusing a degenerate BVH input).
  }
  return 0;
}
