// The Embree reference: analytic shadow boundaries and mirror images, the depth limit, robustness
// under scaling and translation, no leaks through shared edges, and agreement of ray-traced
// primary visibility with the rasterizer.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "test_helpers.h"
#include "trace/ray_tracer.h"

using namespace glint;
using namespace glint::test;

// A sphere (radius R, centre at height h) over the plane y = 0, a point light at height L on the
// same vertical: the shadow is a disk of radius r_s = L·R / sqrt((L − h)² − R²). An orthographic
// camera looks straight down from below... it cannot see the plane's top; so it looks down from
// above, where the sphere hides the disk of radius R: the dark plane pixels form the annulus
// R < r < r_s. Measured: its area and its outer radius along the row through the centre.
TEST(Reference, ShadowBoundaryMatchesAnalyticDisk) {
  const double R = 0.5, h = 1.0, L = 3.0;
  const double rs = L * R / std::sqrt((L - h) * (L - h) - R * R);
  const int size = 400;
  const double extent = 4.0;  // world units across the film
  RenderResult r = renderText(fmt::format(R"({{"glint": 1, "film": {{"width": {0}, "height": {0}, "pixel_type": "float", "aovs": ["depth"]}},
    "camera": {{"type": "orthographic", "height": {1}, "near": 0.1, "far": 100, "look_at": {{"eye": [0, 10, 0], "target": [0, 0, 0], "up": [0, 0, -1]}}}},
    "materials": {{"m": {{"ambient": 0, "diffuse": 1, "specular": 0}}}},
    "objects": [{{"shape": {{"type": "sphere", "radius": {2}, "tessellation": 512}}, "material": "m", "transform": {{"translate": [0, {3}, 0]}}}},
                {{"shape": {{"type": "plane", "size": 20}}, "material": "m"}}],
    "lights": [{{"type": "point", "position": [0, {4}, 0], "shadow": "raytraced"}}]}})",
                                          size, extent, R, h, L));
  const double pixel = extent / size;
  size_t dark = 0;
  int outer = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      size_t i = size_t(y) * size + x;
      bool onPlane = r.film.depth[i] > 9.5;  // the plane is 10 below the eye; the sphere nearer
      bool isDark = r.film.color[i].x < 1e-6f;
      if (onPlane && isDark) {
        ++dark;
        if (y == size / 2) outer = std::max(outer, x);
      }
    }
  double expectedArea = 3.14159265358979 * (rs * rs - R * R) / (pixel * pixel);
  // A ring of boundary pixels is ~2π(r_s + R)/pixel; allow half of it (half a pixel of radius).
  double ring = 2 * 3.14159265358979 * (rs + R) / pixel;
  EXPECT_NEAR(double(dark), expectedArea, 0.5 * ring) << "r_s = " << rs;
  double measuredOuter = (outer + 1 - size / 2) * pixel;  // right edge of the last dark pixel
  EXPECT_NEAR(measuredOuter, rs, pixel) << "shadow edge position";
  EXPECT_GT(r.stats.shadowRays, 0u);
  EXPECT_TRUE(r.stats.embreeDeviceCreated);
}

// Two parallel mirrors facing each other, each with emission E and reflectivity ρ, and the
// camera between them looking at one along the normal: every bounce returns along the same
// line, so the centre pixel is E·(1 + ρ + … + ρ^D) with D = render.max_depth.
TEST(Reference, MirrorRecursionHonoursDepthLimit) {
  for (int depth : {0, 1, 2, 5}) {
    RenderResult r = renderText(fmt::format(R"({{"glint": 1, "film": {{"width": 9, "height": 9, "pixel_type": "float"}},
      "camera": {{"fov": 10, "near": 0.01, "far": 100, "look_at": {{"eye": [0, 0, 0], "target": [0, 0, -1]}}}},
      "render": {{"max_depth": {0}}},
      "materials": {{"mirror": {{"ambient": 0, "diffuse": 0, "specular": 0, "emission": 0.25, "reflectivity": 0.5, "reflection": "raytraced"}}}},
      "objects": [
        {{"shape": {{"type": "plane", "size": 50}}, "material": "mirror", "transform": [{{"rotate": {{"axis": [1, 0, 0], "degrees": 90}}}}, {{"translate": [0, 0, -2]}}]}},
        {{"shape": {{"type": "plane", "size": 50}}, "material": "mirror", "transform": [{{"rotate": {{"axis": [1, 0, 0], "degrees": -90}}}}, {{"translate": [0, 0, 3]}}]}}],
      "lights": []}})",
                                            depth));
    double expected = 0.0;
    for (int k = 0; k <= depth; ++k) expected += 0.25 * std::pow(0.5, k);
    EXPECT_NEAR(r.film.color[4 * 9 + 4].x, expected, 1e-5) << "max_depth " << depth;
    EXPECT_EQ(r.stats.reflectionRays > 0, depth > 0);
  }
}

