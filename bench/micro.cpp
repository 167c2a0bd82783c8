// Google Benchmark micro-benchmarks of the hot kernels, to guard against regressions (run by
// scripts/bench, not in CI; numbers in docs/PERFORMANCE.md). Each reports time per call; compare
// runs on the same machine side by side.
#include <benchmark/benchmark.h>

#include <random>

#include "render/renderer.h"
#include "compare/image_metrics.h"
#include "raster/shadow_map.h"
#include "scene/builtin_shapes.h"
#include "scene/scene_parser.h"
#include "texture/environment.h"
#include "texture/sampler.h"

using namespace glint;

namespace {
const TextureImage& noiseTexture() {
  static const TextureImage tex = [] {
    std::mt19937 rng(7);
    std::vector<uint8_t> bytes(512 * 512 * 4);
    for (auto& b : bytes) b = uint8_t(rng() & 0xff);
    return TextureImage("noise", 512, 512, 4, TexelFormat::U8, ColorSpace::Srgb, std::move(bytes));
  }();
  return tex;
}
}  // namespace

// One filtered lookup with an 8:1 anisotropic footprint spanning ~4 texels (a grazing floor).
static void BM_Sample(benchmark::State& state) {
  const TextureImage& tex = noiseTexture();
  SamplerSettings s;
  s.filter = FilterMode(state.range(0));
  UvDerivatives d{Vec2(8.0f / 512.0f, 0.0f), Vec2(0.0f, 1.0f / 512.0f)};
  (void)sampleTexture(tex, s, Vec2(0.5f), d);  // build the pyramid outside the timing
  float u = 0.0f;
  for (auto _ : state) {
    u += 0.001953125f;
    benchmark::DoNotOptimize(sampleTexture(tex, s, Vec2(u, 0.37f + u * 0.5f), d));
  }
  state.SetLabel(std::array{"nearest", "bilinear", "nearest_mip", "trilinear", "anisotropic", "ewa"}[state.range(0)]);
}
BENCHMARK(BM_Sample)->DenseRange(0, 5);

// One environment lookup (bilinear; seams handled) per layout, directions spread over the sphere.
static void BM_Environment(benchmark::State& state) {
  const EnvLayout layout = EnvLayout(state.range(0));
  static std::vector<EnvironmentMap> maps;
  if (maps.empty())
    for (int l = 0; l < 4; ++l)
      maps.push_back(makeEnvironment([](const Vec3& d) { return Rgb(0.5f + 0.5f * d.x, 0.5f + 0.5f * d.y, 0.5f + 0.5f * d.z); }, EnvLayout(l),
                                     EnvLayout(l) == EnvLayout::Healpix ? 128 : 256));
  std::mt19937 rng(3);
  std::normal_distribution<float> g;
  std::vector<Vec3> dirs(4096);
  for (auto& d : dirs) d = glm::normalize(Vec3(g(rng), g(rng), g(rng)));
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(lookupEnvironment(maps[size_t(layout)], dirs[i++ & 4095]));
  state.SetLabel(std::array{"latlong", "cube", "sphere", "healpix"}[state.range(0)]);
}
BENCHMARK(BM_Environment)->DenseRange(0, 3);

// A shadow-map lookup with k×k PCF: a spot light's 1024² map of a sphere over a plane.
static void BM_ShadowMapLookup(benchmark::State& state) {
  static const Mesh sphere = makeSphere(1.0f, 48), plane = makePlane(8.0f, 8.0f, 1);
  Light light;
  light.type = LightType::Spot;
  light.position = DVec3(0, 5, 0);
  light.direction = Vec3(0, -1, 0);
  light.cutoffDegrees = 45.0f;
  light.shadowMap.resolution = 1024;
  light.shadowMap.pcf = int(state.range(0));
  std::vector<ShadowCaster> casters = {{&sphere, glm::translate(Mat4(1.0f), Vec3(0, 1.5f, 0))}, {&plane, Mat4(1.0f)}};
  Bounds3 bounds;
  for (const auto& c : casters) bounds.extend(transformBounds(c.renderFromObject, c.mesh->bounds));
  const ShadowMap map = renderShadowMap(light, Vec3(0, 5, 0), casters, bounds);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  std::vector<Vec3> points(4096);
  for (auto& p : points) p = Vec3(u(rng), 0.0f, u(rng));
  size_t i = 0;
  for (auto _ : state) {
    const Vec3& p = points[i++ & 4095];
    benchmark::DoNotOptimize(shadowMapVisibility(map, p, Vec3(0, 1, 0), glm::normalize(Vec3(0, 5, 0) - p)));
  }
}
BENCHMARK(BM_ShadowMapLookup)->Arg(1)->Arg(3)->Arg(5);

// FLIP of a 256×192 pair (the compare sweeps' per-variant metric).
static void BM_Flip(benchmark::State& state) {
  RgbImage a{256, 192, std::vector<float>(256 * 192 * 3)}, b = a;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (size_t i = 0; i < a.rgb.size(); ++i) { a.rgb[i] = u(rng); b.rgb[i] = std::clamp(a.rgb[i] + 0.05f * (u(rng) - 0.5f), 0.0f, 1.0f); }
  for (auto _ : state) benchmark::DoNotOptimize(flipMap(a, b));
}
BENCHMARK(BM_Flip)->Unit(benchmark::kMillisecond);

// The whole raster path (setup, bins, span rasterization, shading) of the showcase at 512×384,
// 2 threads and 1 thread.
static void BM_RenderShowcase(benchmark::State& state) {
  ParseOptions o;
  o.overrides.push_back(parseOverride("film.width=512"));
  o.overrides.push_back(parseOverride("film.height=384"));
  static const Scene scene = loadScene(std::string(GLINT_SOURCE_DIR) + "/scenes/showcase.json", o);
  RenderOptions r;
  r.threads = int(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(renderScene(scene, r).film.color.data());
}
BENCHMARK(BM_RenderShowcase)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
