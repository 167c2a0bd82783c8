// Light maps against ray-traced lighting: convergence with texel density, no seams on chart
// borders, the atlas itself, and the disk cache (hit, miss on a changed input, damaged file).
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <filesystem>
#include <fstream>

#include "scene/builtin_shapes.h"
#include "test_helpers.h"
#include "shading/lightmap.h"

using namespace glint;
using namespace glint::test;
namespace fs = std::filesystem;

namespace {
double meanDifference(const Film& a, const Film& b) {
  double sum = 0.0;
  for (size_t i = 0; i < a.color.size(); ++i) sum += glm::length(a.color[i] - b.color[i]);
  return sum / double(a.color.size());
}
Film renderReference(Scene s) {
  s.render.reference = true;
  return renderScene(s).film;
}
Scene lightmapScene(const std::vector<std::string>& defines) {
  ParseOptions o;
  for (const auto& d : defines) o.overrides.push_back(parseOverride(d));
  return loadScene(sourcePath("scenes/shadows-lightmap.json"), o);
}
}  // namespace

// The baked diffuse lighting and shadows converge to the ray-traced ones as the density doubles.
TEST(Lightmap, ConvergesToRayTracedAsDensityGrows) {
  const Film reference = renderReference(lightmapScene({}));
  double previous = 1e30;
  std::string errors;
  for (int density : {6, 12, 24, 48}) {
    const double e = meanDifference(renderScene(lightmapScene({fmt::format("lights.spot.shadow.density={}", density)})).film, reference);
    errors += fmt::format(" {}: {:.5f}", density, e);
    EXPECT_LT(e, previous) << "density " << density;
    previous = e;
  }
  EXPECT_LT(previous, 0.004) << errors;
  RecordProperty("mean_error_by_density", errors);
}

// A finely subdivided plane (512 triangles, so 512 charts and their borders everywhere) under a
// point light, nothing occluding: the light map must match the per-pixel lighting everywhere to
// within the interpolation error of a smooth function — a dark seam would exceed it by far.
TEST(Lightmap, NoDarkSeamsOnChartBorders) {
  const std::string text = R"({"glint": 1, "film": {"width": 128, "height": 96},
    "camera": {"fov": 50, "look_at": {"eye": [0, 3, 3], "target": [0, 0, 0]}},
    "materials": {"m": {"ambient": 0, "diffuse": 1}},
    "objects": [{"shape": {"type": "plane", "size": 4, "subdivisions": 16}, "material": "m"}],
    "lights": [{"type": "point", "position": [0.3, 2, 0.2], "shadow": {"technique": "lightmap", "density": 8, "samples": 1}}]})";
  Scene s = sceneFromText(text);
  const Film baked = renderScene(s).film, reference = renderReference(s);
  float worst = 0.0f;
  size_t lit = 0;
  for (size_t i = 0; i < baked.color.size(); ++i) {
    if (reference.color[i].x < 0.05f) continue;
    ++lit;
    worst = std::max(worst, std::abs(baked.color[i].x - reference.color[i].x) / reference.color[i].x);
  }
  EXPECT_GT(lit, baked.color.size() / 2);
  EXPECT_LT(worst, 0.03f) << "largest relative difference";
  RecordProperty("worst_relative_difference", fmt::format("{:.4f}", worst));
}

