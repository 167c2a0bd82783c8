// The compare metrics' speed (R11): a 1080p pair (scenes/compare-shadows.json with its shadow map
// against stencil volumes) timed in process — FLIP (flipMap), SSIM (meanSsim of the tone-mapped
// luminance), and compareImages (every metric) — and as a user runs them, a whole process from
// start to exit: `glint diff A B` against OpenImageIO's `idiff A B` on the same files. Interleaved
// round-robin after a warm-up, medians of `rounds` (default 7).
// With GLINT_NVIDIA_FLIP=PATH (NVIDIA's FLIP tool, github.com/NVlabs/flip, built outside this
// repository), also that tool on the same pair as 8-bit sRGB PNGs (LDR-FLIP), timed both as a
// process and by its own method (the "Evaluation time" it prints: FLIP::evaluate alone, no file
// reading); and the two mean FLIPs of that PNG pair side by side.
//   metrics [rounds]
#include <fmt/format.h>

#include <OpenImageIO/imageio.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <regex>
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

namespace {
// A tone-mapped (clamp, sRGB) image as an 8-bit PNG: what LDR-FLIP tools read.
void writeSrgbPng(const RgbImage& toneMapped, const std::string& path) {
  std::vector<unsigned char> px(toneMapped.rgb.size());
  for (size_t i = 0; i < px.size(); ++i) px[i] = static_cast<unsigned char>(std::lround(std::clamp(toneMapped.rgb[i], 0.0f, 1.0f) * 255.0f));
  auto out = OIIO::ImageOutput::create(path);
  out->open(path, OIIO::ImageSpec(toneMapped.width, toneMapped.height, 3, OIIO::TypeDesc::UINT8));
  out->write_image(OIIO::TypeDesc::UINT8, px.data());
  out->close();
}

// Runs a command and returns its standard output.
std::string capture(const std::string& command) {
  std::string text;
  if (FILE* f = popen(command.c_str(), "r")) {
    char buf[4096];
    for (size_t n; (n = fread(buf, 1, sizeof buf, f)) > 0;) text.append(buf, n);
    pclose(f);
  }
  return text;
}

double number(const std::string& text, const std::string& label) {
  std::smatch m;
  return std::regex_search(text, m, std::regex(label + R"(:?\s*([0-9.eE+-]+))")) ? std::stod(m[1]) : -1.0;
}
}  // namespace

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
  std::vector<std::pair<std::string, std::function<void()>>> all = jobs;
  const char* nvidia = std::getenv("GLINT_NVIDIA_FLIP");
  std::vector<double> nvidiaOwn;  // the tool's own "Evaluation time", per timed run
  std::string nvidiaText;
  const std::string pa = (dir / "a.png").string(), pb = (dir / "b.png").string();
  if (nvidia) {
    writeSrgbPng(ta, pa);
    writeSrgbPng(tb, pb);
    const std::string cmd = fmt::format("OMP_NUM_THREADS=2 '{}' -r '{}' -t '{}' -d '{}' -nexm -nerm -v 2", nvidia, pb, pa, dir.string());
    all.push_back({"NVIDIA flip tool (process)", [&, cmd] {
                     nvidiaText = capture(cmd);
                     nvidiaOwn.push_back(number(nvidiaText, "Evaluation time"));
                   }});
  }
  std::vector<std::vector<double>> times(all.size());
  for (int r = -1; r < rounds; ++r)  // round −1: warm-up, discarded
    for (size_t j = 0; j < all.size(); ++j) {
      const auto t0 = std::chrono::steady_clock::now();
      all[j].second();
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (r >= 0) times[j].push_back(s);
    }
  fmt::print("| 1920×1080 pair | median ms | min ms |\n|---|---|---|\n");
  for (size_t j = 0; j < all.size(); ++j)
    fmt::print("| {} | {:.1f} | {:.1f} |\n", all[j].first, 1e3 * bench::median(times[j]), 1e3 * *std::min_element(times[j].begin(), times[j].end()));
  if (nvidia && !nvidiaOwn.empty()) {
    nvidiaOwn.erase(nvidiaOwn.begin());  // the warm-up's
    fmt::print("| NVIDIA flip tool, its own \"Evaluation time\" | {:.1f} | {:.1f} |\n", 1e3 * bench::median(nvidiaOwn),
               1e3 * *std::min_element(nvidiaOwn.begin(), nvidiaOwn.end()));
    // The same PNG pair through Glint's FLIP (read back as Glint reads any 8-bit file: sRGB).
    const RgbImage qa = toneMap(readRgbImage(pa)), qb = toneMap(readRgbImage(pb));
    const std::vector<float> map = flipMap(qa, qb);
    double sum = 0;
    for (float v : map) sum += v;
    fmt::print("\nmean FLIP of the PNG pair: Glint {:.6f}, NVIDIA's tool {:.6f}\n", sum / double(map.size()), number(nvidiaText, "Mean"));
  }
  return 0;
}
