// Area lights and soft shadows (R10 item 3, docs/SOFT_SHADOWS.md). The analytic case: a disk
// light of radius R facing down at height h over a floor, and an opaque half-plane x < 0 at
// height h/2. A floor point at x sees the light through the half-plane's edge where the light's
// own x ≥ −x, so V(x) is the fraction of the disk on that side of a chord:
//   V(x) = (R²·acos(d/R) − d·√(R² − d²)) / (πR²),  d = −x clamped to [−R, R].
// Shadowed over unshadowed renders of the floor, seen straight down, give V per pixel.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>

#include "test_helpers.h"

using namespace glint;
using namespace glint::test;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadius = 0.5, kHeight = 4.0;
constexpr int kSide = 128;           // film pixels; the orthographic view is 2 units wide
constexpr double kViewWidth = 2.0;

double analyticV(double x) {
  const double d = std::clamp(-x, -kRadius, kRadius);
  return (kRadius * kRadius * std::acos(d / kRadius) - d * std::sqrt(kRadius * kRadius - d * d)) / (kPi * kRadius * kRadius);
}

std::string halfPlaneScene(const std::string& shadow, int samples, int seed = 0) {
  return fmt::format(R"({{"glint": 1, "film": {{"width": {0}, "height": {0}, "pixel_type": "float"}},
    "camera": {{"type": "orthographic", "height": {1}, "near": 0.1, "far": 20, "look_at": {{"eye": [0, 1, 0], "target": [0, 0, 0], "up": [0, 0, -1]}}}},
    "materials": {{"m": {{"diffuse": 0.8, "specular": 0, "ambient": 0}}}},
    "objects": [{{"name": "floor", "shape": {{"type": "plane", "size": 12}}, "material": "m"}},
                {{"name": "plate", "shape": {{"type": "box", "size": [6, 0.001, 6]}}, "material": "m", "transform": {{"translate": [-3, {2}, 0]}}}}],
    "lights": [{{"name": "key", "type": "spot", "position": [0, {3}, 0], "direction": [0, -1, 0], "cutoff": 80,
                 "area": {{"shape": "disk", "radius": {4}, "samples": {5}, "seed": {6}}}, "shadow": {7}}}]}})",
                     kSide, kViewWidth, kHeight / 2.0, kHeight, kRadius, samples, seed, shadow);
}

// V along the film's middle rows (the plate's edge runs along the film's columns; film x is
// world x): mean over 8 rows per column. The camera looks down from y = 1, under the plate.
std::vector<double> profile(const Film& shadowed, const Film& unshadowed) {
  std::vector<double> v(kSide, 0.0);
  for (int px = 0; px < kSide; ++px) {
    double s = 0.0;
    for (int py = kSide / 2 - 4; py < kSide / 2 + 4; ++py) {
      const size_t i = size_t(py) * kSide + size_t(px);
      s += unshadowed.color[i].x > 0.0f ? shadowed.color[i].x / unshadowed.color[i].x : 0.0;
    }
    v[size_t(px)] = s / 8.0;
  }
  return v;
}

double worldX(int px) { return (double(px) + 0.5) / kSide * kViewWidth - 0.5 * kViewWidth; }

struct ProfileError {
  double meanAbs = 0.0, maxAbs = 0.0;
};
ProfileError errorAgainstAnalytic(const std::vector<double>& v) {
  ProfileError e;
  for (int px = 0; px < kSide; ++px) {
    const double d = std::abs(v[size_t(px)] - analyticV(worldX(px)));
    e.meanAbs += d / kSide;
    e.maxAbs = std::max(e.maxAbs, d);
  }
  return e;
}

const Film& unshadowedFloor() {
  static const Film film = renderScene(sceneFromText(halfPlaneScene(R"("none")", 1))).film;
  return film;
}

}  // namespace