// A mirror floor y = 0 and an emissive marker at M = (0, 1, −2): the reflection appears where the
// mirror image M' = (0, −1, −2) projects.
TEST(Reference, MirrorImageAppearsAtReflectedPosition) {
  const int w = 200, h = 150;
  RenderResult r = renderText(R"({"glint": 1, "film": {"width": 200, "height": 150, "pixel_type": "float"},
    "camera": {"fov": 60, "near": 0.05, "far": 100, "look_at": {"eye": [0, 1.5, 3], "target": [0, 0, -2]}},
    "materials": {"mirror": {"ambient": 0, "diffuse": 0, "reflectivity": 1, "reflection": "raytraced"},
                  "marker": {"ambient": 0, "diffuse": 0, "emission": [1, 0, 0]}},
    "objects": [{"shape": {"type": "plane", "size": 40}, "material": "mirror"},
                {"shape": {"type": "sphere", "radius": 0.15, "tessellation": 32}, "material": "marker", "transform": {"translate": [0, 1, -2]}}],
    "lights": []})");
  Scene s = sceneFromText(R"({"glint": 1, "film": {"width": 200, "height": 150},
    "camera": {"fov": 60, "near": 0.05, "far": 100, "look_at": {"eye": [0, 1.5, 3], "target": [0, 0, -2]}}})");
  RenderPlan plan = makeRenderPlan(s);
  auto project = [&](DVec3 world) {
    Vec4 c = plan.view.clipFromRender * Vec4(Vec3(plan.view.renderFromWorld * DVec4(world, 1.0)), 1.0f);
    return glm::ivec2(int((c.x / c.w * 0.5f + 0.5f) * w), int((0.5f - c.y / c.w * 0.5f) * h));
  };
  glm::ivec2 direct = project(DVec3(0, 1, -2)), mirrored = project(DVec3(0, -1, -2));
  EXPECT_NEAR(r.film.color[size_t(direct.y) * w + direct.x].x, 1.0f, 1e-5f);
  EXPECT_NEAR(r.film.color[size_t(mirrored.y) * w + mirrored.x].x, 1.0f, 1e-5f) << "no mirror image at " << mirrored.x << "," << mirrored.y;
  // Between the two, the mirror reflects the black background.
  glm::ivec2 mid = (direct + mirrored) / 2;
  EXPECT_EQ(r.film.color[size_t(mid.y) * w + mid.x].x, 0.0f);
}

