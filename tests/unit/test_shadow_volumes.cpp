// Stencil shadow volumes and projective planar shadows against ray-traced shadows: agreement
// except at boundary pixels, z-pass vs z-fail with the camera inside a volume, wrapping counters,
// open meshes, planar shadows' stencil (no double-darkening, nothing off the receiver) and their
// degenerate configurations.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "raster/projective_shadow.h"
#include "raster/shadow_volume.h"
#include "scene/builtin_shapes.h"
#include "test_helpers.h"

using namespace glint;
using namespace glint::test;

namespace {

Film render(const Scene& s) { return renderScene(s).film; }
Film renderReference(Scene s) {
  s.render.reference = true;
  return renderScene(s).film;
}

// Where the light is blocked: darker than the unshadowed render.
std::vector<char> shadowedPixels(const Film& f, const Film& unshadowed) {
  std::vector<char> out(f.color.size());
  for (size_t i = 0; i < f.color.size(); ++i) out[i] = f.color[i].x + f.color[i].y + f.color[i].z < unshadowed.color[i].x + unshadowed.color[i].y + unshadowed.color[i].z - 0.01f;
  return out;
}

struct Agreement {
  size_t shadowed = 0;      // pixels the reference shadows
  size_t disagree = 0;      // pixels where the technique decides otherwise
  size_t offBoundary = 0;   // of those, pixels whose 3×3 neighbourhood in the reference is all lit or all shadowed
  size_t boundary = 0;      // pixels on the reference's shadow boundary (mixed 3×3 neighbourhood)
  std::string where;        // the first off-boundary pixels, for the failure message
};

// Pixel-for-pixel shadow agreement; a disagreement is excused only on the reference's shadow
// boundary (a pixel centre that the two methods place on either side of the same edge).
Agreement agreement(const Film& test, const Film& reference, const Film& unshadowed, const std::vector<char>* mask = nullptr) {
  const std::vector<char> a = shadowedPixels(test, unshadowed), r = shadowedPixels(reference, unshadowed);
  Agreement g;
  const int w = test.width, h = test.height;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      if (mask && !(*mask)[i]) continue;
      g.shadowed += r[i];
      bool lit = false, dark = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = std::clamp(x + dx, 0, w - 1), yy = std::clamp(y + dy, 0, h - 1);
          (r[size_t(yy) * w + xx] ? dark : lit) = true;
        }
      g.boundary += lit && dark;
      if (a[i] == r[i]) continue;
      ++g.disagree;
      if (!(lit && dark) && g.where.size() < 200) g.where += fmt::format(" ({}, {})", x, y);
      g.offBoundary += !(lit && dark);
    }
  return g;
}

std::string only(const std::string& light, const std::string& technique) { return fmt::format("lights.{}.shadow={}", light, technique); }

}  // namespace

// On closed meshes (sphere, torus, box) the stencil count equals the ray-traced shadow at every
// pixel but a few on the shadow boundary, for point, spot and directional lights, z-pass and z-fail.
TEST(StencilShadow, EqualsRayTracedExceptOnBoundaryPixels) {
  for (const char* light : {"spot", "bulb", "sun"})
    for (const char* mode : {"zpass", "zfail"}) {
      SCOPED_TRACE(fmt::format("{} {}", light, mode));
      std::vector<std::string> d;
      for (const char* other : {"spot", "bulb", "sun"})
        if (std::string(other) != light) d.push_back(only(other, "none"));
      ParseOptions o;
      for (const auto& s : d) o.overrides.push_back(parseOverride(s));
      o.overrides.push_back(parseOverride(only(light, fmt::format(R"({{"technique":"stencil","mode":"{}"}})", mode))));
      Scene s = loadScene(sourcePath("scenes/shadows-stencil.json"), o);
      Scene none = s;
      for (Light& l : none.lights) l.shadow = ShadowTechnique::None;
      const Agreement g = agreement(render(s), renderReference(s), render(none));
      EXPECT_GT(g.shadowed, 1000u);
      // The two may differ only where depths nearly tie: a volume side leaves the surface at the
      // light's silhouette, so next to it the side and the surface have almost the same depth (one
      // pixel on the torus in 49 152 for the spot light, none for the others). Before volume
      // depths stopped being clamped at the far plane, 1–3 % of the boundary pixels flipped.
      EXPECT_LE(g.offBoundary, 2u) << g.where;
      EXPECT_LE(g.disagree, 2u) << g.disagree << " of " << g.boundary << " boundary pixels";
      if (g.disagree > 2) {
        writeFailureImages(fmt::format("stencil-{}-{}", light, mode), filmImage(render(s), false), filmImage(renderReference(s), false));
      }
      RecordProperty(fmt::format("disagree_{}_{}", light, mode), fmt::format("{} of {} boundary pixels ({} shadowed), {} off the boundary:{}", g.disagree, g.boundary, g.shadowed, g.offBoundary, g.where));
    }
}