// The reference: stratified rays converge to the analytic V, the error falls with N, and two
// seeds give independent estimates that agree to about the error.
TEST(SoftShadows, RayTracedVisibilityConvergesToTheAnalyticFraction) {
  double previous = 1.0;
  for (int n : {2, 4, 16}) {
    SCOPED_TRACE(fmt::format("{}² rays", n));
    const auto v = profile(renderScene(sceneFromText(halfPlaneScene(R"("raytraced")", n))).film, unshadowedFloor());
    const ProfileError e = errorAgainstAnalytic(v);
    EXPECT_LT(e.meanAbs, previous) << "the error must fall as the strata refine";
    previous = e.meanAbs;
    if (n == 16) {
      EXPECT_LT(e.meanAbs, 2e-3);
      EXPECT_LT(e.maxAbs, 1e-2);
    }
  }
  // The umbra and the fully lit side are exact.
  const auto v = profile(renderScene(sceneFromText(halfPlaneScene(R"("raytraced")", 4))).film, unshadowedFloor());
  EXPECT_EQ(v[2], 0.0);
  EXPECT_EQ(v[kSide - 3], 1.0);
  // A second seed: different jitter, the same V to within the estimate's own error.
  const auto a = profile(renderScene(sceneFromText(halfPlaneScene(R"("raytraced")", 8, 0))).film, unshadowedFloor());
  const auto b = profile(renderScene(sceneFromText(halfPlaneScene(R"("raytraced")", 8, 1))).film, unshadowedFloor());
  double differ = 0.0, most = 0.0;
  for (int px = 0; px < kSide; ++px) {
    differ += std::abs(a[size_t(px)] - b[size_t(px)]) / kSide;
    most = std::max(most, std::abs(a[size_t(px)] - b[size_t(px)]));
  }
  EXPECT_GT(most, 0.0) << "the seeds must give independent jitter";
  EXPECT_LT(differ, 1e-2);
}

// The approximations on the analytic case. The blocker lies halfway to the light, where
// the light-sized kernel is exactly the penumbra: every technique should follow V closely; the
// hard shadow map (no penumbra) is the bound they must beat.
TEST(SoftShadows, ApproximationsFollowTheAnalyticPenumbra) {
  const ProfileError hard = errorAgainstAnalytic(
      profile(renderScene(sceneFromText(halfPlaneScene(R"({"technique": "shadowmap", "resolution": 1024})", 1))).film, unshadowedFloor()));
  struct Case {
    const char* shadow;
    double meanAbs;  // tolerance: what each technique's kernel shape and tap count allow
  };
  for (const Case& c : {Case{R"({"technique": "shadowmap", "resolution": 1024, "pcf": "light", "filter_taps": 8})", 0.03},
                        Case{R"({"technique": "pcss", "resolution": 1024, "filter_taps": 8})", 0.03},
                        Case{R"({"technique": "vsm", "resolution": 1024})", 0.04}}) {
    SCOPED_TRACE(c.shadow);
    const auto v = profile(renderScene(sceneFromText(halfPlaneScene(c.shadow, 1))).film, unshadowedFloor());
    const ProfileError e = errorAgainstAnalytic(v);
    EXPECT_LT(e.meanAbs, c.meanAbs) << "hard shadow map: " << hard.meanAbs;
    EXPECT_LT(e.meanAbs, 0.5 * hard.meanAbs);
    // The penumbra runs the right way: dark under the plate, lit beyond it.
    EXPECT_LT(v[4], 0.05);
    EXPECT_GT(v[kSide - 5], 0.95);
  }
}

