// Interpolation precision (R12 item 2): coverage and depth testing use vertices snapped to 1/256
// pixel, but a pixel's surface point comes from the unsnapped vertices, so it lies on the camera
// ray through the pixel centre to float rounding. Measured against an analytic plane evaluated in
// double: the depth AOV at interior pixels; and the shaded colour against the double-precision
// evaluation of the same pixels (a spot light with quadratic attenuation: where snapping showed).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "render/renderer.h"
#include "test_helpers.h"

using namespace glint;
using namespace glint::test;

namespace {

struct ErrorStats {
  double median = 0.0, p99 = 0.0;
  size_t count = 0;
};
ErrorStats stats(std::vector<double> e) {
  ErrorStats s;
  s.count = e.size();
  if (e.empty()) return s;
  std::sort(e.begin(), e.end());
  s.median = e[e.size() / 2];
  s.p99 = e[std::min(e.size() - 1, e.size() * 99 / 100)];
  return s;
}

// The plane y = 0 seen from `eye`: per pixel, the relative error of the depth AOV against the
// exact ray–plane intersection in double, at pixels whose 3×3 neighbourhood is all covered (no
// silhouette). Depth is along the view axis: with the camera-space direction (x, y, −1) the ray
// parameter t is that depth.
ErrorStats planeDepthError(const Scene& scene, const Film& film) {
  const Camera& cam = scene.camera;
  const double tanHalf = std::tan(cam.fovYDegrees * M_PI / 360.0), aspect = double(film.width) / film.height;
  const DVec3 eye(cam.worldFromCamera[3]);
  const DMat3 axes(cam.worldFromCamera);
  std::vector<double> errors;
  for (int y = 1; y + 1 < film.height; ++y)
    for (int x = 1; x + 1 < film.width; ++x) {
      bool interior = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) interior = interior && film.alpha[film.index(x + dx, y + dy)] == 1.0f;
      if (!interior) continue;
      const double nx = (x + 0.5) / film.width * 2.0 - 1.0, ny = 1.0 - (y + 0.5) / film.height * 2.0;
      const DVec3 dir = axes * DVec3(nx * tanHalf * aspect, ny * tanHalf, -1.0);
      const double t = -eye.y / dir.y;  // dir.y < 0 wherever the plane is seen
      errors.push_back(std::abs(double(film.depth[film.index(x, y)]) - t) / t);
    }
  return stats(std::move(errors));
}

// A ground plane under a spot light with quadratic attenuation, seen at a grazing angle.
std::string planeScene(const std::string& shape) {
  return R"({"glint": 1, "film": {"width": 320, "height": 240, "background": [0, 0, 0], "aovs": ["depth"]},
    "camera": {"fov": 50, "look_at": {"eye": [0.37, 1.3, 4.1], "target": [-0.2, 0, -3], "up": [0, 1, 0]}},
    "objects": [{"shape": )" + shape + R"(}],
    "lights": [{"type": "spot", "position": [0.2, 0.5, 0.5], "direction": [0, -1, -1.2], "cutoff": 70, "exponent": 15,
                "attenuation": {"constant": 0, "linear": 0, "quadratic": 1}}]})";
}

// The two meshes of the plane: one large triangle, and a 64×64 grid.
const std::pair<const char*, const char*> kPlanes[] = {{"one triangle", R"({"type": "mesh", "positions": [-30, 0, 8, 30, 0, 8, 0, 0, -60]})"},
                                                       {"64x64 grid", R"({"type": "plane", "size": 24, "subdivisions": 64})"}};

}  // namespace

// Snapped vertices (before R12) gave median relative depth errors of 1.9e-5 on the single triangle
// and 5.9e-6 on the grid (p99 1.5e-4, 4.4e-5): each vertex up to 1/512 pixel away. Unsnapped, what
// remains is float rounding of the projection, the planes and the interpolated position: 9.7e-8
// and 5.3e-8 (p99 3.6e-7, 2.0e-7) — the single triangle's corners, 60 units away, cost it the
// cancellation of interpolating large coordinates in float.
TEST(Interpolation, DepthOnAnAnalyticPlaneIsFloatExact) {
  std::string table;
  for (const auto& [name, shape] : kPlanes) {
    SCOPED_TRACE(name);
    const Scene scene = sceneFromText(planeScene(shape));
    const Film film = renderScene(scene).film;
    const ErrorStats e = planeDepthError(scene, film);
    ASSERT_GT(e.count, 30000u);
    EXPECT_LE(e.median, 2e-7) << "median relative depth error";
    EXPECT_LE(e.p99, 1e-6) << "p99 relative depth error";
    table += fmt::format("{}: median {:.3g}, p99 {:.3g} over {} pixels; ", name, e.median, e.p99, e.count);
  }
  RecordProperty("depth_error", table);
  std::cout << table << "\n";
}

// The shaded colour against the double-precision evaluation of the same pixels (every step in
// double from the scene's double transforms): relative error per channel where the value is
// above 1e-3 of the brightest pixel. Snapped (before R12): median 3.2e-4 and 1.2e-4, p99 2.4e-3
// and 1.3e-3 — the spot's exponent and 1/d² amplify the position's error. Unsnapped: median
// 3.2e-6 and 8.0e-7, p99 3.1e-5 and 6.6e-6; what remains is the float position (above).
TEST(Interpolation, ShadingAgreesWithDoubleEvaluation) {
  std::string table;
  for (const auto& [name, shape] : kPlanes) {
    SCOPED_TRACE(name);
    const Scene scene = sceneFromText(planeScene(shape));
    RenderOptions doubleOptions;
    doubleOptions.doubleShading = true;
    const Film f = renderScene(scene).film, d = renderScene(scene, doubleOptions).film;
    double brightest = 0.0;
    for (const Rgb& c : d.color) brightest = std::max({brightest, double(c.x), double(c.y), double(c.z)});
    std::vector<double> errors;
    for (size_t i = 0; i < f.color.size(); ++i)
      for (int c = 0; c < 3; ++c)
        if (double(d.color[i][c]) > 1e-3 * brightest) errors.push_back(std::abs(double(f.color[i][c]) - d.color[i][c]) / d.color[i][c]);
    const ErrorStats e = stats(std::move(errors));
    ASSERT_GT(e.count, 10000u);
    EXPECT_LE(e.median, 1e-5) << "median relative shading error";
    EXPECT_LE(e.p99, 1e-4) << "p99 relative shading error";
    table += fmt::format("{}: median {:.3g}, p99 {:.3g} over {} values; ", name, e.median, e.p99, e.count);
  }
  RecordProperty("shading_error", table);
  std::cout << table << "\n";
}