namespace {
// The camera under a wide plate that shadows it: it sits inside the plate's shadow volume.
const char* kCameraInShadow = R"({"glint": 1, "film": {"width": 96, "height": 72},
  "camera": {"fov": 60, "look_at": {"eye": [0, 1, 2], "target": [0, 0, -1]}},
  "materials": {"m": {"ambient": 0.1, "diffuse": 0.9}},
  "objects": [{"shape": {"type": "box", "size": [3, 0.1, 3]}, "material": "m", "transform": {"translate": [0, 2.5, 1.5]}},
              {"shape": {"type": "sphere", "tessellation": 24}, "material": "m", "transform": {"translate": [0, 0.5, -1.5]}},
              {"shape": {"type": "plane", "size": 12}, "material": "m"}],
  "lights": [{"type": "point", "position": [0, 5, 2.5], "shadow": "stencil"}]})";
}  // namespace

// Each stencil pass's stated reason gets its own light's per-frame summary, and only that one,
// even when one light's name begins with the other's ("key" and "key b").
TEST(StencilShadow, PassReasonsNameTheirOwnLightsChoice) {
  Scene s = sceneFromText(kCameraInShadow, {R"(lights=[{"name": "key", "type": "point", "position": [0, 5, 2.5], "shadow": "stencil"},
                                                       {"name": "key b", "type": "point", "position": [0, 5, -6], "shadow": "stencil"}])"});
  RenderResult r = renderScene(s);
  std::string reasons;
  int passes = 0;
  for (const PlannedPass& p : r.stats.passes) {
    if (p.name != "shadow.stencil") continue;
    ++passes;
    reasons += p.reason + "\n";
    size_t summaries = 0;  // each begins ": z-pass: …" or ": z-fail: …"
    for (size_t at = p.reason.find(": z-"); at != std::string::npos; at = p.reason.find(": z-", at + 1)) ++summaries;
    EXPECT_EQ(summaries, 1u) << p.reason;
  }
  EXPECT_EQ(passes, 2) << reasons;
}

// The camera inside a volume: z-fail (chosen automatically) is right, z-pass is detectably wrong.
TEST(StencilShadow, CameraInsideAVolumeNeedsZFail) {
  Scene s = sceneFromText(kCameraInShadow);
  RenderResult autoMode = renderScene(s);
  bool choseZFail = false;
  for (const PlannedPass& p : autoMode.stats.passes) choseZFail |= p.name == "shadow.stencil" && p.reason.find("z-fail: the camera may be inside") != std::string::npos;
  EXPECT_TRUE(choseZFail);
  Scene none = sceneFromText(kCameraInShadow, {"lights[0].shadow=none"});
  const Film unshadowed = render(none), reference = renderReference(s);
  const Agreement zfail = agreement(autoMode.film, reference, unshadowed);
  EXPECT_GT(zfail.shadowed, 500u);
  EXPECT_EQ(zfail.offBoundary, 0u) << zfail.where;
  EXPECT_LT(double(zfail.disagree), 0.01 * double(zfail.shadowed));
  const Agreement zpass = agreement(render(sceneFromText(kCameraInShadow, {R"(lights[0].shadow={"technique":"stencil","mode":"zpass"})"})), reference, unshadowed);
  EXPECT_GT(double(zpass.disagree), 0.2 * double(unshadowed.color.size())) << "z-pass should miscount with the camera in a volume";
}

