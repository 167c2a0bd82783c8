// PCF on lit receivers (R10): a plane lit at incidence 0–80° by a spot, a point and a directional
// light, with no occluder, is lit everywhere, so a shadow-mapped render must not be darker than
// the ray-traced one anywhere, whatever the kernel. Each PCF tap compares the receiver's plane
// along that tap's own ray with the depth stored there (shadow_map.cpp); an approximation of the
// plane's depth that is wrong off the map's axis (a slope measured along the axis, linear in the
// tap's offset) shadows the lit plane itself, in bands that widen with the kernel.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "test_helpers.h"

using namespace glint;
using namespace glint::test;

namespace {

// A plane through the origin whose normal is `incidence` degrees from the direction to the light,
// seen from beside the light. The light is 4 away, aimed at the origin.
std::string litPlane(const std::string& type, double incidence, const std::string& shadow) {
  const double a = incidence * 3.14159265358979323846 / 180.0;
  // The light along +Y; the plane tilted about X by the incidence angle.
  const std::string light = type == "directional" ? R"("direction": [0, -1, 0])"
                          : type == "spot"        ? R"("position": [0, 4, 0], "direction": [0, -1, 0], "cutoff": 60, "exponent": 0)"
                                                  : R"("position": [0, 4, 0])";
  return fmt::format(R"({{"glint": 1, "film": {{"width": 96, "height": 96, "pixel_type": "float"}},
    "camera": {{"look_at": {{"eye": [0.3, 3.2, 1.6], "target": [0, 0, 0]}}, "fov": 60}},
    "materials": {{"m": {{"diffuse": 0.8, "specular": 0, "ambient": 0}}}},
    "objects": [{{"shape": {{"type": "plane", "size": 6}}, "material": "m", "transform": {{"rotate": {{"axis": [1, 0, 0], "degrees": {}}}}}}}],
    "lights": [{{"type": "{}", {}, "shadow": {}}}]}})",
                     incidence, type, light, shadow);
  (void)a;
}

}  // namespace

TEST(PcfAcne, LitPlanesStayLitAtEveryIncidenceAndKernel) {
  // ε: the darkening a pixel may show against the reference (relative). Rays and maps agree to
  // float rounding on a lit plane; 1e-3 leaves room for that and nothing else.
  constexpr double kEps = 1e-3;
  int cases = 0;
  for (const std::string type : {"spot", "point", "directional"}) {
    for (double incidence : {0.0, 20.0, 40.0, 60.0, 70.0, 80.0}) {
      const Film ref = renderScene(sceneFromText(litPlane(type, incidence, R"("raytraced")"))).film;
      for (int pcf : {1, 3, 5, 9}) {
        SCOPED_TRACE(fmt::format("{} light, incidence {}°, pcf {}", type, incidence, pcf));
        const Film map = renderScene(sceneFromText(litPlane(type, incidence, fmt::format(R"({{"technique": "shadowmap", "resolution": 512, "pcf": {}}})", pcf)))).film;
        size_t darker = 0, lit = 0;
        float worst = 0.0f;
        for (size_t i = 0; i < ref.color.size(); ++i) {
          const float r = ref.color[i].x, m = map.color[i].x;
          if (!(r > 0.0f)) continue;
          ++lit;
          const float d = (r - m) / r;
          if (d > kEps) ++darker;
          worst = std::max(worst, d);
        }
        EXPECT_GT(lit, 1000u);
        EXPECT_EQ(darker, 0u) << lit << " lit pixels, worst relative darkening " << worst;
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 72);
}
