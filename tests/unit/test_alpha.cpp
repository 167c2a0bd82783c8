// Alpha-masked surfaces (R8): every pass that sees the surface cuts the same holes — the raster
// visibility pass and camera rays (the background shows through on both), shadow maps and shadow
// rays (light passes through on both), and glTF's alphaMode/alphaCutoff map onto it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "plan/render_plan.h"
#include "technique/registry.h"
#include "scene/alpha_mask.h"
#include "test_helpers.h"

namespace fs = std::filesystem;
using namespace glint;
using namespace glint::test;

namespace {

// A quad in z = 0 with an 8 × 8 checker alpha (cells of 0 and 1, read nearest: no texel is
// fractional), in front of a grey wall, seen head-on.
std::string fenceScene(const std::string& primary, const std::string& extra = "") {
  return R"({"glint": 1, "film": {"width": 64, "height": 64, "pixel_type": "float", "background": [0, 0, 1]},
    "camera": {"look_at": {"eye": [0, 0, 4], "target": [0, 0, 0]}, "fov": 30},
    "render": {"primary": ")" + primary + R"("},
    "textures": {"holes": {"type": "checker", "resolution": 64, "squares": 8, "colors": [[1, 1, 1], [0, 0, 0]]}},
    "materials": {"fence": {"ambient": [1, 0, 0], "diffuse": 0, "two_sided": true, "alpha_mode": "mask",
                            "alpha": {"texture": "holes", "filter": "nearest"}, "alpha_cutoff": 0.5}},
    "objects": [{"shape": {"type": "mesh", "positions": [-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0], "uvs": [0, 1, 1, 1, 1, 0, 0, 0],
                           "indices": [0, 1, 2, 0, 2, 3]}, "material": "fence"})" + extra + R"(],
    "lights": [{"type": "ambient", "intensity": 1}]})";
}

}  // namespace

// The checker's dark cells are cut out: those pixels show the background (blue), the others the
// fence (red), the same pixels whether the rasterizer or camera rays find the surface.
TEST(Alpha, CutOutsShowTheBackgroundOnRasterAndRays) {
  Scene raster = sceneFromText(fenceScene("raster"));
  Scene rays = sceneFromText(fenceScene("raytraced"));
  const Film a = renderScene(raster).film, b = renderScene(rays).film;
  size_t fence = 0, holes = 0, differ = 0;
  for (size_t i = 0; i < a.color.size(); ++i) {
    fence += a.color[i] == Rgb(1, 0, 0);
    holes += a.color[i] == Rgb(0, 0, 1);
    differ += a.color[i] != b.color[i];
  }
  // The quad covers about 60 × 60 pixels: half of it fence, half holes, and the frame around it.
  EXPECT_GT(fence, 1500u);
  EXPECT_GT(holes, fence + 300u);
  EXPECT_EQ(differ, 0u);
  // An opaque fence hides the background everywhere it covers.
  Scene opaque = sceneFromText(fenceScene("raster"), {"materials.fence.alpha_mode=opaque"});
  size_t opaqueFence = 0;
  for (const Rgb& c : renderScene(opaque).film.color) opaqueFence += c == Rgb(1, 0, 0);
  EXPECT_GT(opaqueFence, fence + 300u);
}

// An alpha mask reads its map at the finest level (no derivatives), so a frame builds no pyramid
// for it, whatever filter it names, rasterized or ray-traced. The same
// texture read by the shading through the same filter gets its pyramid.
TEST(Alpha, MasksBuildNoPyramidForTheirMaps) {
  for (const char* primary : {"raster", "raytraced"}) {
    Scene s = sceneFromText(fenceScene(primary), {"materials.fence.alpha.filter=trilinear"});
    const Film f = renderScene(s).film;
    EXPECT_FALSE(s.textures[0].image->mipsBuilt()) << primary;
    size_t holes = 0;
    for (const Rgb& c : f.color) holes += c == Rgb(0, 0, 1);
    EXPECT_GT(holes, 1500u) << primary;  // the mask still cuts
  }
  Scene shaded = sceneFromText(fenceScene("raster"), {"materials.fence.alpha.filter=trilinear", R"(materials.fence.ambient={"texture": "holes", "filter": "trilinear"})"});
  (void)renderScene(shaded);
  EXPECT_TRUE(shaded.textures[0].image->mipsBuilt());
}

