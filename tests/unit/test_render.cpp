// Whole-render tests: analytic images, determinism across thread counts, golden images.
#include <gtest/gtest.h>

#include <cstring>

#include <fmt/format.h>

#include <filesystem>

#include "raster/triangle_setup.h"
#include "test_helpers.h"

namespace fs = std::filesystem;
using namespace glint;
using namespace glint::test;

// An orthographic camera looking straight at a plane lit head-on by a directional light:
// every pixel is exactly M_A·I_A + M_D·I_D·1 = 0.25·0.4 + 0.5·1 = 0.6 (pbrt-style analytic test).
TEST(Render, AnalyticLitPlane) {
  RenderResult r = renderText(R"({"glint": 1, "film": {"width": 40, "height": 30},
    "camera": {"type": "orthographic", "height": 1, "near": 0.5, "far": 10, "look_at": {"eye": [0, 5, 0], "target": [0, 0, 0], "up": [0, 0, -1]}},
    "materials": {"m": {"ambient": 0.25, "diffuse": 0.5, "specular": 0}},
    "objects": [{"shape": {"type": "plane", "size": 4}, "material": "m"}],
    "lights": [{"type": "ambient", "intensity": 0.4}, {"type": "directional", "direction": [0, -1, 0]}]})");
  for (const auto& c : r.film.color) {
    ASSERT_NEAR(c.x, 0.6f, 1e-6f);
    ASSERT_EQ(c.x, c.y);
  }
  EXPECT_EQ(r.stats.fragmentsShaded, 40u * 30u);
}

// A sphere seen by an orthographic camera covers the pixels whose centres lie within its
// projected disk (up to tessellation): count them against π r² in pixels.
TEST(Render, SphereCoverageMatchesDiskArea) {
  RenderResult r = renderText(R"({"glint": 1, "film": {"width": 200, "height": 200, "background": 0},
    "camera": {"type": "orthographic", "height": 4, "near": 0.1, "far": 10, "look_at": {"eye": [0, 0, 5], "target": [0, 0, 0]}},
    "materials": {"white": {"ambient": 1, "diffuse": 0}},
    "objects": [{"shape": {"type": "sphere", "radius": 1, "tessellation": 512}, "material": "white"}],
    "lights": [{"type": "ambient", "intensity": 1}]})");
  size_t covered = 0;
  for (const auto& c : r.film.color) covered += c.x > 0.5f;
  double expected = 3.14159265358979 * 50.0 * 50.0;  // radius 1 = 50 pixels
  EXPECT_NEAR(double(covered), expected, expected * 0.002);
}

TEST(Render, DeterministicAcrossThreadCounts) {
  for (const auto& f : sceneFiles()) {
    SCOPED_TRACE(f);
    Scene s = loadScene(f);
    RenderOptions one, two, three;
    one.threads = 1;
    two.threads = 2;
    three.threads = 3;
    Film a = renderScene(s, one).film, b = renderScene(s, two).film, c = renderScene(s, three).film;
    ASSERT_EQ(a.color.size(), b.color.size());
    EXPECT_TRUE(std::memcmp(a.color.data(), b.color.data(), a.color.size() * sizeof(Rgb)) == 0) << "1 vs 2 threads differ";
    EXPECT_TRUE(std::memcmp(a.color.data(), c.color.data(), a.color.size() * sizeof(Rgb)) == 0) << "1 vs 3 threads differ";
    EXPECT_EQ(a.depth, b.depth);
    EXPECT_EQ(a.normal.size(), b.normal.size());
  }
}

TEST(Render, NoNonFinitePixelsInShippedScenes) {
  for (const auto& f : sceneFiles()) {
    SCOPED_TRACE(f);
    RenderResult r = renderScene(loadScene(f));
    EXPECT_EQ(r.stats.nonFinitePixels, 0u);
    for (const auto& c : r.film.color) ASSERT_TRUE(isFinite(c));
  }
}

