// Multisampling (render.msaa): the standard sample positions, coverage per sample against the
// exact edge test, a box resolve that converges to the supersampled image, shading once per
// pixel and triangle, and the ray-traced paths on the same positions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "core/diagnostics.h"
#include "raster/sample_pattern.h"
#include "render/renderer.h"
#include "test_helpers.h"

using namespace glint;
using namespace glint::test;

namespace {

// RMSE over the colour channels of two films of one size.
double rmse(const Film& a, const Film& b) {
  double sum = 0.0;
  for (size_t i = 0; i < a.color.size(); ++i)
    for (int c = 0; c < 3; ++c) sum += double(a.color[i][c] - b.color[i][c]) * double(a.color[i][c] - b.color[i][c]);
  return std::sqrt(sum / (3.0 * double(a.color.size())));
}

// A flat triangle seen by an orthographic camera whose world units are pixels: x_px = x + 32,
// y_px = 24 − y on a 64 × 48 film. Lit by ambient light only, so it is one colour.
const char* kFlatTriangle = R"({"glint": 1, "film": {"width": 64, "height": 48, "background": [0, 0, 0], "pixel_type": "float"},
  "camera": {"type": "orthographic", "height": 48, "near": 0.1, "far": 50, "look_at": {"eye": [0, 0, 10], "target": [0, 0, 0]}},
  "materials": {"flat": {"diffuse": 0, "specular": 0, "ambient": 1}},
  "objects": [{"material": "flat", "shape": {"type": "mesh", "positions": [-27.3, -19.1, 0, 29.6, -7.45, 0, -3.2, 21.7, 0], "indices": [0, 1, 2]}}],
  "lights": [{"type": "ambient", "intensity": 1}]})";

const char* kSphere = R"({"glint": 1, "film": {"width": 96, "height": 72, "background": [0.9, 0.9, 1.0], "pixel_type": "float"},
  "camera": {"fov": 40, "look_at": {"eye": [0, 0.5, 4], "target": [0, 0, 0]}},
  "objects": [{"shape": {"type": "sphere", "tessellation": 32}},
              {"shape": {"type": "plane", "size": 6}, "transform": {"translate": [0, -1, 0]}}],
  "lights": [{"type": "ambient", "intensity": 0.1}, {"name": "key", "type": "point", "position": [2, 3, 2], "shadow": "stencil"}]})";

}  // namespace

// The Direct3D standard patterns, which are Vulkan's standard sample locations: compared with
// the locations Vulkan's specification lists in [0, 1)² (table "Standard sample locations").
TEST(Msaa, StandardSamplePositions) {
  const std::vector<std::vector<std::pair<double, double>>> vulkan = {
      {{0.5, 0.5}},
      {{0.75, 0.75}, {0.25, 0.25}},
      {{0.375, 0.125}, {0.875, 0.375}, {0.125, 0.625}, {0.625, 0.875}},
      {{0.5625, 0.3125}, {0.4375, 0.6875}, {0.8125, 0.5625}, {0.3125, 0.1875}, {0.1875, 0.8125}, {0.0625, 0.4375}, {0.6875, 0.9375}, {0.9375, 0.0625}}};
  for (const auto& expected : vulkan) {
    const int n = int(expected.size());
    ASSERT_TRUE(hasStandardSamplePattern(n));
    const SamplePattern p = standardSamplePattern(n);
    ASSERT_EQ(p.count, n);
    double mx = 0, my = 0;
    for (int s = 0; s < n; ++s) {
      EXPECT_EQ(p.at[size_t(s)].x / 256.0, expected[size_t(s)].first) << n << " samples, sample " << s;
      EXPECT_EQ(p.at[size_t(s)].y / 256.0, expected[size_t(s)].second) << n << " samples, sample " << s;
      mx += p.at[size_t(s)].x / 256.0 / n;
      my += p.at[size_t(s)].y / 256.0 / n;
    }
    EXPECT_EQ(mx, 0.5);  // a fully covered pixel is shaded at its centre
    EXPECT_EQ(my, 0.5);
  }
  EXPECT_FALSE(hasStandardSamplePattern(3));
  EXPECT_FALSE(hasStandardSamplePattern(16));
}

