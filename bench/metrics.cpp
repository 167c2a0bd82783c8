// The compare metrics' speed (R11): a 1080p pair (scenes/compare-shadows.json with its shadow map
// against stencil volumes) timed in process — FLIP (flipMap), SSIM (meanSsim of the tone-mapped
// luminance), and compareImages (every metric) — and as a user runs them, a whole process from
// start to exit: `glint diff A B` against OpenImageIO's `idiff A B` on the same files. Interleaved
// round-robin after a warm-up, medians of `rounds` (default 7).
//   metrics [rounds]
#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>

#include "compare/image_files.h"
#include "compare/image_metrics.h"
#include "film/exr_writer.h"
#include "render/renderer.h"
#include "round_robin.h"
#include "scene/overrides.h"
#include "scene/scene_parser.h"

using namespace glint;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::max(1, std::atoi(argv[1])) : 7;
  const fs::path dir = fs::path(GLINT_BUILD_DIR) / "bench-metrics";
  fs::create_directories(dir);
  const std::string a = (dir / "a.exr").string(), b = (dir / "b.exr").string();
  for (const auto& [path, shadow] : {std::pair{a, std::string(R"({"technique":"shadowmap","resolution":1024})")}, std::pair{b, std::string("stencil")}}) {
    ParseOptions o;
    for (const std::string& d : {std::string("film.width=1920"), std::string("film.height=1080"), "lights.key.shadow=" + shadow})
      o.overrides.push_back(parseOverride(d));
    writeExr(renderScene(loadScene(std::string(GLINT_SOURCE_DIR) + "/scenes/compare-shadows.json", o)).film, PixelType::Half, path, {});
  }
  const RgbImage ia = readRgbImage(a), ib = readRgbImage(b);
  const RgbImage ta = toneMap(ia), tb = toneMap(ib);
  std::vector<float> ya(ia.rgb.size() / 3), yb(ya.size());
  for (size_t i = 0; i < ya.size(); ++i) {
    ya[i] = 0.2126f * ta.rgb[3 * i] + 0.7152f * ta.rgb[3 * i + 1] + 0.0722f * ta.rgb[3 * i + 2];
    yb[i] = 0.2126f * tb.rgb[3 * i] + 0.7152f * tb.rgb[3 * i + 1] + 0.0722f * tb.rgb[3 * i + 2];
  }
  const std::string glintDiff = fmt::format("'{}' diff '{}' '{}' > /dev/null", GLINT_BINARY, a, b), idiff = fmt::format("idiff '{}' '{}' > /dev/null", a, b);
  const std::vector<std::pair<std::string, std::function<void()>>> jobs = {
      {"FLIP map (in process)", [&] { (void)flipMap(ta, tb); }},
      {"SSIM (in process)", [&] { (void)meanSsim(ya, yb, ia.width, ia.height); }},
      {"every metric: compareImages (in process)", [&] { (void)compareImages(ia, ib, 0.05); }},
      {"glint diff (process)", [&] { (void)std::system(glintDiff.c_str()); }},
      {"idiff (process)", [&] { (void)std::system(idiff.c_str()); }}};
  std::vector<std::vector<double>> times(jobs.size());
  for (int r = -1; r < rounds; ++r)  // round −1: warm-up, discarded
    for (size_t j = 0; j < jobs.size(); ++j) {
      const auto t0 = std::chrono::steady_clock::now();
      jobs[j].second();
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (r >= 0) times[j].push_back(s);
    }
  fmt::print("| 1920×1080 pair | median ms | min ms |\n|---|---|---|\n");
  for (size_t j = 0; j < jobs.size(); ++j)
    fmt::print("| {} | {:.1f} | {:.1f} |\n", jobs[j].first, 1e3 * bench::median(times[j]), 1e3 * *std::min_element(times[j].begin(), times[j].end()));
  return 0;
}
