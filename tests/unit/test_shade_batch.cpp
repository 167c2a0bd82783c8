// The batched (SIMD) Blinn-Phong kernel against the per-pixel one: bit-identical films.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "test_helpers.h"

using namespace glint;
using namespace glint::test;

namespace {
// Renders `s` with and without batches and compares every bit of colour and AOVs; returns the
// number of pixels the batches shaded.
uint64_t expectSameBitsBatchedOrNot(const Scene& s, const std::string& what) {
  RenderOptions batched, perPixel;
  batched.threads = perPixel.threads = 2;
  perPixel.batchedShading = false;
  RenderResult a = renderScene(s, batched), b = renderScene(s, perPixel);
  EXPECT_EQ(b.stats.fragmentsBatched, 0u) << what;
  EXPECT_EQ(a.stats.fragmentsShaded, b.stats.fragmentsShaded) << what;
  EXPECT_EQ(a.stats.nonFinitePixels, b.stats.nonFinitePixels) << what;
  EXPECT_EQ(a.stats.shadowRays, b.stats.shadowRays) << what << ": the batch traces the rays the per-pixel kernel traces";
  // A single-sample tile plans its triangle set-ups (shade_pass.cpp, planBuilds) and sets their
  // planes up in lanes: a plan that disagreed with the loop would fall back to one at a time.
  for (const RenderResult* r : {&a, &b})
    if (r->stats.msaaSamples == 1) {
      EXPECT_EQ(r->stats.shadingSetupsInLanes, r->stats.shadingSetups) << what << ": set-ups whose planes were not in the tile's plan";
    }
  EXPECT_EQ(a.stats.shadingSetups, b.stats.shadingSetups) << what;
  size_t differ = 0;
  for (size_t i = 0; i < a.film.color.size(); ++i) differ += std::memcmp(&a.film.color[i], &b.film.color[i], sizeof(Rgb)) != 0;
  EXPECT_EQ(differ, 0u) << what << ": pixels whose colour bits differ";
  EXPECT_EQ(a.film.depth.size(), b.film.depth.size());
  if (!a.film.depth.empty()) {
    EXPECT_EQ(std::memcmp(a.film.depth.data(), b.film.depth.data(), a.film.depth.size() * sizeof(float)), 0) << what;
  }
  if (!a.film.normal.empty()) {
    EXPECT_EQ(std::memcmp(a.film.normal.data(), b.film.normal.data(), a.film.normal.size() * sizeof(Vec3)), 0) << what;
  }
  return a.stats.fragmentsBatched;
}
}  // namespace

// Every shipped scene and every extreme case (huge exponents, lights on the surface, fog at 1e3
// and 1e-9, ...), at a small size: where batches apply they give the per-pixel kernel's bits.
TEST(ShadeBatch, BitIdenticalToPerPixelShadingOnEveryScene) {
  std::vector<std::string> files = sceneFiles();
  for (const auto& e : std::filesystem::directory_iterator(sourcePath("tests/extreme")))
    if (e.path().extension() == ".json" && e.path().filename() != "huge-film.json" && e.path().filename() != "many-lights.json")
      files.push_back(e.path().string());
  int scenesBatched = 0;
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    ParseOptions o;
    Scene probe = loadScene(f, o);
    if (probe.film.width > 160) {  // keep the aspect, cap the size
      const int h = std::max(1, probe.film.height * 160 / probe.film.width);
      o.overrides = {parseOverride("film.width=160"), parseOverride("film.height=" + std::to_string(h))};
    }
    Scene s = loadScene(f, o);
    scenesBatched += expectSameBitsBatchedOrNot(s, f) > 0;
  }
  EXPECT_GE(scenesBatched, 10) << "scenes that had batched pixels";
}

// Every light type and the singular configurations the kernel guards: a point light on the
// surface (d → 0), a light exactly opposite the viewer (h = 0), spot exponents 0 and 1e3,
// non-integer exponents (pow), shininess 0 and 1e6, zero specular, orthographic views, and each
// shadow technique the batch looks up per lane.
TEST(ShadeBatch, BitIdenticalOnSingularLightsAndExponents) {
  const std::string base = R"({"glint": 1, "film": {"width": 96, "height": 64},
    "camera": {"type": "perspective", "fov": 50, "look_at": {"eye": [0, 3, 4], "target": [0, 0, 0], "up": [0, 1, 0]}},
    "materials": {"m": {"diffuse": [0.7, 0.6, 0.5], "specular": [0.5, 0.5, 0.5], "shininess": 37.5, "emission": [0.01, 0, 0]}},
    "objects": [{"shape": {"type": "plane"}, "material": "m", "transform": {"scale": 4}},
                {"shape": {"type": "sphere"}, "material": "m", "transform": {"translate": [0, 0.5, 0], "scale": 0.5}}],
    "lights": [{"type": "ambient", "intensity": 0.2},
               {"name": "p", "type": "point", "position": [0, 0, 0], "attenuation": {"constant": 1, "linear": 0.5, "quadratic": 0.25}},
               {"name": "s", "type": "spot", "position": [1, 2, 1], "direction": [-0.4, -0.8, -0.4], "cutoff": 35, "exponent": 0},
               {"name": "d", "type": "directional", "direction": [0, -0.6, -0.8]}],
    "fog": {"mode": "exp2", "density": 0.15, "color": [0.2, 0.3, 0.4]}})";
  const std::vector<std::vector<std::string>> variants = {
      {},
      {"lights.s.exponent=1000", "materials.m.shininess=1000000"},
      {"lights.s.exponent=7.25", "materials.m.shininess=0"},
      {"materials.m.specular=[0,0,0]"},
      {"lights.d.direction=[0,0.6,0.8]"},  // behind the viewer: l = −v for the plane's far side
      {R"(camera={"type": "orthographic", "height": 6, "look_at": {"eye": [0, 3, 4], "target": [0, 0, 0]}})"},
      {"lights.p.position=[0,1,0]", R"(fog={"mode": "linear", "start": 1, "end": 9, "color": [0.2, 0.3, 0.4]})"},
      // Shadows, looked up lane by lane: rays, shadow maps with PCF, stencil volumes, projection.
      {"lights.p.position=[0.5,2,0.5]", "lights.p.shadow=raytraced", "lights.s.shadow=raytraced", "lights.d.shadow=raytraced"},
      {R"(lights.s.shadow={"technique": "shadowmap", "resolution": 256, "pcf": 3})", R"(lights.d.shadow={"technique": "shadowmap", "resolution": 128})"},
      {"lights.s.shadow=stencil", "lights.d.shadow=stencil"},
  };
  for (const auto& v : variants) {
    std::string what;
    for (const auto& d : v) what += d + " ";
    SCOPED_TRACE(what);
    EXPECT_GT(expectSameBitsBatchedOrNot(sceneFromText(base, v), what), 0u);
  }
}