namespace {
// `count` thin plates stacked above the floor under a light straight above: the floor under them
// lies in `count` volumes at once.
std::string stackedPlates(int count, int bits) {
  std::string objects;
  for (int i = 0; i < count; ++i)
    objects += fmt::format(R"({{"shape": "plate", "material": "m", "transform": {{"translate": [0, {}, 0]}}}},)", 1.0 + 0.001 * i);
  return fmt::format(R"({{"glint": 1, "film": {{"width": 64, "height": 64}},
    "camera": {{"fov": 40, "look_at": {{"eye": [0, 6, 3], "target": [0, 0, 0]}}}},
    "materials": {{"m": {{"ambient": 0.1, "diffuse": 0.9}}}},
    "shapes": {{"plate": {{"type": "box", "size": [0.6, 0.0005, 0.6]}}}},
    "objects": [{} {{"shape": {{"type": "plane", "size": 6}}, "material": "m"}}],
    "lights": [{{"type": "directional", "direction": [0.6, -1, 0], "shadow": {{"technique": "stencil", "mode": "zpass", "stencil_bits": {}}}}}]}})",
                     objects, bits);
}
// Pixels where the stencil render and the ray-traced one disagree.
size_t litFloorPixelsUnderStack(const Film& f, const Film& reference) {
  size_t n = 0;
  for (size_t i = 0; i < f.color.size(); ++i) n += std::abs(f.color[i].x - reference.color[i].x) > 0.05f;
  return n;
}
}  // namespace

// More than 255 overlapping volumes: 32-bit wrapping counters count right; 8 bits wrap at 256 (the
// floor under exactly 256 plates comes out lit) but still count 300 right (300 mod 256 ≠ 0).
TEST(StencilShadow, WrappingCountersCountPast255) {
  for (auto [count, bits, expectRight] : {std::tuple{300, 32, true}, std::tuple{256, 32, true}, std::tuple{300, 8, true}, std::tuple{256, 8, false}}) {
    SCOPED_TRACE(fmt::format("{} volumes, {}-bit stencil", count, bits));
    Scene s = sceneFromText(stackedPlates(count, bits));
    const Film f = render(s), ref = renderReference(s);
    const size_t wrong = litFloorPixelsUnderStack(f, ref);
    if (expectRight) EXPECT_LT(wrong, 20u);
    else EXPECT_GT(wrong, 30u);
  }
}

// A mesh that is not closed (a single plate of two triangles, both orientations of the light) is
// reported, and every triangle still casts its shadow, as ray tracing sees it.
TEST(StencilShadow, OpenMeshesAreReportedAndStillShadow) {
  // Light above the plate (its shadow on the floor) and below it (its shadow on the ceiling).
  for (const char* lightY : {"1.8", "0.4"}) {
    SCOPED_TRACE(lightY);
    const std::string text = fmt::format(R"({{"glint": 1, "film": {{"width": 80, "height": 60}},
      "camera": {{"fov": 60, "look_at": {{"eye": [0, 1, 4], "target": [0, 1, 0]}}}},
      "materials": {{"m": {{"ambient": 0.1, "diffuse": 0.9, "two_sided": true}}}},
      "objects": [{{"shape": {{"type": "plane", "size": 0.8}}, "material": "m", "transform": {{"translate": [0, 1, 0]}}}},
                  {{"shape": {{"type": "box", "size": [8, 0.1, 8]}}, "material": "m", "transform": {{"translate": [0, -0.05, 0]}}}},
                  {{"shape": {{"type": "box", "size": [8, 0.1, 8]}}, "material": "m", "transform": {{"translate": [0, 2.05, 0]}}}}],
      "lights": [{{"type": "point", "position": [0.3, {}, -0.5], "shadow": "stencil"}}]}})", lightY);
    Scene s = sceneFromText(text);
    RenderResult r = renderScene(s);
    bool reported = false;
    for (const PlannedPass& p : r.stats.passes) reported |= p.reason.find("not closed") != std::string::npos;
    EXPECT_TRUE(reported);
    Scene none = sceneFromText(text, {"lights[0].shadow=none"});
    const Agreement g = agreement(r.film, renderReference(s), render(none));
    EXPECT_GT(g.shadowed, 100u);
    EXPECT_EQ(g.offBoundary, 0u) << g.where;
  }
}