// Each pixel's coverage A is the share of its samples inside the triangle, by the exact edge test
// at the standard positions (pixels with a sample within 1/64 pixel of an edge are skipped: the
// vertices are snapped to 1/256 pixel). Colour is A times the triangle's colour (a box resolve
// over a black background).
TEST(Msaa, CoverageIsTheSamplesInsideTheTriangle) {
  const double vx[3] = {-27.3 + 32, 29.6 + 32, -3.2 + 32}, vy[3] = {24 + 19.1, 24 + 7.45, 24 - 21.7};
  for (int n : {2, 4, 8}) {
    const Film f = renderScene(sceneFromText(kFlatTriangle, {fmt::format("render.msaa={}", n)})).film;
    const SamplePattern p = standardSamplePattern(n);
    int checked = 0, partial = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 64; ++x) {
        int inside = 0;
        bool nearEdge = false;
        for (int s = 0; s < n; ++s) {
          const double sx = x + p.at[size_t(s)].x / 256.0, sy = y + p.at[size_t(s)].y / 256.0;
          bool in = true;
          for (int e = 0; e < 3; ++e) {
            const int a = e, b = (e + 1) % 3;
            const double ex = vx[b] - vx[a], ey = vy[b] - vy[a];
            const double d = (ex * (sy - vy[a]) - ey * (sx - vx[a])) / std::hypot(ex, ey);  // signed distance, pixels
            if (std::abs(d) < 1.0 / 64) nearEdge = true;
            in = in && d < 0;  // the winding on screen (y down) makes the inside negative
          }
          inside += in ? 1 : 0;
        }
        if (nearEdge) continue;
        ++checked;
        const size_t i = f.index(x, y);
        ASSERT_EQ(f.alpha[i], float(inside) / float(n)) << n << " samples at " << x << "," << y;
        ASSERT_NEAR(f.color[i].x, float(inside) / float(n), 1e-6) << n << " samples at " << x << "," << y;
        partial += inside > 0 && inside < n;
      }
    EXPECT_GT(checked, 64 * 48 * 9 / 10);
    EXPECT_GT(partial, 40) << "the edges' pixels";
  }
}

// More samples, closer to the supersampled image: against a 16×16 supersampled render of the same
// frame, 4 samples have less than half the error of 1, and 8 less than 4. Pixels fully covered
// by one triangle are shaded exactly as without multisampling.
TEST(Msaa, ConvergesToTheSupersampledImage) {
  const Film reference = renderScene(sceneFromText(kSphere, {"render.supersample=16"})).film;
  double error[9] = {};
  for (int n : {1, 2, 4, 8}) error[n] = rmse(renderScene(sceneFromText(kSphere, {fmt::format("render.msaa={}", n)})).film, reference);
  EXPECT_LT(error[2], error[1]);
  EXPECT_LT(error[4], 0.5 * error[1]) << "1 sample: " << error[1] << ", 4: " << error[4];
  EXPECT_LT(error[8], error[4]);
  const Film one = renderScene(sceneFromText(kFlatTriangle)).film, four = renderScene(sceneFromText(kFlatTriangle, {"render.msaa=4"})).film;
  size_t same = 0, interior = 0;
  for (size_t i = 0; i < one.color.size(); ++i)
    if (four.alpha[i] == 1.0f) {
      ++interior;
      same += std::memcmp(&one.color[i], &four.color[i], sizeof(Rgb)) == 0;
    }
  EXPECT_EQ(same, interior);
}

