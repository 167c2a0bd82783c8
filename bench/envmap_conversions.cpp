// Environment-map conversions (docs/results/ENVMAPS.md): for each sky given (lat-long files; by
// default the HDR skies of ../shared/data/env), each target layout and size, the whole-sphere
// mean's relative error against the source's, the samples per side the footprint asked for and
// the time; then, per texel against a brute-force area average, the error of the filtered
// conversion against 2 × 2 point samples (the old conversion).
//   envmap_conversions [SKY.exr|SKY.hdr …]
#include <fmt/format.h>

#include <chrono>
#include <filesystem>

#include "texture/environment.h"
#include "texture/texture_loader.h"

using namespace glint;

namespace {
double seconds(std::chrono::steady_clock::time_point t) { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count(); }

void meanTable(const std::string& path) {
  EnvironmentMap src;
  src.layout = EnvLayout::LatLong;
  src.image = loadTextureImage(path, ColorSpaceRequest::Linear, true, SourceLocation{path, 0, 0, ""});
  const Rgb want = environmentMean(src);
  fmt::print("\n{} ({}×{}), mean radiance {:.4f} {:.4f} {:.4f}\n", path, src.image->width(), src.image->height(), want.x, want.y, want.z);
  fmt::print("| layout | size | n | mean error R / G / B | point-sampled (2×2) | seconds |\n|---|---|---|---|---|---|\n");
  for (EnvLayout to : {EnvLayout::LatLong, EnvLayout::Cube, EnvLayout::Sphere, EnvLayout::Healpix})
    for (int size : {8, 32, 128, 512, 1024}) {
      const auto t0 = std::chrono::steady_clock::now();
      const EnvironmentMap out = convertEnvironment(src, to, size);
      const double sec = seconds(t0);
      const Rgb got = environmentMean(out);
      const Rgb point = environmentMean(makeEnvironment([&](const Vec3& d) { return lookupEnvironment(src, d); }, to, size, 2));
      auto pct = [&](const Rgb& m) { return fmt::format("{:+.3f} / {:+.3f} / {:+.3f} %", 100 * (m.x / want.x - 1), 100 * (m.y / want.y - 1), 100 * (m.z / want.z - 1)); };
      fmt::print("| {} | {} | {} | {} | {} | {:.3f} |\n", layoutName(to), size, conversionSamplesPerSide(EnvLayout::LatLong, src.image->width(), src.image->height(), to, size),
                 pct(got), pct(point), sec);
    }
}

// A 32 × 16 sky of 0.1 with one texel at 5000, to a cube of 4²: per texel against 512² samples.
void perTexelTable() {
  std::vector<uint8_t> bytes(32 * 16 * 3 * sizeof(float));
  float* px = reinterpret_cast<float*>(bytes.data());
  for (int i = 0; i < 32 * 16 * 3; ++i) px[i] = 0.1f;
  for (int c = 0; c < 3; ++c) px[(5 * 32 + 11) * 3 + c] = 5000.0f;
  EnvironmentMap sky;
  sky.layout = EnvLayout::LatLong;
  sky.image = std::make_shared<TextureImage>("sun", 32, 16, 3, TexelFormat::Float, ColorSpace::Linear, std::move(bytes));
  auto radiance = [&](const Vec3& d) { return lookupEnvironment(sky, d); };
  const EnvironmentMap exact = makeEnvironment(radiance, EnvLayout::Cube, 4, 512);
  fmt::print("\nper texel, a one-texel sun (5000 on 0.1) from a 32×16 lat-long to a cube of 4² (chosen n = {}):\n| n | mean error | worst error | seconds |\n|---|---|---|---|\n",
             conversionSamplesPerSide(EnvLayout::LatLong, 32, 16, EnvLayout::Cube, 4));
  for (int n : {2, 5, 10, 20, 40}) {
    const auto t0 = std::chrono::steady_clock::now();
    const EnvironmentMap m = makeEnvironment(radiance, EnvLayout::Cube, 4, n);
    const double sec = seconds(t0);
    double worst = 0.0, mean = 0.0;
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 4; ++x) {
        const float e = exact.image->texel(exact.image->level(0), x, y).x;
        const double r = std::abs(m.image->texel(m.image->level(0), x, y).x - e) / e;
        worst = std::max(worst, r);
        mean += r / 96.0;
      }
    fmt::print("| {} | {:.4f} % | {:.2f} % | {:.4f} |\n", n, 100 * mean, 100 * worst, sec);
  }
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> skies;
  for (int i = 1; i < argc; ++i) skies.push_back(argv[i]);
  if (skies.empty())
    for (const char* f : {"../shared/data/env/KernerEnvLatLong.exr", "../shared/data/env/venice_sunset_1k.hdr"})
      if (std::filesystem::exists(f)) skies.push_back(f);
  for (const auto& s : skies) meanTable(s);
  perTexelTable();
}
