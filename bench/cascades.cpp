// Cascaded shadow maps' cost per cascade (R10): scenes/compare-shadows-cascades.json at 1920×1080
// with 1, 2, 4 and 8 cascades of 1024² (and the map fitted to the scene), rendered round-robin,
// `rounds` times each so that the machine's drift spreads over all; prints per variant the median
// shadow-map pass ("shadowmap" phase) and whole frame, and the pass's cost per cascade.
//   cascades [rounds]
#include <fmt/format.h>

#include <algorithm>
#include <map>

#include "render/renderer.h"
#include "round_robin.h"
#include "scene/overrides.h"
#include "scene/scene_parser.h"

using namespace glint;

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::max(1, std::atoi(argv[1])) : 7;
  const std::vector<std::pair<std::string, int>> variants = {
      {R"({"technique":"shadowmap","resolution":1024,"fit":"scene"})", 1}, {R"({"technique":"shadowmap","resolution":1024})", 1},
      {R"({"technique":"shadowmap","resolution":1024,"cascades":2})", 2},  {R"({"technique":"shadowmap","resolution":1024,"cascades":4})", 4},
      {R"({"technique":"shadowmap","resolution":1024,"cascades":8})", 8}};
  std::vector<Scene> scenes;
  for (const auto& [shadow, n] : variants) {
    ParseOptions o;
    for (const std::string& d : std::vector<std::string>{"film.width=1920", "film.height=1080", "lights.sun.shadow=" + shadow}) o.overrides.push_back(parseOverride(d));
    scenes.push_back(loadScene(std::string(GLINT_SOURCE_DIR) + "/scenes/compare-shadows-cascades.json", o));
  }
  std::map<size_t, std::vector<double>> pass, frame;
  const auto stats = bench::roundRobin(scenes, rounds);
  for (size_t v = 0; v < scenes.size(); ++v)
    for (const RenderStats& s : stats[v]) {
      pass[v].push_back(s.phase("shadowmap"));
      frame[v].push_back(bench::totalSeconds(s));
    }
  auto median = bench::median;
  fmt::print("| shadow | cascades | shadow-map pass ms | per cascade ms | frame ms |\n|---|---|---|---|---|\n");
  for (size_t v = 0; v < scenes.size(); ++v)
    fmt::print("| {} | {} | {:.2f} | {:.2f} | {:.2f} |\n", variants[v].first, variants[v].second, 1e3 * median(pass[v]), 1e3 * median(pass[v]) / variants[v].second,
               1e3 * median(frame[v]));
  return 0;
}