// A point light inside a closed box lights nothing outside it, with stencil volumes as with rays.
TEST(StencilShadow, LightInsideAClosedOccluderLightsNothingOutside) {
  const std::string text = R"({"glint": 1, "film": {"width": 96, "height": 72},
    "camera": {"fov": 50, "look_at": {"eye": [0, 4, 6], "target": [0, 0, 0]}},
    "materials": {"m": {"ambient": 0, "diffuse": 1}},
    "objects": [{"shape": {"type": "box", "size": 1}, "material": "m", "transform": {"translate": [0, 1, 0]}},
                {"shape": {"type": "plane", "size": 10}, "material": "m"}],
    "lights": [{"type": "point", "position": [0, 1, 0], "shadow": "stencil"}]})";
  Film f = renderScene(sceneFromText(text)).film;
  float brightest = 0.0f;
  for (const Rgb& c : f.color) brightest = std::max(brightest, c.x);
  EXPECT_EQ(brightest, 0.0f);
}

TEST(StencilShadow, MeshAdjacencyFindsClosedAndOpenMeshes) {
  EXPECT_TRUE(meshAdjacency(makeSphere(1.0f, 24)).closed);
  EXPECT_TRUE(meshAdjacency(makeBox(Vec3(1.0f))).closed);
  EXPECT_TRUE(meshAdjacency(makeTorus(1.0f, 0.3f, 32)).closed);
  MeshAdjacency plane = meshAdjacency(makePlane(1.0f, 1.0f, 2));
  EXPECT_FALSE(plane.closed);
  EXPECT_EQ(plane.openEdges, 8u);  // the border of a 2×2 grid
}

// --- Projective planar shadows --------------------------------------------------------------

TEST(ProjectiveShadow, MatrixFlattensAlongTheLightRays) {
  const DVec4 plane(0, 1, 0, 0.5);  // y = −0.5
  for (const DVec4& light : {DVec4(1, 4, 2, 1), DVec4(0.3, 1, -0.2, 0)}) {
    const DMat4 m = shadowProjectionMatrix(light, plane);
    const DVec4 v(0.2, 1.0, -0.7, 1.0);
    const DVec4 h = m * v;
    const DVec3 p = DVec3(h) / h.w;
    EXPECT_NEAR(glm::dot(DVec3(plane), p) + plane.w, 0.0, 1e-12);  // on the plane
    // On the line from the light through v.
    const DVec3 toV = DVec3(v) - (light.w != 0.0 ? DVec3(light) : DVec3(v) + DVec3(light));
    const DVec3 toP = p - DVec3(v);
    EXPECT_NEAR(glm::length(glm::cross(toV, toP)), 0.0, 1e-9);
    const DVec4 l = m * light;
    EXPECT_NEAR(glm::length(l), 0.0, 1e-12);  // the light itself maps to nothing
  }
}

namespace {
Scene projectiveScene(const std::vector<std::string>& defines) {
  ParseOptions o;
  for (const auto& d : defines) o.overrides.push_back(parseOverride(d));
  return loadScene(sourcePath("scenes/shadows-projective.json"), o);
}
std::vector<char> floorMask() {
  // The floor made unmistakable: an emission no other surface has.
  Film marked = render(projectiveScene({"materials.ground.emission=[0,0,1000]"}));
  std::vector<char> m(marked.color.size());
  for (size_t i = 0; i < m.size(); ++i) m[i] = marked.color[i].z > 500.0f;
  return m;
}
}  // namespace

// On the receiver, overlapping shadows of the sphere, the torus and the box darken once and
// match the ray-traced ones (which cannot double-darken); off the receiver nothing changes.
TEST(ProjectiveShadow, OnTheReceiverMatchesRayTracedAndNothingSpillsOff) {
  const std::vector<char> onFloor = floorMask();
  for (const char* light : {"bulb", "sun"}) {
    SCOPED_TRACE(light);
    const std::string other = std::string(light) == "bulb" ? "sun" : "bulb";
    Scene s = projectiveScene({only(other, "none")});
    Scene none = projectiveScene({only(other, "none"), only(light, "none")});
    const Film f = render(s), unshadowed = render(none);
    const Agreement g = agreement(f, renderReference(s), unshadowed, &onFloor);
    EXPECT_GT(g.shadowed, 500u);
    EXPECT_EQ(g.offBoundary, 0u) << g.where;
    EXPECT_LT(double(g.disagree), 0.02 * double(g.shadowed));
    size_t changedOff = 0;
    for (size_t i = 0; i < f.color.size(); ++i) changedOff += !onFloor[i] && glm::length(f.color[i] - unshadowed.color[i]) > 1e-6f;
    EXPECT_EQ(changedOff, 0u);
  }
}

