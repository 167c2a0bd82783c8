// Whole processes, as a user runs them: from process start to the file on disk. `glint render`
// of bench_scene.h's lit sphere (written as a scene file) beside bench/llvmpipe_render, the same
// image through Mesa's llvmpipe (context, compile, upload, draw, read back, OpenImageIO's EXR
// write); `glint diff` of the two images beside OpenImageIO's idiff; and `glint compare` of a
// 2-variant sweep, alone. Processes alternate round by round (these VMs drift), llvmpipe with
// LP_NUM_THREADS=2 and Glint on all cores; each row reports the median and the spread (min–max)
// of wall times, and Glint's own phases from --stats.
//
//   process_vs_llvmpipe [--rounds N] [--cases 1080:200,1080:1000,1080:2000,2160:200,2160:1000]
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/scratch_directory.h"

extern char** environ;
namespace fs = std::filesystem;

namespace {

double runSeconds(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) != 0) {
    std::fprintf(stderr, "cannot run %s\n", argv[0]);
    std::exit(1);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  posix_spawn_file_actions_destroy(&fa);
  if (!WIFEXITED(status) || (WEXITSTATUS(status) != 0 && args[1] != "diff" && args[0].find("idiff") == std::string::npos)) {
    std::fprintf(stderr, "%s failed\n", args[0].c_str());
    std::exit(1);
  }
  return s;
}

struct Series {
  std::vector<double> v;
  double median() const { auto s = v; std::sort(s.begin(), s.end()); return s[s.size() / 2]; }
  std::string text(double scale = 1e3) const {
    auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    char b[96];
    std::snprintf(b, sizeof b, "%.0f (%.0f–%.0f)", median() * scale, *lo * scale, *hi * scale);
    return b;
  }
};

// The scene file bench_scene.h builds in code (a half-float film: `glint render`'s default output).
std::string sceneJson(int width, int height, int tessellation) {
  std::ostringstream s;
  s << R"({"glint": 1, "film": {"width": )" << width << R"(, "height": )" << height << R"(, "background": [0, 0, 0]},
  "camera": {"fov": 45, "near": 0.1, "far": 100, "look_at": {"eye": [0, 0, 3.3], "target": [0, 0, 0]}},
  "materials": {"m": {"ambient": [0.1, 0.1, 0.1], "diffuse": [0.7, 0.6, 0.5], "specular": [0.5, 0.5, 0.5], "shininess": 32}},
  "shapes": {"s": {"type": "sphere", "radius": 1, "tessellation": )" << tessellation << R"(}},
  "objects": [{"shape": "s", "material": "m"}],
  "lights": [{"type": "ambient", "intensity": 0.2},
             {"type": "spot", "position": [2, 3, 4], "target": [0, 0, 0], "cutoff": 40, "exponent": 15,
              "attenuation": {"constant": 1, "linear": 0, "quadratic": 0.05}}],
  "fog": {"mode": "exp", "density": 0.1, "color": [0, 0, 0]}})";
  return s.str();
}

std::map<std::string, double> phases(const std::string& statsPath) {
  std::ifstream in(statsPath);
  const nlohmann::json j = nlohmann::json::parse(in);
  std::map<std::string, double> p;
  for (const auto& q : j.at("phases")) p[q.at("name").get<std::string>()] = q.at("seconds").get<double>();
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  int rounds = 5;
  std::string cases = "1080:200,1080:1000,1080:2000,2160:200,2160:1000";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::string(argv[i]) == "--rounds") rounds = std::atoi(argv[i + 1]);
    if (std::string(argv[i]) == "--cases") cases = argv[i + 1];
  }
  setenv("LP_NUM_THREADS", "2", 1);
  const glint::ScratchDirectory scratch("glint-process-bench");  // the scenes and images
  const std::string glint = GLINT_BINARY, llvmpipe = LLVMPIPE_RENDER, dir = scratch.path();
  struct Case { int h, t; Series glint, llvmpipe, load, frame, write; };
  std::vector<Case> rows;
  for (std::stringstream ss(cases); ss.good();) {
    std::string c;
    std::getline(ss, c, ',');
    rows.push_back({std::stoi(c.substr(0, c.find(':'))), std::stoi(c.substr(c.find(':') + 1)), {}, {}, {}, {}, {}});
  }
  Series diff, idiff, compare;
  for (int r = 0; r <= rounds; ++r) {  // round 0 warms the page cache and is dropped
    for (Case& c : rows) {
      const int w = c.h * 16 / 9;
      const std::string base = dir + "/" + std::to_string(c.h) + "-" + std::to_string(c.t), scene = base + ".json";
      std::ofstream(scene) << sceneJson(w, c.h, c.t);
      const std::vector<std::string> g = {glint, "render", scene, "-q", "-o", base + "-glint.exr", "--stats", base + ".stats.json"};
      const std::vector<std::string> l = {llvmpipe, std::to_string(c.t), std::to_string(w), std::to_string(c.h), base + "-llvmpipe.exr"};
      const double a = r % 2 ? runSeconds(l) : runSeconds(g), b = r % 2 ? runSeconds(g) : runSeconds(l);
      if (r == 0) continue;
      c.glint.v.push_back(r % 2 ? b : a);
      c.llvmpipe.v.push_back(r % 2 ? a : b);
      auto p = phases(base + ".stats.json");
      c.load.v.push_back(p["parse+load"]);
      c.frame.v.push_back(p["setup+bin"] + p["allocate"] + p["raster+shade"] + p["release"]);
      c.write.v.push_back(p["write"]);
    }
    const std::string pair = dir + "/1080-200";
    const double d = runSeconds({glint, "diff", pair + "-glint.exr", pair + "-llvmpipe.exr"});
    const double i = runSeconds({"/usr/bin/idiff", pair + "-glint.exr", pair + "-llvmpipe.exr"});
    const double cmp = runSeconds({glint, "compare", pair + ".json", "--vary", "render.msaa=1,4", "--repeat", "1", "-o", dir + "/compare", "-q"});
    if (r == 0) continue;
    diff.v.push_back(d);
    idiff.v.push_back(i);
    compare.v.push_back(cmp);
  }
  std::printf("%d rounds; wall ms, median (min–max)\n\n", rounds);
  std::printf("| frame | triangles | glint render | llvmpipe program | glint / llvmpipe | glint parse+load | glint frame | glint write |\n|---|---|---|---|---|---|---|---|\n");
  for (const Case& c : rows)
    std::printf("| %d×%d | %d k | %s | %s | %.2f | %s | %s | %s |\n", c.h * 16 / 9, c.h, c.t * c.t / 1000, c.glint.text().c_str(), c.llvmpipe.text().c_str(),
                c.glint.median() / c.llvmpipe.median(), c.load.text().c_str(), c.frame.text().c_str(), c.write.text().c_str());
  std::printf("\n| 1920×1080 pair | glint diff | idiff | glint compare (reference + 2 variants, 1 timed repeat) |\n|---|---|---|---|\n| | %s | %s | %s |\n",
              diff.text().c_str(), idiff.text().c_str(), compare.text().c_str());
  return 0;
}