TEST(Render, PlainSceneBuildsNoRayTracing) {
  RenderResult r = renderScene(loadScene(sourcePath("scenes/showcase.json")));
  EXPECT_FALSE(r.stats.embreeDeviceCreated);
  ASSERT_GE(r.stats.passes.size(), 2u);
  EXPECT_EQ(r.stats.passes[0].name, "raster.visibility");
  EXPECT_GT(r.stats.trianglesIn, 3000u);
  EXPECT_GT(r.stats.backfaceCulled, 0u);
}

TEST(Render, EmptySceneAndTinyFilm) {
  RenderResult empty = renderText(R"({"glint": 1, "film": {"width": 8, "height": 4, "background": [0.5, 0.25, 1]}})");
  for (const auto& c : empty.film.color) EXPECT_EQ(c, Rgb(0.5f, 0.25f, 1.0f));
  RenderResult tiny = renderText(R"({"glint": 1, "film": {"width": 1, "height": 1}, "objects": [{"shape": {"type": "sphere"}}],
    "lights": [{"type": "point", "position": [0, 0, 5]}]})");
  EXPECT_EQ(tiny.film.color.size(), 1u);
  EXPECT_GT(tiny.film.color[0].x, 0.0f);
}

// Golden images: each scene against reference_renders/<scene>.exr. Metric: mean absolute
// error over all channels ≤ 1e-3, and at most 0.1 % of pixels with a channel error > 0.02
// (a few silhouette pixels may flip between compilers' float rounding). The reference is
// half-float, so the render is quantized to half before comparing. A failure writes
// actual, reference and 10×|difference| EXRs to build/test-output/.
TEST(Render, GoldenImages) {
  for (const auto& f : sceneFiles()) {
    std::string stem = fs::path(f).stem().string();
    SCOPED_TRACE(stem);
    std::string ref = sourcePath("reference_renders/" + stem + ".exr");
    Scene scene = loadScene(f);
    scene.render.reference = true;  // as scripts/make-references renders them
    RenderResult r = renderScene(scene);
    Image actual = filmImage(r.film, true);
    if (!fs::exists(ref)) {
      writeFailureImages(stem, actual, Image{});
      ADD_FAILURE() << "no reference " << ref << ": run scripts/make-references (deliberately) to create it";
      continue;
    }
    Image reference = readExrRgb(ref);
    ImageDiff d = compareImages(actual, reference, 0.02);
    bool ok = d.meanAbs <= 1e-3 && d.fractionAbove <= 0.001;
    if (!ok) writeFailureImages(stem, actual, reference);
    EXPECT_TRUE(ok) << "mean abs " << d.meanAbs << ", max abs " << d.maxAbs << ", pixels above 0.02: " << d.fractionAbove * 100
                    << " % (images in " << outputPath("") << ")";
  }
}

// The depth AOV comes from the shading loop's perspective-correct interpolation. For a camera
// at the origin looking down −Z over the ground plane y = −1 (which crosses the near plane, so
// many triangles are clipped), the pixel-centre ray at NDC height y_ndc < 0 meets the plane at
// eye depth z = 1 / (−y_ndc · tan(fov/2)).
TEST(Render, DepthAovMatchesAnalyticGroundPlane) {
  RenderResult r = renderText(R"({"glint": 1, "film": {"width": 120, "height": 90, "aovs": ["depth"], "pixel_type": "float"},
    "camera": {"fov": 60, "near": 0.05, "far": 500, "transform": {"translate": [0, 0, 0]}},
    "objects": [{"shape": {"type": "plane", "size": 400, "subdivisions": 7}, "transform": {"translate": [0.3, -1, 0.7]}}],
    "lights": [{"type": "ambient"}]})");
  const double tanHalf = std::tan(glm::radians(30.0));
  double worst = 0.0;
  int checked = 0;
  for (int y = 50; y < 90; ++y) {
    double yNdc = 1.0 - 2.0 * (y + 0.5) / 90.0;
    double expected = 1.0 / (-yNdc * tanHalf);
    for (int x = 10; x < 110; ++x) {
      double z = r.film.depth[size_t(y) * 120 + x];
      worst = std::max(worst, std::abs(z - expected) / expected);
      ++checked;
    }
  }
  EXPECT_GT(r.stats.clipped, 0u);
  EXPECT_EQ(checked, 4000);
  EXPECT_LT(worst, 1e-4) << "relative depth error";
}