// Degenerate configurations draw nothing rather than anti-shadows: the light in the receiver's
// plane, an occluder below the plane, an occluder beyond the light.
TEST(ProjectiveShadow, DegenerateConfigurationsAreSkipped) {
  const std::string base = R"({"glint": 1, "film": {"width": 80, "height": 60},
    "camera": {"fov": 50, "look_at": {"eye": [0, 5, 6], "target": [0, 0, 0]}},
    "materials": {"m": {"ambient": 0.1, "diffuse": 0.9}},
    "objects": [{"name": "floor", "shape": {"type": "plane", "size": 8}, "material": "m"},
                {"name": "box", "shape": {"type": "box", "size": 0.8}, "material": "m", "transform": {"translate": [0.5, 1, 0]}}],
    "lights": [{"type": "point", "position": [-1, 3, 0.5], "shadow": {"technique": "projective", "receiver": "floor"}}]})";
  struct Case {
    const char* what;
    std::vector<std::string> defines;
  };
  for (const Case& c : {Case{"light in the plane", {"lights[0].position=[-3,0,0.5]"}},
                        Case{"occluder below the plane", {"objects.box.transform={\"translate\":[0.5,-1,0]}"}},
                        Case{"occluder beyond the light", {"objects.box.transform={\"translate\":[-1,5,0.5]}"}}}) {
    SCOPED_TRACE(c.what);
    Scene s = sceneFromText(base, c.defines);
    std::vector<std::string> noShadow = c.defines;
    noShadow.push_back("lights[0].shadow=none");
    const Film f = render(s), unshadowed = render(sceneFromText(base, noShadow));
    size_t changed = 0;
    for (size_t i = 0; i < f.color.size(); ++i) changed += glm::length(f.color[i] - unshadowed.color[i]) > 1e-6f;
    EXPECT_EQ(changed, 0u);
  }
  // And the ordinary configuration does shadow (the test above is not vacuous).
  const Film f = render(sceneFromText(base)), unshadowed = render(sceneFromText(base, {"lights[0].shadow=none"}));
  size_t darker = 0;
  for (size_t i = 0; i < f.color.size(); ++i) darker += f.color[i].x < unshadowed.color[i].x - 0.01f;
  EXPECT_GT(darker, 100u);
}

TEST(ProjectiveShadow, ReceiverMustBeAPlanarObject) {
  const std::string base = R"({"glint": 1, "objects": [{"name": "ball", "shape": {"type": "sphere"}}, {"name": "floor", "shape": {"type": "plane"}}],
    "lights": [{"type": "point", "position": [0, 3, 0], "shadow": {"technique": "projective", "receiver": RECEIVER}}]})";
  auto withReceiver = [&](const std::string& r) { std::string t = base; t.replace(t.find("RECEIVER"), 8, r); return t; };
  EXPECT_NO_THROW(sceneFromText(withReceiver("\"floor\"")));
  try {
    sceneFromText(withReceiver("\"ball\""));
    ADD_FAILURE() << "a sphere is not planar";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not planar"), std::string::npos) << e.what();
  }
  try {
    sceneFromText(withReceiver("\"flor\""));
    ADD_FAILURE() << "unknown receiver";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean \"floor\""), std::string::npos) << e.what();
  }
}

// Stencil and projective shadows are raster passes: no BVH, and their passes are in the plan.
TEST(ScreenShadows, PlanNeedsNoBvhAndNamesThePasses) {
  for (const char* scene : {"scenes/shadows-stencil.json", "scenes/shadows-projective.json"}) {
    SCOPED_TRACE(scene);
    Scene s = loadScene(sourcePath(scene), {});
    RenderPlan plan = makeRenderPlan(s);
    EXPECT_FALSE(plan.needsRayTracing);
    int passes = 0;
    for (const PlannedPass& p : plan.passes) passes += p.name == "shadow.stencil" || p.name == "shadow.projective";
    EXPECT_GE(passes, 2);
    RenderResult r = renderScene(s);
    EXPECT_FALSE(r.stats.embreeDeviceCreated);
    EXPECT_GT(r.stats.stencilFragments, 0u);
  }
}