// A lit plane stays lit under every soft lookup, at any incidence (each tap compares the
// receiver's own plane along its ray), for a spot and a point light.
TEST(SoftShadows, LitPlanesStayLit) {
  for (const std::string type : {"spot", "point"}) {
    for (double incidence : {0.0, 40.0, 70.0}) {
      const std::string light = type == "spot" ? R"("position": [0, 4, 0], "direction": [0, -1, 0], "cutoff": 60)" : R"("position": [0, 4, 0])";
      auto scene = [&](const std::string& shadow) {
        return fmt::format(R"({{"glint": 1, "film": {{"width": 64, "height": 64, "pixel_type": "float"}},
          "camera": {{"look_at": {{"eye": [0.3, 3.2, 1.6], "target": [0, 0, 0]}}, "fov": 60}},
          "materials": {{"m": {{"diffuse": 0.8, "specular": 0, "ambient": 0}}}},
          "objects": [{{"shape": {{"type": "plane", "size": 6}}, "material": "m", "transform": {{"rotate": {{"axis": [1, 0, 0], "degrees": {}}}}}}}],
          "lights": [{{"type": "{}", {}, "area": {{"shape": "sphere", "radius": 0.3}}, "shadow": {}}}]}})",
                           incidence, type, light, shadow);
      };
      const Film ref = renderScene(sceneFromText(scene(R"("none")"))).film;
      for (const char* shadow : {R"({"technique": "shadowmap", "resolution": 512, "pcf": "light"})", R"({"technique": "pcss", "resolution": 512})",
                                 R"({"technique": "vsm", "resolution": 512})"}) {
        SCOPED_TRACE(fmt::format("{} light, incidence {}°, {}", type, incidence, shadow));
        const Film f = renderScene(sceneFromText(scene(shadow))).film;
        size_t darker = 0, lit = 0;
        for (size_t i = 0; i < ref.color.size(); ++i) {
          if (!(ref.color[i].x > 0.0f)) continue;
          ++lit;
          darker += (ref.color[i].x - f.color[i].x) / ref.color[i].x > 1e-3f;
        }
        EXPECT_GT(lit, 500u);
        EXPECT_EQ(darker, 0u) << "of " << lit << " lit pixels";
      }
    }
  }
}

TEST(SoftShadows, ParserNamesWhatIsMissing) {
  auto error = [](const std::string& light) {
    try {
      sceneFromText(R"({"glint": 1, "objects": [{"shape": {"type": "sphere"}}], "lights": [)" + light + "]}");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error(R"({"type": "spot", "shadow": {"technique": "pcss"}})").find("no \"area\""), std::string::npos);
  EXPECT_NE(error(R"({"type": "point", "shadow": {"technique": "shadowmap", "pcf": "light"}})").find("has none"), std::string::npos);
  EXPECT_NE(error(R"({"type": "point", "area": {"shape": "rect", "width": 1}})").find("height"), std::string::npos);
  EXPECT_NE(error(R"({"type": "directional", "area": {"shape": "disk", "radius": 1}})").find("area"), std::string::npos);
  EXPECT_NE(error(R"({"type": "point", "area": {"shape": "disk", "radius": 0}})").find("radius"), std::string::npos);
  EXPECT_NE(error(R"({"type": "point", "area": {"shape": "cone", "radius": 1}})").find("valid: disk, rect, sphere"), std::string::npos);
  EXPECT_EQ(error(R"({"type": "point", "area": {"shape": "disk", "radius": 1}, "shadow": {"technique": "vsm"}})"), "no error");
}

// Stencil volumes cannot soften: the plan says so, and the shadow stays hard.
TEST(SoftShadows, StencilSaysItsShadowsStayHard) {
  const Scene s = sceneFromText(halfPlaneScene(R"({"technique": "stencil"})", 4));
  const RenderPlan plan = makeRenderPlan(s);
  bool said = false;
  for (const PlannedPass& p : plan.passes) said |= p.name == "shadow.stencil" && p.reason.find("stay hard") != std::string::npos;
  EXPECT_TRUE(said);
}

// A light far larger than anything (radius 1e30, the schema's largest): kernels and search
// regions are capped at the map, so no lookup converts an out-of-range float to an int
// (undefined behaviour, which UBSan reports), and every pixel is finite.
TEST(SoftShadows, HugeLightsStayFinite) {
  for (const char* shadow : {R"({"technique": "pcss", "resolution": 256})", R"({"technique": "vsm", "resolution": 256})",
                             R"({"technique": "shadowmap", "resolution": 256, "pcf": "light"})"}) {
    SCOPED_TRACE(shadow);
    Scene s = sceneFromText(halfPlaneScene(shadow, 1));
    s.lights[0].area.radius = 1e30f;
    const Film f = renderScene(s).film;
    for (const Rgb& c : f.color) ASSERT_TRUE(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z));
  }
}
