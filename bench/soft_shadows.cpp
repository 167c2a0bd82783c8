// Soft shadows' cost (R10): scenes/compare-shadows.json at 1920×1080 with its key light given a
// disk of radius 0.3, each technique at a 1024² map — PCF 5×5 (the hard baseline the issue
// measures against), PCF as wide as the light, PCSS (default and with 6² search, 8² taps), VSM —
// and the ray-traced reference at 8² and 16² rays per point; rendered round-robin,
// `rounds` times each, so that the machine's drift spreads over all. Prints per variant the
// median frame and its ratio to PCF 5×5, and for the references their shadow rays per second
// (the "raster+shade" phase, where they are traced).
//   soft_shadows [rounds]
#include <fmt/format.h>

#include <algorithm>
#include <map>

#include "render/renderer.h"
#include "round_robin.h"
#include "scene/overrides.h"
#include "scene/scene_parser.h"

using namespace glint;

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  struct Variant {
    std::string name, shadow;
    int samples = 0;  // > 0: the reference at samples² rays per point
  };
  const std::vector<Variant> variants = {
      {"PCF 5×5", R"({"technique":"shadowmap","resolution":1024,"pcf":5})"},
      {"PCF as wide as the light", R"({"technique":"shadowmap","resolution":1024,"pcf":"light"})"},
      {"PCSS (4² search, ≤ 4² taps)", R"({"technique":"pcss","resolution":1024})"},
      {"PCSS (6² search, ≤ 8² taps)", R"({"technique":"pcss","resolution":1024,"blocker_search":6,"filter_taps":8})"},
      {"VSM", R"({"technique":"vsm","resolution":1024})"},
      {"reference, 8² rays", R"("raytraced")", 8},
      {"reference, 16² rays", R"("raytraced")", 16}};
  std::vector<Scene> scenes;
  for (const Variant& v : variants) {
    ParseOptions o;
    const std::string area = fmt::format(R"(lights.key.area={{"shape":"disk","radius":0.3,"samples":{}}})", std::max(v.samples, 1));
    for (const std::string& d : std::vector<std::string>{"film.width=1920", "film.height=1080", area, "lights.key.shadow=" + v.shadow})
      o.overrides.push_back(parseOverride(d));
    scenes.push_back(loadScene(std::string(GLINT_SOURCE_DIR) + "/scenes/compare-shadows.json", o));
  }
  std::map<size_t, std::vector<double>> frame, shade;
  std::map<size_t, uint64_t> rays;
  const auto stats = bench::roundRobin(scenes, rounds);
  for (size_t v = 0; v < scenes.size(); ++v)
    for (const RenderStats& s : stats[v]) {
      frame[v].push_back(bench::totalSeconds(s));
      shade[v].push_back(s.phase("raster+shade"));
      rays[v] = s.shadowRays;
    }
  auto median = bench::median;
  const double base = median(frame[0]);
  fmt::print("| variant | frame ms | × PCF 5×5 | shadow rays | Mrays/s |\n|---|---|---|---|---|\n");
  for (size_t v = 0; v < scenes.size(); ++v) {
    const double f = median(frame[v]);
    const std::string rate = variants[v].samples ? fmt::format("{:.1f}", double(rays[v]) / median(shade[v]) * 1e-6) : std::string("—");
    fmt::print("| {} | {:.2f} | {:.2f} | {} | {} |\n", variants[v].name, 1e3 * f, f / base, rays[v], rate);
  }
  return 0;
}
