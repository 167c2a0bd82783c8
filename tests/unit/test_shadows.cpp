// Shadow maps against ray-traced shadows: convergence with resolution, no acne on a lit plane,
// closed occluders, and the render plan (no shadow pass for a light without a technique).
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <bit>
#include <limits>
#include <random>

#include "raster/shadow_map.h"
#include "test_helpers.h"

using namespace glint;
using namespace glint::test;

namespace {

double meanDifference(const Film& a, const Film& b) {
  double sum = 0.0;
  for (size_t i = 0; i < a.color.size(); ++i) sum += glm::length(a.color[i] - b.color[i]);
  return sum / double(a.color.size());
}

Film renderWith(const std::string& path, const std::vector<std::string>& defines, bool reference = false) {
  ParseOptions o;
  for (const auto& d : defines) o.overrides.push_back(parseOverride(d));
  Scene s = loadScene(sourcePath(path), o);
  s.render.reference = reference;
  return renderScene(s).film;
}

}  // namespace

// With PCF off the shadow boundary converges to the ray-traced one as resolution grows: the
// error against the reference falls at every doubling step measured.
// The depth → distance conversion, done a row at a time for vectorisation, gives each texel the
// bits of the one-texel formula, and +∞ for cleared, far-plane and NaN depths, in both projections
// and for rows of every length.
TEST(ShadowMap, DistancesOfARowAreTheOneTexelFormula) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<float> depth;
  for (int i = 0; i < 997; ++i) depth.push_back(i % 11 == 0 ? -1.0f : i % 13 == 0 ? 0.0f : unit(rng));
  depth[5] = std::numeric_limits<float>::quiet_NaN();
  depth[6] = 1e-30f;
  depth[7] = 1.0f;
  for (bool ortho : {false, true})
    for (const auto& [near, far] : {std::pair{0.01f, 100.0f}, std::pair{1e-5f, 3.0f}, std::pair{2.0f, 2.5f}})
      for (int n : {1, 7, 64, 997}) {
        std::vector<float> out(size_t(n), -7.0f);
        shadowDistances(depth.data(), n, ortho, near, far, out.data());
        for (int k = 0; k < n; ++k) {
          const float d = depth[size_t(k)];
          float t = std::numeric_limits<float>::infinity();
          if (d > 0.0f) t = ortho ? far - d * (far - near) : near * far / (d * (far - near) + near);
          ASSERT_EQ(std::bit_cast<uint32_t>(out[size_t(k)]), std::bit_cast<uint32_t>(t)) << k << (ortho ? " ortho" : " persp");
        }
      }
}

TEST(ShadowMap, ConvergesToRayTracedAsResolutionGrows) {
  for (const char* light : {"spot", "bulb", "sun"}) {
    SCOPED_TRACE(light);
    std::vector<std::string> only;  // this light shadow-mapped, the others unshadowed
    for (const char* other : {"spot", "bulb", "sun"})
      if (std::string(other) != light) only.push_back(fmt::format("lights.{}.shadow=none", other));
    std::vector<std::string> ref = only;
    Film reference = renderWith("scenes/shadows-shadowmap.json", ref, true);
    double previous = 1e30;
    std::string errors;
    for (int res : {128, 512, 2048}) {
      std::vector<std::string> d = only;
      d.push_back(fmt::format("lights.{}.shadow={{\"technique\":\"shadowmap\",\"resolution\":{},\"pcf\":1}}", light, res));
      const double e = meanDifference(renderWith("scenes/shadows-shadowmap.json", d), reference);
      errors += fmt::format(" {}: {:.5f}", res, e);
      EXPECT_LT(e, previous) << "resolution " << res;
      previous = e;
    }
    EXPECT_LT(previous, 0.003) << errors;
    RecordProperty(std::string("error_") + light, errors);
  }
}