// A transform with a negative determinant mirrors the object: its winding reverses, so the
// rasterizer must swap front and back, and normals must stay outward. Mirroring an asymmetric
// object across x = 0, with the camera and the light symmetric about that plane, must give the
// horizontal flip of the image of the original (raster path and ray-traced path).
TEST(Render, MirroringTransformFlipsTheImage) {
  auto scene = [](bool mirror, const char* primary) {
    std::string m = mirror ? R"(, {"scale": [-1, 1, 1]})" : "";
    return fmt::format(R"({{"glint": 1, "film": {{"width": 128, "height": 96, "pixel_type": "float"}},
      "camera": {{"fov": 40, "look_at": {{"eye": [0, 1.2, 5], "target": [0, 0.4, 0]}}}},
      "render": {{"primary": "{}"}},
      "materials": {{"m": {{"ambient": 0.05, "diffuse": [0.8, 0.5, 0.3], "specular": 0.5, "shininess": 20}}}},
      "objects": [{{"shape": {{"type": "gltf", "file": "assets/box/Box.glb"}}, "material": "m",
                   "transform": [{{"rotate": {{"axis": [0.3, 1, 0.2], "degrees": 37}}}}, {{"translate": [0.9, 0.5, 0]}}{}]}},
                  {{"shape": {{"type": "mesh", "positions": [0, 0, 0.6, 0.6, 0, -0.4, -0.6, 0, -0.4, 0.1, 1.1, 0.2],
                     "indices": [0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3]}}, "material": "m", "transform": [{{"translate": [-0.8, 0, 0.3]}}{}]}}],
      "lights": [{{"type": "directional", "direction": [0, -0.6, -1]}}, {{"type": "point", "position": [0, 3, 2], "intensity": 0.5}}]}})",
                       primary, m, m);
  };
  for (const char* primary : {"raster", "raytraced"}) {
    SCOPED_TRACE(primary);
    RenderResult a = renderText(scene(false, primary)), b = renderText(scene(true, primary));
    Image flipped = filmImage(a.film, false), mirrored = filmImage(b.film, false);
    for (int y = 0; y < 96; ++y)
      for (int x = 0; x < 128; ++x)
        for (int c = 0; c < 3; ++c) flipped.rgb[(size_t(y) * 128 + x) * 3 + c] = a.film.color[size_t(y) * 128 + (127 - x)][c];
    ImageDiff d = compareImages(mirrored, flipped, 0.05);
    EXPECT_LT(d.meanAbs, 2e-3);
    EXPECT_LT(d.fractionAbove, 0.005);
    size_t lit = 0;
    for (const auto& c : b.film.color) lit += c.x > 0.1f;
    EXPECT_GT(lit, 800u);
  }
}

// Set-up storage reused across renders (RenderOptions::reuseBins, as the benchmark's repeated
// frames do): a render after a bigger, different scene is bit-identical to a fresh one.
TEST(Render, ReusedBinsGiveTheSameImage) {
  TriangleBins bins;
  RenderOptions reuse;
  reuse.reuseBins = &bins;
  const Scene big = loadScene(sourcePath("scenes/compare-shadows-large.json"));
  const Scene small = loadScene(sourcePath("scenes/lights-spot.json"));
  (void)renderScene(big, reuse);
  const size_t chunksBefore = bins.chunks.size();
  RenderResult reused = renderScene(small, reuse), fresh = renderScene(small);
  EXPECT_GT(chunksBefore, 0u);
  ASSERT_EQ(reused.film.color.size(), fresh.film.color.size());
  EXPECT_EQ(std::memcmp(reused.film.color.data(), fresh.film.color.data(), fresh.film.color.size() * sizeof(Rgb)), 0);
  EXPECT_EQ(reused.stats.trianglesSetup, fresh.stats.trianglesSetup);
}