namespace {
std::string robustnessScene(double scale, double offset) {
  // Attenuation is constant and there is no fog, so the image does not depend on scale.
  auto p = [&](double x, double y, double z) { return fmt::format("[{:.17g}, {:.17g}, {:.17g}]", x * scale + offset, y * scale + offset, z * scale + offset); };
  return fmt::format(R"({{"glint": 1, "film": {{"width": 160, "height": 120, "pixel_type": "float"}},
    "camera": {{"fov": 45, "near": {0:.17g}, "far": {1:.17g}, "look_at": {{"eye": {2}, "target": {3}}}}},
    "materials": {{"m": {{"ambient": 0.1, "diffuse": 0.8, "specular": 0.3, "shininess": 20}},
                  "mirror": {{"ambient": 0, "diffuse": 0.1, "reflectivity": 0.6, "reflection": "raytraced"}}}},
    "objects": [
      {{"shape": {{"type": "sphere", "tessellation": 64}}, "material": "mirror", "transform": [{{"translate": [-0.8, 1, 0]}}, {{"scale": {4:.17g}}}, {{"translate": [{5:.17g}, {5:.17g}, {5:.17g}]}}]}},
      {{"shape": {{"type": "box", "size": [0.8, 1.2, 0.8]}}, "material": "m", "transform": [{{"translate": [1, 0.6, -0.3]}}, {{"scale": {4:.17g}}}, {{"translate": [{5:.17g}, {5:.17g}, {5:.17g}]}}]}},
      {{"shape": {{"type": "plane", "size": 10, "subdivisions": 8}}, "material": "m", "transform": [{{"scale": {4:.17g}}}, {{"translate": [{5:.17g}, {5:.17g}, {5:.17g}]}}]}}],
    "lights": [{{"type": "ambient", "intensity": 0.2}},
               {{"type": "point", "position": {6}, "intensity": 0.8, "shadow": "raytraced"}},
               {{"type": "directional", "direction": [-0.3, -1, -0.2], "intensity": 0.3, "shadow": "raytraced"}}]}})",
                     0.05 * scale, 100.0 * scale, p(0, 2.5, 5), p(0, 0.6, 0), scale, offset, p(-2, 5, 3));
}
}  // namespace

// The same scene scaled by 1e−4 and 1e4 and translated by 1e6 renders the same image, for the
// raster and the ray-traced paths: no shadow acne, no light leaks, no lost reflections.
// Tolerance: mean absolute error ≤ 2e−3 and at most 1 % of pixels off by more than 0.05
// (silhouette pixels may shift by a sub-pixel amount at 1e6, where float steps are 0.06 units).
TEST(Reference, InvariantUnderScaleAndTranslation) {
  RenderResult base = renderText(robustnessScene(1.0, 0.0));
  Image ref = filmImage(base.film, false);
  struct Case { double scale, offset; const char* name; };
  for (Case c : {Case{1e-4, 0.0, "scale 1e-4"}, Case{1e4, 0.0, "scale 1e4"}, Case{1.0, 1e6, "translate 1e6"}}) {
    RenderResult r = renderText(robustnessScene(c.scale, c.offset));
    Image img = filmImage(r.film, false);
    ImageDiff d = compareImages(img, ref, 0.05);
    EXPECT_LE(d.meanAbs, 2e-3) << c.name;
    EXPECT_LE(d.fractionAbove, 0.01) << c.name << ": " << d.fractionAbove * 100 << " % of pixels differ by > 0.05";
    if (d.meanAbs > 2e-3 || d.fractionAbove > 0.01) writeFailureImages(std::string("robustness-") + c.name, img, ref);
  }
}

// A point light inside a closed sphere mesh (shared edges everywhere): shadow rays from the
// plane outside must never slip through between triangles. Nothing outside is lit.
TEST(Reference, NoLeaksThroughSharedEdges) {
  RenderResult r = renderText(R"({"glint": 1, "film": {"width": 200, "height": 150, "pixel_type": "float"},
    "camera": {"fov": 50, "look_at": {"eye": [0, 4, 6], "target": [0, 0, 0]}},
    "materials": {"m": {"ambient": 0, "diffuse": 1, "specular": 1, "shininess": 5}},
    "objects": [{"shape": {"type": "sphere", "radius": 1, "tessellation": 97}, "material": "m", "transform": {"translate": [0, 1.2, 0]}},
                {"shape": {"type": "plane", "size": 20, "subdivisions": 9}, "material": "m"}],
    "lights": [{"type": "point", "position": [0.0123, 1.2077, -0.0131], "intensity": 50, "shadow": "raytraced"}]})");
  size_t lit = 0;
  for (const auto& c : r.film.color) lit += c.x > 0.0f;
  EXPECT_EQ(lit, 0u) << "pixels lit by a light sealed inside a closed mesh";
  EXPECT_GT(r.stats.shadowRays, 10000u);
}