// Shading once per pixel and triangle: a plane of two triangles filling the frame shades every
// pixel once, and twice only where its samples see both triangles (the diagonal's pixels);
// elsewhere the pixel is the single-sample render's, bit for bit.
TEST(Msaa, ShadesOncePerPixelAndTriangle) {
  const char* plane = R"({"glint": 1, "film": {"width": 80, "height": 60, "pixel_type": "float"},
    "camera": {"fov": 30, "look_at": {"eye": [0, 3, 0.01], "target": [0, 0, 0]}},
    "objects": [{"shape": {"type": "plane", "size": 20}}],
    "lights": [{"type": "spot", "position": [0.5, 2, 0.3], "target": [0, 0, 0], "cutoff": 40, "exponent": 10}]})";
  const RenderResult one = renderScene(sceneFromText(plane)), four = renderScene(sceneFromText(plane, {"render.msaa=4"}));
  const uint64_t pixels = 80 * 60;
  EXPECT_EQ(one.stats.fragmentsShaded, pixels);
  EXPECT_GT(four.stats.fragmentsShaded, pixels);              // the diagonal
  EXPECT_LE(four.stats.fragmentsShaded, pixels + 2 * 80);     // … and only it
  size_t differ = 0;
  for (size_t i = 0; i < pixels; ++i) {
    ASSERT_EQ(four.film.alpha[i], 1.0f);
    differ += std::memcmp(&one.film.color[i], &four.film.color[i], sizeof(Rgb)) != 0;
  }
  EXPECT_LE(differ, four.stats.fragmentsShaded - pixels);
  EXPECT_EQ(one.stats.edgePixels, 0u);
  EXPECT_EQ(four.stats.msaaSamples, 4);
  EXPECT_GE(four.stats.edgePixels, differ);                                   // every pixel that changed was shaded by fragment
  EXPECT_LE(four.stats.fragmentsShaded - pixels, four.stats.edgePixels * 3);  // at most 4 fragments each
}

// The ray-traced paths take the same positions: ray-traced primaries agree with the rasterizer at
// 4 samples on all but knife-edge samples (a sample within the snapping's 1/512 pixel of an edge);
// and hard ray-traced shadows are resolved per sample like stencil shadows, so stencil and rays
// still differ only where their tests differ. (One ray per fragment instead gives an RMSE of about
// 0.009 on such a stencil comparison: measured on scenes/shadows-stencil.json.)
TEST(Msaa, RayTracedPathsUseTheSamePositions) {
  const Film raster4 = renderScene(sceneFromText(kSphere, {"render.msaa=4", "lights.key.shadow=\"raytraced\""})).film;
  const Film traced4 = renderScene(sceneFromText(kSphere, {"render.msaa=4", "render.primary=\"raytraced\""})).film;
  const Film stencil4 = renderScene(sceneFromText(kSphere, {"render.msaa=4"})).film;
  size_t differ = 0, coverage = 0, fractional = 0;
  for (size_t i = 0; i < raster4.color.size(); ++i) {
    const Rgb d = glm::abs(raster4.color[i] - traced4.color[i]);
    differ += std::max({d.x, d.y, d.z}) > 0.01f;
    coverage += raster4.alpha[i] != traced4.alpha[i];
    fractional += raster4.alpha[i] > 0.0f && raster4.alpha[i] < 1.0f;
  }
  EXPECT_GT(fractional, 100u);
  EXPECT_LE(differ, raster4.color.size() / 500) << "ray-traced primaries differ from the rasterizer on " << differ << " pixels";
  EXPECT_LE(coverage, raster4.color.size() / 500);
  const double shadows4 = rmse(stencil4, raster4);
  EXPECT_LT(shadows4, 3e-3);
}

// render.msaa takes the standard counts only; anything else is refused, naming the choices.
TEST(Msaa, RefusesNonStandardCounts) {
  for (const char* bad : {"3", "16", "0"}) {
    try {
      sceneFromText(kSphere, {std::string("render.msaa=") + bad});
      ADD_FAILURE() << bad << " accepted";
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("render.msaa"), std::string::npos) << m;
      EXPECT_TRUE(m.find("1, 2, 4 or 8") != std::string::npos || m.find("between 1 and 8") != std::string::npos || m.find("[1, 8]") != std::string::npos) << m;
    }
  }
}