// A plane alone, lit at 60° by each light type: the shadow map must shadow nothing (no acne).
TEST(ShadowMap, NoAcneOnAPlaneLitAt60Degrees) {
  for (const char* light : {R"({"type": "directional", "direction": [0, -0.866, -0.5]})",
                            R"({"type": "spot", "position": [0, 3.464, 2], "target": [0, 0, 0], "cutoff": 40})",
                            R"({"type": "point", "position": [0, 3.464, 2]})"}) {
    SCOPED_TRACE(light);
    const std::string base = std::string(R"({"glint": 1, "film": {"width": 96, "height": 96},
      "camera": {"fov": 50, "look_at": {"eye": [0, 6, 0.01], "target": [0, 0, 0]}},
      "materials": {"m": {"ambient": 0, "diffuse": 1}},
      "objects": [{"shape": {"type": "plane", "size": 3}, "material": "m"}],
      "lights": [)") + light + "]}";
    Scene lit = sceneFromText(base);
    Film a = renderScene(lit).film;
    // The defaults, and wide PCF kernels with a small bias: each tap compares against the
    // receiver's own plane at that tap, so a wide kernel does not shadow the plane itself.
    for (const char* shadow : {R"({"technique":"shadowmap","resolution":512})", R"({"technique":"shadowmap","resolution":512,"bias":0.5,"pcf":3})",
                               R"({"technique":"shadowmap","resolution":512,"bias":0.5,"pcf":7})"}) {
      SCOPED_TRACE(shadow);
      Film b = renderScene(sceneFromText(base, {std::string("lights[0].shadow=") + shadow})).film;
      size_t darker = 0, litPixels = 0;
      for (size_t i = 0; i < a.color.size(); ++i) {
        darker += b.color[i].x < a.color[i].x - 1e-6f;
        litPixels += a.color[i].x > 0.1f;
      }
      EXPECT_GT(litPixels, a.color.size() / 4);  // the light does reach the plane
      EXPECT_EQ(darker, 0u);
    }
  }
}

// A point light inside a closed box: nothing outside is lit, with shadow maps as with rays.
TEST(ShadowMap, LightInsideAClosedOccluderLightsNothingOutside) {
  const std::string text = R"({"glint": 1, "film": {"width": 96, "height": 72},
    "camera": {"fov": 50, "look_at": {"eye": [0, 4, 6], "target": [0, 0, 0]}},
    "materials": {"m": {"ambient": 0, "diffuse": 1}},
    "objects": [{"shape": {"type": "box", "size": 1}, "material": "m", "transform": {"translate": [0, 1, 0]}},
                {"shape": {"type": "plane", "size": 10}, "material": "m"}],
    "lights": [{"type": "point", "position": [0, 1, 0], "shadow": {"technique": "shadowmap", "resolution": 256}}]})";
  Film f = renderScene(sceneFromText(text)).film;
  float brightest = 0.0f;
  for (const Rgb& c : f.color) brightest = std::max(brightest, c.x);
  EXPECT_EQ(brightest, 0.0f);
  Film unshadowed = renderScene(sceneFromText(text, {"lights[0].shadow=none"})).film;
  brightest = 0.0f;
  for (const Rgb& c : unshadowed.color) brightest = std::max(brightest, c.x);
  EXPECT_GT(brightest, 0.1f);  // without shadows the plane around the box is lit
}

// The plan: a light without a shadow technique triggers no shadow pass; shadow maps need no BVH.
TEST(ShadowMap, PlanHasAShadowPassOnlyForLightsThatAskForOne) {
  Scene s = loadScene(sourcePath("scenes/shadows-shadowmap.json"), {});
  RenderPlan plan = makeRenderPlan(s);
  int passes = 0;
  for (const PlannedPass& p : plan.passes) passes += p.name == "shadow.map";
  EXPECT_EQ(passes, 3);
  EXPECT_FALSE(plan.needsRayTracing);
  ParseOptions o;
  for (const char* l : {"spot", "bulb", "sun"}) o.overrides.push_back(parseOverride(std::string("lights.") + l + ".shadow=none"));
  RenderPlan none = makeRenderPlan(loadScene(sourcePath("scenes/shadows-shadowmap.json"), o));
  for (const PlannedPass& p : none.passes) EXPECT_NE(p.name, "shadow.map");
  RenderResult r = renderScene(loadScene(sourcePath("scenes/shadows-shadowmap.json"), o));
  EXPECT_EQ(r.stats.phase("shadowmap"), 0.0);
  EXPECT_FALSE(r.stats.embreeDeviceCreated);
}

// The memory estimate counts shadow maps, so that six 16384² faces (6 GiB) are refused before
// anything is allocated rather than attempted.
TEST(ShadowMap, MemoryEstimateCountsTheMaps) {
  Scene s = loadScene(sourcePath("scenes/shadows-shadowmap.json"), {});
  const uint64_t base = estimateFrameBytes(s, makeRenderPlan(s));
  for (Light& l : s.lights)
    if (l.name == "bulb") l.shadowMap.resolution = 16384;  // a point light: six faces
  const uint64_t big = estimateFrameBytes(s, makeRenderPlan(s));
  EXPECT_GE(big - base, uint64_t(6) * 16384 * 16384 * 4 - uint64_t(6) * 512 * 512 * 4);
  RenderOptions o;
  o.maxMemoryBytes = uint64_t(2) << 30;
  EXPECT_THROW(renderScene(s, o), InputError);
}
