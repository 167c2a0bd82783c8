// Writing the output (R12): a 3840×2160 frame of scenes/compare-shadows.json (film.alpha on, no
// AOVs) written as EXR with each compression in half and float, and as the other formats, timed
// against the frame's own render time. Jobs interleaved round-robin after a warm-up; medians (min)
// of `rounds` (default 5); file sizes.
//   exr_write [rounds]
#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>

#include "core/scratch_directory.h"
#include "film/exr_writer.h"
#include "render/renderer.h"
#include "round_robin.h"
#include "scene/overrides.h"
#include "scene/scene_parser.h"

using namespace glint;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  const int rounds = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  const ScratchDirectory scratch("glint-bench-exr-write");
  const fs::path dir = scratch.path();
  ParseOptions o;
  for (const char* d : {"film.width=3840", "film.height=2160"}) o.overrides.push_back(parseOverride(d));
  const Scene scene = loadScene(std::string(GLINT_SOURCE_DIR) + "/scenes/compare-shadows.json", o);
  const Film film = renderScene(scene).film;
  struct Job { std::string name, file; std::function<void(const std::string&)> write; };
  std::vector<Job> jobs;
  jobs.push_back({"render (the frame, for scale)", "", [&](const std::string&) { (void)renderScene(scene); }});
  for (const auto& [type, typeName] : {std::pair{PixelType::Half, "half"}, std::pair{PixelType::Float, "float"}})
    for (const auto& [c, cName] : {std::pair{ExrCompression::Zip, "zip"}, std::pair{ExrCompression::Piz, "piz"}, std::pair{ExrCompression::Dwaa, "dwaa"},
                                   std::pair{ExrCompression::None, "none"}}) {
      const PixelType t = type;
      const ExrCompression cc = c;
      jobs.push_back({fmt::format("EXR {} {}", typeName, cName), fmt::format("{}-{}.exr", typeName, cName),
                      [&film, t, cc](const std::string& path) { writeExr(film, t, path, {}, cc); }});
    }
  for (const char* ext : {"png", "tif", "hdr"}) {
    FilmSettings s = scene.film;
    jobs.push_back({fmt::format("{} ({})", ext, std::string(ext) == "png" ? "8-bit sRGB" : "float"), fmt::format("out.{}", ext),
                    [&film, s](const std::string& path) { writeRenderImage(film, s, path, {}); }});
  }
  std::vector<std::vector<double>> times(jobs.size());
  for (int r = -1; r < rounds; ++r)
    for (size_t j = 0; j < jobs.size(); ++j) {
      const std::string path = jobs[j].file.empty() ? "" : (dir / jobs[j].file).string();
      const auto t0 = std::chrono::steady_clock::now();
      jobs[j].write(path);
      if (r >= 0) times[j].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  const double frame = bench::median(times[0]);
  fmt::print("| 3840×2160, RGBA | median ms (min) | × the frame | file |\n|---|---|---|---|\n");
  for (size_t j = 0; j < jobs.size(); ++j) {
    const std::string path = jobs[j].file.empty() ? "" : (dir / jobs[j].file).string();
    const std::string size = path.empty() ? "" : fmt::format("{:.2f} MB", double(fs::file_size(path)) / 1e6);
    fmt::print("| {} | {:.1f} ({:.1f}) | {:.2f} | {} |\n", jobs[j].name, 1e3 * bench::median(times[j]), 1e3 * *std::min_element(times[j].begin(), times[j].end()),
               bench::median(times[j]) / frame, size);
  }
  fs::remove_all(dir);
  return 0;
}