TEST(Lightmap, AtlasChartsAreDisjointAndHoldTheirTriangles) {
  const Mesh sphere = makeSphere(1.0f, 16);
  const Lightmap lm = makeLightmapAtlas(sphere, Mat4(1.0f), 20.0f, 2048, "sphere");
  ASSERT_EQ(lm.charts.size(), sphere.triangleCount());
  std::vector<int> owner(size_t(lm.width) * lm.height, -1);
  for (size_t t = 0; t < lm.charts.size(); ++t) {
    const LightmapChart& c = lm.charts[t];
    ASSERT_LE(c.x1, lm.width);
    ASSERT_LE(c.y1, lm.height);
    for (int y = c.y0; y < c.y1; ++y)
      for (int x = c.x0; x < c.x1; ++x) {
        ASSERT_EQ(owner[size_t(y) * lm.width + x], -1) << "cells overlap";
        owner[size_t(y) * lm.width + x] = int(t);
      }
    // The corners, with the gutter, lie inside the cell; the chart is isometric at the density.
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(c.corner[k].x, float(c.x0) + 1.0f);
      EXPECT_LE(c.corner[k].x, float(c.x1) - 1.0f);
      EXPECT_GE(c.corner[k].y, float(c.y0) + 1.0f);
      EXPECT_LE(c.corner[k].y, float(c.y1) - 1.0f);
    }
    const Vec3 a = sphere.positions[sphere.indices[3 * t]], b = sphere.positions[sphere.indices[3 * t + 1]];
    EXPECT_NEAR(glm::length(c.corner[1] - c.corner[0]), glm::length(b - a) * lm.density, 1e-3f);
  }
  // A budget too small for even one texel per triangle is refused, not attempted.
  EXPECT_THROW(makeLightmapAtlas(sphere, Mat4(1.0f), 20.0f, 8, "sphere"), InputError);
  // A smaller budget lowers the density instead.
  const Lightmap small = makeLightmapAtlas(sphere, Mat4(1.0f), 20.0f, 128, "sphere");
  EXPECT_LT(small.density, 20.0f);
  EXPECT_LE(small.charts.size() * 9, size_t(128 * 128));
}

// The cache: the second render reads the bake (no BVH, no rays) and is bit-identical; a changed
// light bakes again; a changed material does not; a damaged cache file is ignored and replaced.
TEST(Lightmap, DiskCacheHitsMissesAndDamagedFiles) {
  const std::string dir = outputPath("lightmap-cache");
  fs::remove_all(dir);
  RenderOptions o;
  o.lightmapCache = dir;
  const RenderResult first = renderScene(lightmapScene({}), o);
  EXPECT_EQ(first.stats.lightmapsBaked, 1);
  EXPECT_GT(first.stats.lightmapRays, 0u);
  const RenderResult second = renderScene(lightmapScene({}), o);
  EXPECT_EQ(second.stats.lightmapsLoaded, 1);
  EXPECT_EQ(second.stats.lightmapRays, 0u);
  EXPECT_FALSE(second.stats.embreeDeviceCreated);
  ASSERT_EQ(first.film.color.size(), second.film.color.size());
  for (size_t i = 0; i < first.film.color.size(); ++i) ASSERT_EQ(first.film.color[i], second.film.color[i]) << i;
  EXPECT_EQ(renderScene(lightmapScene({"materials.warm.diffuse=[0.2,0.8,0.2]"}), o).stats.lightmapsLoaded, 1);
  EXPECT_EQ(renderScene(lightmapScene({"lights.spot.position=[-3,5.5,3]"}), o).stats.lightmapsBaked, 1);
  // Damage every cache file: the render bakes again and rewrites them.
  for (const auto& e : fs::directory_iterator(dir)) std::ofstream(e.path(), std::ios::trunc) << "not an EXR";
  const RenderResult damaged = renderScene(lightmapScene({}), o);
  EXPECT_EQ(damaged.stats.lightmapsBaked, 1);
  for (size_t i = 0; i < first.film.color.size(); ++i) ASSERT_EQ(first.film.color[i], damaged.film.color[i]) << i;
  EXPECT_EQ(renderScene(lightmapScene({}), o).stats.lightmapsLoaded, 1);
  // No temporary files are left behind.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().extension(), ".exr") << e.path();
}

// The plan names the bake; a reference render replaces the light map by ray-traced shadows; a
// scene without light-mapped lights bakes nothing.
TEST(Lightmap, PlanAndReference) {
  Scene s = lightmapScene({});
  RenderPlan plan = makeRenderPlan(s);
  int passes = 0;
  for (const PlannedPass& p : plan.passes) passes += p.name == "shadow.lightmap";
  EXPECT_EQ(passes, 1);
  EXPECT_FALSE(plan.needsRayTracing);  // the bake builds its own BVH, only on a cache miss
  s.render.reference = true;
  RenderPlan ref = makeRenderPlan(s);
  for (const PlannedPass& p : ref.passes) EXPECT_NE(p.name, "shadow.lightmap");
  RenderResult none = renderScene(lightmapScene({"lights.spot.shadow=none"}));
  EXPECT_EQ(none.stats.lightmapTexels, 0u);
  EXPECT_FALSE(none.stats.embreeDeviceCreated);
}

