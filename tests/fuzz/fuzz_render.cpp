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

#include "render/renderer.h"
#include "core/diagnostics.h"
#include "scene_input.h"
#include "one_thread.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    glint::Scene scene = glint::fuzz::sceneFromFuzzInput(data, size, std::string(GLINT_SOURCE_DIR) + "/scenes");
    scene.film.width = std::min(scene.film.width, 16);
    scene.film.height = std::min(scene.film.height, 16);
    scene.render.supersample = std::min(scene.render.supersample, 2);
    for (glint::Light& l : scene.lights) l.area.samples = std::min(l.area.samples, 4);  // area lights: ≤ 16 rays per point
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