// The fence 2 above a floor, lit from above at 45°: its shadow falls beside it, where the camera
// looking down sees only the floor. Light passes through the cut-outs: the shadow map's pattern
// matches the shadow rays' (the reference) up to the map's resolution at the cells' edges; with the
// mask ignored the shadow is solid and the floor there far darker.
TEST(Alpha, ShadowsPassThroughCutOuts) {
  auto scene = [](const std::string& shadow, bool masked) {
    return R"({"glint": 1, "film": {"width": 96, "height": 96, "pixel_type": "float"},
      "camera": {"look_at": {"eye": [2, 6, 0.01], "target": [2, 0, 0]}, "fov": 40},
      "textures": {"holes": {"type": "checker", "resolution": 64, "squares": 4, "colors": [[1, 1, 1], [0, 0, 0]]}},
      "materials": {"fence": {"two_sided": true, "alpha_mode": ")" + std::string(masked ? "mask" : "opaque") +
           R"(", "alpha": {"texture": "holes", "filter": "nearest"}}, "floor": {"diffuse": 0.8, "ambient": 0}},
      "objects": [{"shape": {"type": "mesh", "positions": [-1, 2, -1, 1, 2, -1, 1, 2, 1, -1, 2, 1], "uvs": [0, 1, 1, 1, 1, 0, 0, 0],
                             "indices": [0, 1, 2, 0, 2, 3]}, "material": "fence"},
                  {"shape": {"type": "plane", "size": 12}, "material": "floor"}],
      "lights": [{"type": "directional", "direction": [1, -1, 0], "shadow": )" + shadow + "}]}";
  };
  auto shadowRegion = [](const Film& f) {  // the floor under the shadow, x ∈ [1.1, 2.9]
    double sum = 0.0;
    for (int y = 30; y < 66; ++y)
      for (int x = 30; x < 66; ++x) sum += f.color[f.index(x, y)].x;
    return sum;
  };
  const Film t = renderScene(sceneFromText(scene(R"("raytraced")", true))).film;
  const Film m = renderScene(sceneFromText(scene(R"({"technique": "shadowmap", "resolution": 2048})", true))).film;
  const Film o = renderScene(sceneFromText(scene(R"("raytraced")", false))).film;
  const Film om = renderScene(sceneFromText(scene(R"({"technique": "shadowmap", "resolution": 2048})", false))).film;
  size_t differ = 0;
  for (size_t i = 0; i < t.color.size(); ++i) differ += std::abs(t.color[i].x - m.color[i].x) > 0.05f;
  EXPECT_LT(differ, t.color.size() / 50) << "shadow map and rays disagree on " << differ << " pixels";
  EXPECT_GT(shadowRegion(t), 0.3 * 36 * 36 * 0.8 * 0.7071);  // about half the region lit through the holes
  EXPECT_LT(shadowRegion(o), 0.05 * shadowRegion(t));        // opaque: all shadowed
  EXPECT_LT(shadowRegion(om), 0.05 * shadowRegion(m));
}

// glTF: alphaMode MASK with its alphaCutoff, alpha = baseColorFactor.a (× the texture's); BLEND is
// drawn as MASK at 0.5 with a warning.
TEST(Alpha, GltfAlphaModesMapOntoTheMask) {
  const fs::path dir = outputPath("alpha-gltf");
  fs::create_directories(dir);
  for (const std::string mode : {"MASK", "BLEND", "OPAQUE"}) {
    SCOPED_TRACE(mode);
    std::ofstream(dir / "m.gltf") << R"({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
      "materials": [{"alphaMode": ")" + mode + R"(", "alphaCutoff": 0.3, "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.4]}}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}], "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}]})";
    Scene s = sceneFromText(R"({"glint": 1, "objects": [{"shape": {"type": "gltf", "file": ")" + (dir / "m.gltf").string() + R"("}}]})");
    const Material& m = s.materials[0];
    bool warned = false;
    for (const auto& w : s.warnings.messages) warned |= w.find("drawn as MASK") != std::string::npos;
    EXPECT_EQ(warned, mode == "BLEND");
    if (mode == "OPAQUE") {
      EXPECT_EQ(m.alphaMode, AlphaMode::Opaque);
      continue;
    }
    EXPECT_EQ(m.alphaMode, AlphaMode::Mask);
    EXPECT_FLOAT_EQ(m.alpha, 0.4f);
    EXPECT_FLOAT_EQ(m.alphaCutoff, mode == "MASK" ? 0.3f : 0.5f);
    const RenderPlan plan = makeRenderPlan(s);
    ASSERT_NE(plan.instanceAlphaMask[0], nullptr);
    EXPECT_EQ(plan.instanceAlphaMask[0]->keeps(0, Vec3(1.0f / 3.0f)), mode == "MASK");  // 0.4 ≥ 0.3 is kept; 0.4 < 0.5 is cut
  }
}
