// Directional shadow maps fitted to the view, and cascaded shadow maps (R10): the maps cover what
// the camera sees (texel-snapped in world space), cascades split it by the practical scheme, each
// cascade's density is reported, and on a large scene they are closer to the ray-traced shadows
// than one map fitted to the whole scene.
#include <gtest/gtest.h>

#include <cmath>

#include <fmt/format.h>

#include "raster/shadow_map.h"
#include "scene/overrides.h"
#include "test_helpers.h"

using namespace glint;
using namespace glint::test;

namespace {

double meanAbsDifference(const Film& a, const Film& b) {
  double sum = 0.0;
  for (size_t i = 0; i < a.color.size(); ++i) sum += std::abs(double(a.color[i].x) - double(b.color[i].x));
  return sum / double(a.color.size());
}

Scene cascadesScene(const std::string& shadow) {
  ParseOptions o;
  o.overrides.push_back(parseOverride("lights.sun.shadow=" + shadow));
  o.overrides.push_back(parseOverride("film.pixel_type=\"float\""));
  return loadScene(sourcePath("scenes/compare-shadows-cascades.json"), o);
}

}  // namespace

// Against ray-traced shadows on the 200-unit floor: 4 cascades of 1024² beat one map of 2048²
// fitted to the scene (which has 4 times their texels), and more cascades do better still.
TEST(Cascades, BeatOneMapFittedToTheScene) {
  const Film ref = renderScene(cascadesScene("\"raytraced\"")).film;
  const double scene = meanAbsDifference(renderScene(cascadesScene(R"({"technique":"shadowmap","resolution":2048,"fit":"scene"})")).film, ref);
  const double two = meanAbsDifference(renderScene(cascadesScene(R"({"technique":"shadowmap","resolution":1024,"cascades":2})")).film, ref);
  const double four = meanAbsDifference(renderScene(cascadesScene(R"({"technique":"shadowmap","resolution":1024,"cascades":4})")).film, ref);
  EXPECT_LT(two, 0.7 * scene) << scene << " " << two;
  EXPECT_LT(four, two) << two << " " << four;
}

// The blend band mixes two cascades' lookups near each cascade's far end: a few shadow-edge pixels
// in the bands change, nothing else.
TEST(Cascades, BlendBandChangesOnlyPixelsInTheBands) {
  const Film hard = renderScene(cascadesScene(R"({"technique":"shadowmap","resolution":1024,"cascades":4})")).film;
  const Film blended = renderScene(cascadesScene(R"({"technique":"shadowmap","resolution":1024,"cascades":4,"cascade_blend":0.5})")).film;
  size_t changed = 0;
  for (size_t i = 0; i < hard.color.size(); ++i) changed += hard.color[i] != blended.color[i];
  EXPECT_GT(changed, 0u);
  EXPECT_LT(changed, hard.color.size() / 100);
}

// The stats name each cascade's depth range and texel density, densest first.
TEST(Cascades, StatsReportEachCascadesDensity) {
  const RenderResult r = renderScene(cascadesScene(R"({"technique":"shadowmap","resolution":1024,"cascades":4})"));
  bool listed = false;
  for (const PlannedPass& p : r.stats.passes)
    listed |= p.name == "shadow.map" && p.reason.find("4 cascades") != std::string::npos && p.reason.find("cascade 3 to depth") != std::string::npos;
  EXPECT_TRUE(listed);
  uint64_t previous = UINT64_MAX;
  for (int c = 0; c < 4; ++c) {
    const auto it = r.stats.counters.find(fmt::format("shadow.map.light1.cascade{}.texels_per_unit", c));
    ASSERT_NE(it, r.stats.counters.end()) << c;
    EXPECT_LE(it->second, previous);  // nearer cascades cover less, so more texels per unit
    previous = it->second;
  }
}