// TEXCOORD_1 is used when it is an unwrap. MultiUVTest's is not (all six faces share one square):
// it is detected and reported, and the automatic charts bake it instead, still matching the
// ray-traced lighting. A plane whose TEXCOORD_1 is its (valid) UV layout bakes on it, with the
// texels no triangle owns dilated, and matches too.
TEST(Lightmap, UsesTexcoord1OnlyWhenItIsAnUnwrap) {
  const std::string text = fmt::format(R"({{"glint": 1, "film": {{"width": 128, "height": 96}},
    "camera": {{"fov": 40, "look_at": {{"eye": [3.5, 3, 4.5], "target": [0, 0.3, 0]}}}},
    "materials": {{"m": {{"ambient": 0, "diffuse": 0.9}}}},
    "objects": [{{"name": "cube", "shape": {{"type": "gltf", "file": "{}", "import_lights": false}}, "material": "m", "transform": {{"translate": [0, 1, 0], "scale": 0.6}}}},
                {{"name": "floor", "shape": {{"type": "plane", "size": 6, "subdivisions": 3}}, "material": "m"}}],
    "lights": [{{"type": "point", "position": [1.5, 3, 1], "shadow": {{"technique": "lightmap", "density": 48}}}}]}})",
                                       sourcePath("scenes/assets/multiuv/MultiUVTest.gltf"));
  Scene s = sceneFromText(text);
  ASSERT_FALSE(s.meshes[s.instances[0].mesh]->lightmapUvs.empty()) << "TEXCOORD_1 should be read";
  // The floor's TEXCOORD_1: its own UVs, a valid unwrap of a plane.
  auto floor = std::make_shared<Mesh>(*s.meshes[s.instances[1].mesh]);
  floor->lightmapUvs = floor->uvs;
  s.meshes[s.instances[1].mesh] = floor;
  RenderResult r = renderScene(s);
  bool reported = false;
  for (const PlannedPass& p : r.stats.passes)
    reported |= p.name == "shadow.lightmap" && p.reason.find("1 object(s) on their TEXCOORD_1 unwrap, 1 TEXCOORD_1 set(s) not an unwrap") != std::string::npos;
  std::string reasons;
  for (const PlannedPass& p : r.stats.passes) reasons += p.reason + "\n";
  EXPECT_TRUE(reported) << reasons;
  const Film reference = renderReference(s);
  double sum = 0.0, worst = 0.0;
  size_t lit = 0;
  for (size_t i = 0; i < r.film.color.size(); ++i) {
    const double d = std::abs(r.film.color[i].x - reference.color[i].x);
    sum += d;
    if (reference.color[i].x > 0.05f) { ++lit; worst = std::max(worst, d / reference.color[i].x); }
  }
  EXPECT_GT(lit, r.film.color.size() / 3);
  EXPECT_LT(sum / double(r.film.color.size()), 0.005) << "mean difference";
  RecordProperty("mean_difference", fmt::format("{:.5f}", sum / double(r.film.color.size())));
}

// Absurd light-map requests are bounded, not attempted: a density of 1e30 settles on the largest
// density that fits max_size² (by bisection), and the memory estimate counts the atlas it will
// really allocate, so --max-memory refuses a 16384² atlas before baking it.
TEST(Lightmap, AbsurdDensityIsBoundedAndEstimated) {
  const Mesh plane = makePlane(4.0f, 4.0f, 1);
  const Lightmap lm = makeLightmapAtlas(plane, Mat4(1.0f), 1e30f, 256, "plane");
  EXPECT_LE(size_t(lm.width) * lm.height, size_t(256) * 256 * 11 / 10 + 256 * 8);
  EXPECT_GT(lm.density, 10.0f);
  Scene s = lightmapScene({R"(lights.spot.shadow={"technique":"lightmap","density":1e30,"max_size":16384})"});
  const uint64_t need = estimateFrameBytes(s, makeRenderPlan(s));
  EXPECT_GT(need, uint64_t(16384) * 16384 * 16);  // at least one object's capped atlas
  RenderOptions o;
  o.maxMemoryBytes = uint64_t(2) << 30;
  EXPECT_THROW(renderScene(s, o), InputError);
}