// Colour maps go through the batch (their lookups per lane): every filter and wrap, 8-bit sRGB
// and half textures, UV / object / normal / reflection coordinates, texture transforms, and
// ambient, specular (zero where the checker is black) and emission maps. Maps that bend the
// normal or make the exponent per pixel keep the per-pixel kernel.
TEST(ShadeBatch, BitIdenticalWithColourTextures) {
  const std::string base = R"({"glint": 1, "film": {"width": 96, "height": 64},
    "camera": {"type": "perspective", "fov": 50, "look_at": {"eye": [0, 2.5, 4], "target": [0, 0.3, 0], "up": [0, 1, 0]}},
    "textures": {"checker": {"type": "checker", "resolution": 64, "squares": 8, "colors": [[0.9, 0.8, 0.6], [0, 0, 0]]},
                 "odd": {"type": "checker", "resolution": 50, "squares": 5, "colors": [[0.2, 0.9, 0.4], [0.7, 0.1, 0.3]]},
                 "photo": {"type": "image", "file": "assets/plain_heightmap.png"},
                 "sky": {"type": "image", "file": "assets/venice_sunset_512.exr"},
                 "noise": {"type": "noise", "dimensions": 3, "seed": 5, "frequency": 3}},
    "materials": {"m": {"diffuse": {"texture": "checker", "transform": {"scale": 6, "rotation": 20}}, "specular": 0.5, "shininess": 40}},
    "objects": [{"shape": {"type": "plane"}, "material": "m", "transform": {"scale": 4}},
                {"shape": {"type": "sphere"}, "material": "m", "transform": {"translate": [0, 0.5, 0], "scale": 0.5}}],
    "lights": [{"type": "ambient", "intensity": 0.2},
               {"name": "s", "type": "spot", "position": [1, 2, 1], "direction": [-0.4, -0.8, -0.4], "cutoff": 35, "exponent": 4},
               {"name": "d", "type": "directional", "direction": [0, -0.6, -0.8]}],
    "fog": {"mode": "exp", "density": 0.05, "color": [0.2, 0.3, 0.4]}})";
  const std::vector<std::vector<std::string>> variants = {
      {},
      {R"(materials.m.diffuse={"texture": "checker", "filter": "nearest", "wrap": "clamp", "transform": {"scale": 3}})"},
      {R"(materials.m.diffuse={"texture": "odd", "filter": "bilinear", "wrap": "mirror", "transform": {"scale": 7}})"},
      {R"(materials.m.diffuse={"texture": "odd", "filter": "nearest_mip", "transform": {"scale": 9}})"},
      {R"(materials.m.diffuse={"texture": "photo", "filter": "anisotropic", "max_anisotropy": 8, "transform": {"scale": 4}})"},
      {R"(materials.m.diffuse={"texture": "sky", "filter": "ewa", "wrap_u": "repeat", "wrap_v": "clamp"})"},
      {R"(materials.m.diffuse={"texture": "sky", "coordinates": "reflection"})", R"(materials.m.ambient={"texture": "noise", "coordinates": "object"})"},
      {R"(materials.m.diffuse={"texture": "odd", "coordinates": "normal"})", R"(materials.m.emission={"texture": "checker", "factor": 0.3})"},
      {R"(materials.m.specular={"texture": "checker", "factor": 0.8, "transform": {"scale": 5}})",
       "lights.s.shadow=raytraced", R"(lights.d.shadow={"technique": "shadowmap", "resolution": 128, "pcf": 3})"},
  };
  for (const auto& v : variants) {
    std::string what;
    for (const auto& d : v) what += d + " ";
    SCOPED_TRACE(what);
    EXPECT_GT(expectSameBitsBatchedOrNot(sceneFromText(base, v), what), 0u) << "colour maps are batched";
  }
  for (const std::string map : {R"(materials.m.normal_map={"texture": "photo"})", R"(materials.m.height_map={"texture": "photo", "strength": 0.05})",
                                R"(materials.m.shininess={"texture": "odd", "factor": 40})"}) {
    SCOPED_TRACE(map);
    EXPECT_EQ(expectSameBitsBatchedOrNot(sceneFromText(base, {map}), map), 0u) << "per-pixel normals or exponents stay per pixel";
  }
}