// The practical splits: λ = 0 uniform, λ = 1 logarithmic; the map's texel grid is anchored in world
// space (moving the camera by less than a texel moves no texel), and a slice's map keeps its size
// when the camera turns (a bounding sphere).
TEST(Cascades, SplitsAndSnapping) {
  Light sun;
  sun.type = LightType::Directional;
  sun.direction = glm::normalize(Vec3(0.5f, -0.45f, -0.35f));
  sun.shadowMap.cascades = 4;
  sun.shadowMap.resolution = 256;
  const Bounds3 bounds{Vec3(-100, 0, -100), Vec3(100, 8, 100)};
  auto fit = [&](float lambda, const DVec3& eye, const Vec3& forward) {
    sun.shadowMap.splitLambda = lambda;
    ShadowView v;
    v.forward = glm::normalize(forward);
    v.right = glm::normalize(glm::cross(v.forward, Vec3(0, 1, 0)));
    v.up = glm::cross(v.right, v.forward);
    v.near = 1.0f;
    v.far = 1000.0f;
    v.eyeWorld = eye;
    // The scene's bounds in render space (the eye at the origin); no casters: only the fit.
    const Bounds3 render{bounds.lo - Vec3(eye), bounds.hi - Vec3(eye)};
    return renderShadowMap(sun, Vec3(0.0f), {}, render, nullptr, &v);
  };
  const ShadowMap uniform = fit(0.0f, DVec3(0, 2, 0), Vec3(0, -0.2f, -1));
  const ShadowMap logarithmic = fit(1.0f, DVec3(0, 2, 0), Vec3(0, -0.2f, -1));
  ASSERT_EQ(uniform.cascadeFar.size(), 4u);
  const float far = uniform.cascadeFar.back();
  EXPECT_EQ(logarithmic.cascadeFar.back(), far);
  for (int i = 1; i < 4; ++i) {
    EXPECT_NEAR(uniform.cascadeFar[size_t(i) - 1], 1.0f + (far - 1.0f) * float(i) / 4.0f, 1e-3f * far);
    EXPECT_NEAR(logarithmic.cascadeFar[size_t(i) - 1], std::pow(far, float(i) / 4.0f), 1e-3f * far);
  }
  // Snapping: each face's origin, in world-anchored light coordinates, is on its texel grid, and
  // after a shift of the eye by a fifth of the first cascade's texel every face has moved in world
  // space by whole texels (usually none): its texels lie where they lay, and the shadow does not swim.
  const ShadowMap a = fit(0.75f, DVec3(0, 2, 0), Vec3(0, -0.2f, -1));
  const double texel0 = 2.0 * a.faces[0].halfExtent / 256.0;
  const ShadowMap b = fit(0.75f, DVec3(0.2 * texel0, 2, 0), Vec3(0, -0.2f, -1));
  for (size_t k = 0; k < a.faces.size(); ++k) {
    const ShadowMapFace &fa = a.faces[k], &fb = b.faces[k];
    const double texel = 2.0 * fa.halfExtent / 256.0;
    const double gx = glm::dot(DVec3(fa.origin), DVec3(fa.right)) + glm::dot(DVec3(0, 2, 0), DVec3(fa.right));
    EXPECT_NEAR(gx / texel, std::round(gx / texel), 1e-3) << k;
    const DVec3 wa = DVec3(fa.origin) + DVec3(0, 2, 0), wb = DVec3(fb.origin) + DVec3(0.2 * texel0, 2, 0);
    ASSERT_EQ(fa.halfExtent, fb.halfExtent) << k;
    for (const Vec3& axis : {fa.right, fa.up}) {
      const double moved = glm::dot(wa - wb, DVec3(axis)) / texel;
      EXPECT_NEAR(moved, std::round(moved), 1e-3) << k;
      EXPECT_LE(std::abs(moved), 1.0 + 1e-3) << k;
    }
  }
  // Turning the camera keeps each cascade's size.
  const ShadowMap turned = fit(0.75f, DVec3(0, 2, 0), Vec3(0.6f, -0.2f, -0.8f));
  for (size_t k = 0; k < a.faces.size(); ++k) EXPECT_NEAR(turned.faces[k].halfExtent, a.faces[k].halfExtent, 1e-4f * a.faces[k].halfExtent) << k;
}

// Cascades are a directional light's: refused elsewhere, and with "fit": "scene"; 1 to 8.
TEST(Cascades, InvalidSettingsAreRefused) {
  const std::string base = R"({"glint": 1, "objects": [{"shape": {"type": "sphere"}}], "lights": [LIGHT]})";
  auto load = [&](const std::string& light) {
    std::string s = base;
    s.replace(s.find("LIGHT"), 5, light);
    try {
      (void)sceneFromText(s);
      return std::string();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
  };
  EXPECT_NE(load(R"({"type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0], "shadow": {"technique": "shadowmap", "cascades": 2}})")
                .find("only a directional light's map is split into cascades"),
            std::string::npos);
  EXPECT_NE(load(R"({"type": "directional", "direction": [0, -1, 0], "shadow": {"technique": "shadowmap", "cascades": 9}})").find("cascades"), std::string::npos);
  EXPECT_NE(load(R"({"type": "directional", "direction": [0, -1, 0], "shadow": {"technique": "shadowmap", "cascades": 2, "fit": "scene"}})")
                .find("need \"fit\": \"view\""),
            std::string::npos);
  EXPECT_EQ(load(R"({"type": "directional", "direction": [0, -1, 0], "shadow": {"technique": "shadowmap", "cascades": 8, "cascade_blend": 0.3}})"), "");
}

// A reflection's hit outside the view is outside a view-fitted map: it traces a shadow ray instead
// (the mirror needs the BVH anyway), so the shadow it sees behind the camera is there. Camera
// looking at a mirror; behind the camera a sphere shadows the floor, seen only in the mirror.
TEST(Cascades, ReflectionsOutOfViewTraceTheirShadows) {
  auto scene = [](const std::string& shadow) {
    return sceneFromText(R"({"glint": 1, "film": {"width": 96, "height": 64, "pixel_type": "float"},
      "camera": {"look_at": {"eye": [0, 1.5, 0], "target": [0, 1.2, -4]}, "fov": 40},
      "materials": {"mirror": {"diffuse": 0, "ambient": 0, "specular": 0, "reflectivity": 1, "reflection": "raytraced"},
                    "floor": {"diffuse": 0.8, "ambient": 0.05}},
      "objects": [{"shape": {"type": "plane", "size": 40}, "material": "floor"},
                  {"shape": {"type": "plane", "size": 6}, "material": "mirror", "transform": {"rotate": {"axis": [1, 0, 0], "degrees": 90}, "translate": [0, 3, -4]}},
                  {"shape": {"type": "sphere", "radius": 1.5}, "transform": {"translate": [0, 1.6, 3.5]}}],
      "lights": [{"type": "directional", "direction": [0, -1, -0.3], "shadow": )" + shadow + "}]}");
  };
  const Film ref = renderScene(scene(R"("raytraced")")).film;
  const Film view = renderScene(scene(R"({"technique": "shadowmap", "resolution": 1024})")).film;
  const Film lit = renderScene(scene(R"("none")")).film;
  EXPECT_GT(meanAbsDifference(lit, ref), 0.003);                         // the mirror shows a shadow
  EXPECT_LT(meanAbsDifference(view, ref), 0.1 * meanAbsDifference(lit, ref));  // and so does the map's render
}