TEST(Reference, OffsetIsScaleInvariant) {
  for (float scale : {1e-4f, 1.0f, 1e4f, 1e6f}) {
    Vec3 p(0.3f * scale, -0.7f * scale, 0.45f * scale);
    Vec3 n(0.0f, 1.0f, 0.0f);
    const float triangleScale = 1.0f * scale;
    Vec3 q = offsetRayOrigin(p, n, triangleScale);
    float moved = q.y - p.y;
    EXPECT_GT(moved, 0.0f);
    // A few hundred ulps of the coordinate: relative offset ~3e−5, whatever the scale.
    EXPECT_LT(moved / triangleScale, 1e-4f) << scale;
    EXPECT_GT(moved / triangleScale, 1e-6f) << scale;
    EXPECT_EQ(q.x, p.x);
    // Near the origin (|p| ≪ scale) the offset is still relative to the triangle's scale.
    Vec3 q0 = offsetRayOrigin(Vec3(0.0f), n, triangleScale);
    EXPECT_NEAR(q0.y / triangleScale, 1.0f / 65536.0f, 1e-9f) << scale;
  }
}

// Ray-traced primaries against the rasterizer on the same scene: away from silhouettes (where a
// pixel centre may fall on either side of an edge) the images agree.
TEST(Reference, RayTracedPrimaryAgreesWithRasterizer) {
  for (const char* scene : {"scenes/shadows-raytraced.json", "scenes/reflections-raytraced.json", "scenes/showcase.json"}) {
    SCOPED_TRACE(scene);
    Scene raster = loadScene(sourcePath(scene));
    raster.film.depthAov = true;
    raster.render.rayTracedPrimary = false;
    Scene traced = raster;
    traced.render.rayTracedPrimary = true;
    RenderResult a = renderScene(raster), b = renderScene(traced);
    const int w = raster.film.width, h = raster.film.height;
    size_t compared = 0, disagree = 0;
    for (int y = 1; y + 1 < h; ++y)
      for (int x = 1; x + 1 < w; ++x) {
        // A silhouette: the raster depth jumps by more than 2 % within the 3×3 neighbourhood.
        float d = a.film.depth[size_t(y) * w + x];
        bool edge = false;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) edge |= std::abs(a.film.depth[size_t(y + dy) * w + x + dx] - d) > 0.02f * d;
        if (edge) continue;
        ++compared;
        const Rgb& p = a.film.color[size_t(y) * w + x];
        const Rgb& q = b.film.color[size_t(y) * w + x];
        if (glm::length(p - q) > 0.02f) ++disagree;
      }
    double fraction = double(disagree) / compared;
    RecordProperty(std::string("disagree_") + scene, std::to_string(fraction));
    EXPECT_GT(compared, size_t(w * h) / 2);
    EXPECT_LT(fraction, 0.002) << disagree << " of " << compared << " non-silhouette pixels differ by > 0.02";
  }
}

// Occlusion rays aimed exactly through the shared edges and vertices of a subdivided plane (grid
// spacing 1/8, so the crossing points are exact in float) must all be blocked, at every scale.
TEST(Reference, RaysThroughGridEdgesNeverLeak) {
  for (double scale : {1e-4, 1.0, 1e4}) {
    Scene scene = sceneFromText(fmt::format(R"({{"glint": 1,
      "objects": [{{"shape": {{"type": "plane", "size": 2, "subdivisions": 16}}, "transform": {{"scale": {}}}}}]}})", scale));
    RenderPlan plan = makeRenderPlan(scene);
    RayTracer tracer(scene, plan.view);
    int leaks = 0, rays = 0;
    for (int i = 0; i <= 16; ++i)
      for (int k = 0; k <= 32; ++k) {
        // Along grid line x = i/8 − 1 (vertices at even k, mid-edges at odd k), and diagonals.
        for (int variant = 0; variant < 2; ++variant) {
          double x = i / 8.0 - 1.0, z = k / 16.0 - 1.0;
          if (variant == 1) std::swap(x, z);
          if (std::abs(x) >= 1.0 || std::abs(z) >= 1.0) continue;
          DVec3 below = plan.view.renderFromWorld * DVec4(x * scale, -1.0 * scale, z * scale, 1.0);
          Vec3 origin(below), dir(0.0f, float(2.0 * scale), 0.0f);
          ++rays;
          if (!tracer.occluded(origin, dir, 1.0f)) ++leaks;
        }
      }
    EXPECT_GT(rays, 900);
    EXPECT_EQ(leaks, 0) << "scale " << scale;
  }
}
