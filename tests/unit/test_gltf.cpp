// glTF through tinygltf: real models render; malformed ones give a clear error or a
// documented repair, never a crash.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <fstream>

#include "scene/gltf_cache.h"
#include "scene/gltf_import.h"
#include "scene/json_source.h"
#include "scene/scene_parser.h"
#include "test_helpers.h"

namespace fs = std::filesystem;
using namespace glint;
using namespace glint::test;

namespace {
const std::string kAssimp = "/usr/share/assimp/models/glTF2/";

std::string sceneAround(const std::string& file) {
  return R"({"glint": 1, "film": {"width": 96, "height": 72},
    "camera": {"look_at": {"eye": [3, 2, 4], "target": [0, 0, 0]}, "near": 0.01, "far": 1000},
    "objects": [{"shape": {"type": "gltf", "file": ")" + file + R"("}}],
    "lights": [{"type": "ambient", "intensity": 0.5}, {"type": "directional", "direction": [-1, -1, -1]}]})";
}

void expectFinite(const Film& f) {
  for (const auto& c : f.color) ASSERT_TRUE(isFinite(c));
  EXPECT_EQ(f.nonFiniteRepaired, 0u);
}
}  // namespace

TEST(Gltf, AssimpTestModelsRender) {
  if (!fs::exists(kAssimp)) GTEST_SKIP() << "assimp-testmodels is not installed (" << kAssimp << ")";
  const char* models[] = {"BoxTextured-glTF/BoxTextured.gltf", "BoxTextured-glTF-Binary/BoxTextured.glb",
                          "BoxTextured-glTF-Embedded/BoxTextured.gltf", "2CylinderEngine-glTF-Binary/2CylinderEngine.glb",
                          "cameras/Cameras.gltf", "BoxTexcoords-glTF/boxTexcoords.gltf", "textureTransform/TextureTransformTest.gltf"};
  for (const char* m : models) {
    SCOPED_TRACE(m);
    Scene s = sceneFromText(sceneAround(kAssimp + m));
    ASSERT_GT(s.triangleCount(), 0u);
    RenderResult r = renderScene(s);
    expectFinite(r.film);
  }
}

TEST(Gltf, BoxTexturedFormsAgree) {
  // .gltf + .bin, .glb and data-URI embedded are the same model: identical renders. Debian's
  // copies differ in one thing: the .gltf's sampler wraps MIRRORED_REPEAT × CLAMP_TO_EDGE where
  // the other two REPEAT, which changes the filtered texels at the UV borders; so the three are
  // compared with the same (repeat) sampler.
  if (!fs::exists(kAssimp)) GTEST_SKIP() << "assimp-testmodels is not installed";
  auto render = [](const std::string& file) {
    Scene s = sceneFromText(sceneAround(kAssimp + file));
    EXPECT_EQ(s.textures.size(), 1u);
    for (Material& m : s.materials) {
      for (TextureBinding& b : m.maps) b.sampler.wrapU = b.sampler.wrapV = WrapMode::Repeat;
      for (TextureBinding* b : {&m.pbr.baseColor, &m.pbr.metallicRoughness, &m.pbr.occlusion}) b->sampler.wrapU = b->sampler.wrapV = WrapMode::Repeat;
    }
    return renderScene(s).film;
  };
  Film a = render("BoxTextured-glTF/BoxTextured.gltf");
  Film b = render("BoxTextured-glTF-Binary/BoxTextured.glb");
  Film c = render("BoxTextured-glTF-Embedded/BoxTextured.gltf");
  EXPECT_EQ(a.color, b.color);
  EXPECT_EQ(a.color, c.color);
  size_t covered = 0;
  for (const auto& px : a.color) covered += px != Rgb(0.0f);
  EXPECT_GT(covered, 300u);  // the box covers about 440 of 96×72 pixels
}

// Each malformed model: either an InputError naming the file, or a load whose repair is
// reported as a warning, and then a finite render.
TEST(Gltf, MalformedModelsFailCleanlyOrAreRepaired) {
  if (!fs::exists(kAssimp)) GTEST_SKIP() << "assimp-testmodels is not installed";
  struct Case { const char* file; bool error; const char* text; };
  const Case cases[] = {
      {"IndexOutOfRange/IndexOutOfRange.gltf", false, "index out of range dropped"},
      {"IndexOutOfRange/AllIndicesOutOfRange.gltf", false, "12 triangles with an index out of range dropped"},
      {"MissingBin/BoxTextured.gltf", true, "BoxTextured0.bin"},
      {"RecursiveNodes/RecursiveNodes.gltf", true, "cycle"},
      {"BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", false, "NaN/Inf vertex dropped"},
      {"BoxBadNormals-glTF-Binary/BoxBadNormals.glb", false, "normals recomputed"},
      {"SchemaFailures/sceneWrongType.gltf", true, "sceneWrongType.gltf"},
      {"TestNoRootNode/SceneWithoutNodes.gltf", false, ""},
      {"TestNoRootNode/NoScene.gltf", false, ""},
      {"IncorrectVertexArrays/Cube.gltf", false, ".primitives[0] skipped"},
      // Ill-typed optional properties (a number for a name, a string for a scale): tinygltf
      // ignores them and the defaults apply.
      {"wrongTypes/badNumber.gltf", false, ""},
      {"wrongTypes/badString.gltf", false, ""},
      {"wrongTypes/badArray.gltf", false, ""},
      {"wrongTypes/badObject.gltf", false, ""},
      {"wrongTypes/badUint.gltf", false, ""},
      {"wrongTypes/badExtension.gltf", false, ""},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    try {
      Scene s = sceneFromText(sceneAround(kAssimp + c.file));
      EXPECT_FALSE(c.error) << "expected an error";
      if (*c.text) {
        bool found = false;
        for (const auto& w : s.warnings.messages) found |= w.find(c.text) != std::string::npos;
        EXPECT_TRUE(found) << "no warning containing \"" << c.text << "\"";
      }
      expectFinite(renderScene(s).film);
    } catch (const InputError& e) {
      EXPECT_TRUE(c.error) << "unexpected error: " << e.what();
      EXPECT_NE(std::string(e.what()).find(c.text), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("objects[0].shape.file"), std::string::npos) << e.what();
    }
  }
}

TEST(Gltf, SharedDataModelsRender) {
  const std::string root = sourcePath("../shared/data/models");
  if (!fs::exists(root)) GTEST_SKIP() << "../shared/data is absent on this machine: skipping the shared models";
  int rendered = 0;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    auto ext = e.path().extension();
    if (ext != ".gltf" && ext != ".glb") continue;
    if (e.path().string().find("MetalRoughSpheres") != std::string::npos) continue;  // 1 M triangles: the benchmark's
    SCOPED_TRACE(e.path().string());
    Scene s = sceneFromText(sceneAround(e.path().string()));
    EXPECT_GT(s.triangleCount(), 0u);
    expectFinite(renderScene(s).film);
    ++rendered;
  }
  EXPECT_GT(rendered, 10);
}

TEST(Gltf, InstancesShareMeshes) {
  Scene s = loadScene(sourcePath("scenes/instancing.json"));
  // Three placements of Suzanne and three of the ball: 2 meshes for them, plus the plane.
  EXPECT_EQ(s.meshes.size(), 3u);
  EXPECT_EQ(s.instances.size(), 7u);
}

// The metallic-roughness mapping (scene/pbr_mapping.h) on constants: a dielectric keeps its base
// colour as diffuse and reflects 4 %, a metal has no diffuse term and reflects its base colour;
// the exponent is 2/α² − 2 (α = roughness²) and the specular colour carries the lobe's
// normalisation (s + 8)/8.
TEST(Gltf, MaterialMapping) {
  Material m = materialFromPbr("x", Rgb(0.8f, 0.4f, 0.2f), 0.0f, 0.5f, Rgb(0.0f), true);
  EXPECT_EQ(m.diffuse, Rgb(0.8f, 0.4f, 0.2f));
  EXPECT_NEAR(m.shininess, 2.0f / 0.0625f - 2.0f, 1e-3f);  // α = 0.25
  EXPECT_NEAR(m.specular.x, 0.04f * (30.0f + 8.0f) / 8.0f, 1e-6f);
  EXPECT_TRUE(m.twoSided);
  Material metal = materialFromPbr("y", Rgb(0.9f, 0.6f, 0.3f), 1.0f, 0.5f, Rgb(0.0f), false);
  EXPECT_EQ(metal.diffuse, Rgb(0.0f));
  EXPECT_NEAR(metal.specular.x / metal.specular.z, 3.0f, 1e-5f);  // tinted by the base colour
  EXPECT_NEAR(metal.specular.y, 0.6f * 38.0f / 8.0f, 1e-5f);
  Material mirror = materialFromPbr("z", Rgb(0.9f), 1.0f, 0.0f, Rgb(0.0f), false);
  EXPECT_EQ(mirror.shininess, 1.0e4f);  // roughness 0: a mirror, capped
  Material rough = materialFromPbr("w", Rgb(0.9f), 0.0f, 1.0f, Rgb(0.0f), false);
  EXPECT_EQ(rough.shininess, 1.0f);  // roughness 1: s = 0, raised to 1
}

// glTF textures: the same BoxTextured model as .gltf + PNG file, .glb (buffer-view image) and
// data-URI embedded decodes to the same texture, bound as the base colour of the metallic-roughness
// terms evaluated per point, and renders identically.
TEST(Gltf, TexturesFromFileBufferViewAndDataUriAgree) {
  const std::string root = sourcePath("../shared/data/models/BoxTextured");
  if (!fs::exists(root)) GTEST_SKIP() << "../shared/data is absent on this machine: skipping BoxTextured";
  std::vector<Film> films;
  for (const char* f : {"glTF/BoxTextured.gltf", "glTF-Binary/BoxTextured.glb", "glTF-Embedded/BoxTextured.gltf"}) {
    SCOPED_TRACE(f);
    Scene s = sceneFromText(sceneAround(root + "/" + f));
    ASSERT_EQ(s.textures.size(), 1u);
    const TextureImage& img = *s.textures[0].image;
    EXPECT_EQ(img.format(), TexelFormat::U8);
    EXPECT_EQ(img.colorSpace(), ColorSpace::Srgb);  // base colour: an 8-bit colour texture
    bool bound = false;
    for (const Material& m : s.materials) bound |= m.pbr.enabled && m.pbr.baseColor.bound();
    EXPECT_TRUE(bound);
    films.push_back(renderScene(s).film);
  }
  for (size_t i = 1; i < films.size(); ++i)
    for (size_t p = 0; p < films[0].color.size(); ++p) ASSERT_EQ(films[i].color[p], films[0].color[p]) << "form " << i << " pixel " << p;
}

// An image that cannot be decoded leaves the model's geometry loaded and the term untextured,
// with a warning naming the image.
TEST(Gltf, CorruptImageWarnsAndKeepsGeometry) {
  const std::string root = sourcePath("../shared/data/models/BoxTextured/glTF");
  if (!fs::exists(root)) GTEST_SKIP() << "../shared/data is absent on this machine: skipping BoxTextured";
  const fs::path dir = outputPath("corrupt_gltf_image");
  fs::create_directories(dir);
  for (const auto& e : fs::directory_iterator(root)) fs::copy_file(e.path(), dir / e.path().filename(), fs::copy_options::overwrite_existing);
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png") {
      fs::resize_file(e.path(), fs::file_size(e.path()) / 3);  // truncated
    }
  Scene s = sceneFromText(sceneAround((dir / "BoxTextured.gltf").string()));
  EXPECT_EQ(s.triangleCount(), 12u);
  EXPECT_TRUE(s.textures.empty());
  bool warned = false;
  for (const auto& w : s.warnings.messages) warned |= w.find("image 0") != std::string::npos && w.find("not textured") != std::string::npos;
  EXPECT_TRUE(warned);
  expectFinite(renderScene(s).film);
}

// Sampler wrap modes map onto Glint's (TextureSettingsTest uses all three).
TEST(Gltf, SamplerWrapModes) {
  const std::string file = sourcePath("../shared/data/models/TextureSettingsTest/glTF/TextureSettingsTest.gltf");
  if (!fs::exists(file)) GTEST_SKIP() << "../shared/data is absent on this machine: skipping TextureSettingsTest";
  Scene s = sceneFromText(sceneAround(file));
  std::set<WrapMode> modes;
  for (const Material& m : s.materials)
    if (m.pbr.baseColor.bound()) {
      modes.insert(m.pbr.baseColor.sampler.wrapU);
      modes.insert(m.pbr.baseColor.sampler.wrapV);
    }
  EXPECT_EQ(modes.size(), 3u);
}

// Inputs the fuzzers found (tests/data/fuzz/): each loads or fails with a located InputError —
// under ASan in CI, any memory error fails the run. The first: a .glb whose image's buffer view
// runs past its buffer, which tinygltf 2.7 hands over unchecked (a heap overflow on copy).
TEST(Gltf, FuzzFindingsLoadOrFailCleanly) {
  size_t replayed = 0;
  for (const auto& e : std::filesystem::directory_iterator(sourcePath("tests/data/fuzz"))) {
    SCOPED_TRACE(e.path().string());
    if (e.path().extension() != ".glb") continue;
    ++replayed;
    const std::string text = R"({"glint": 1, "objects": [{"shape": {"type": "gltf", "file": ")" + e.path().string() + R"("}}]})";
    try {
      Scene s = sceneFromText(text);
      (void)makeRenderPlan(s);
    } catch (const InputError& err) {
      EXPECT_NE(std::string(err.what()).find(e.path().filename().string()), std::string::npos) << err.what();
    }
  }
  EXPECT_GE(replayed, 1u);
}

// A model from the cache gives the Scene what reading the file gives it: the same meshes (shared,
// not copied), the model's materials with texture indices past the Scene's own textures, the same
// images, warnings and parts, and so the same pixels. The scene's own texture and material come
// first, so a cached load must move every index.
TEST(Gltf, CachedModelsGiveTheSceneAFreshLoadGives) {
  const std::string text = R"({"glint": 1, "film": {"width": 96, "height": 72},
    "camera": {"look_at": {"eye": [3, 2, 4], "target": [0, 0, 0]}},
    "textures": {"tiles": {"type": "checker", "resolution": 16, "squares": 2, "colors": [[1, 1, 1], [0.2, 0.2, 0.2]]}},
    "materials": {"floor": {"diffuse": {"texture": "tiles"}}},
    "shapes": {"model": {"type": "gltf", "file": "assets/multiuv/MultiUVTest.gltf"}},
    "objects": [{"shape": {"type": "plane", "size": 6}, "material": "floor", "transform": {"translate": [0, -1, 0]}},
                {"shape": "model"}, {"shape": "model", "transform": {"translate": [1.5, 0, 0]}}],
    "lights": [{"type": "ambient", "intensity": 0.5}, {"type": "directional", "direction": [-1, -1, -1]}]})";
  GltfCache cache;
  auto load = [&](GltfCache* models) {
    JsonSource doc = JsonSource::parse(text, "<test>");
    ParseOptions o;
    o.models = models;
    return parseScene(doc, sourcePath("scenes"), o);
  };
  const Scene fresh = load(nullptr);
  const Scene first = load(&cache), second = load(&cache);
  EXPECT_EQ(cache.read(), 1u);
  EXPECT_EQ(cache.reused(), 1u);
  ASSERT_GT(fresh.textures.size(), 1u) << "the scene's texture and the model's";
  for (const Scene* s : {&first, &second}) {
    ASSERT_EQ(s->meshes.size(), fresh.meshes.size());
    for (size_t i = 0; i < fresh.meshes.size(); ++i) {
      EXPECT_EQ(s->meshes[i]->positions, fresh.meshes[i]->positions) << i;
      EXPECT_EQ(s->meshes[i]->indices, fresh.meshes[i]->indices) << i;
    }
    ASSERT_EQ(s->materials.size(), fresh.materials.size());
    for (size_t i = 0; i < fresh.materials.size(); ++i) {
      EXPECT_EQ(s->materials[i].name, fresh.materials[i].name);
      for (int m = 0; m < kMaterialMapCount; ++m) EXPECT_EQ(s->materials[i].maps[size_t(m)].texture, fresh.materials[i].maps[size_t(m)].texture) << i;
      EXPECT_EQ(s->materials[i].normalMap.texture, fresh.materials[i].normalMap.texture) << i;
    }
    ASSERT_EQ(s->textures.size(), fresh.textures.size());
    for (size_t i = 0; i < fresh.textures.size(); ++i) EXPECT_EQ(s->textures[i].name, fresh.textures[i].name) << i;
    ASSERT_EQ(s->instances.size(), fresh.instances.size());
    for (size_t i = 0; i < fresh.instances.size(); ++i) {
      EXPECT_EQ(s->instances[i].mesh, fresh.instances[i].mesh) << i;
      EXPECT_EQ(s->instances[i].material, fresh.instances[i].material) << i;
    }
    EXPECT_EQ(s->warnings.messages, fresh.warnings.messages);
  }
  // The second load shares the first one's mesh data and decoded images.
  size_t shared = 0;
  for (size_t i = 0; i < first.meshes.size(); ++i) shared += first.meshes[i] == second.meshes[i];
  EXPECT_EQ(shared, fresh.meshes.size() - 1) << "all but the plane's, which each load builds";
  EXPECT_EQ(first.textures.back().image, second.textures.back().image);
  const Film a = renderScene(fresh).film, b = renderScene(second).film;
  EXPECT_EQ(a.color, b.color);
}

// A model file rewritten between loads is read again; a file that cannot be read fails as it
// does without the cache, and nothing is cached for it.
TEST(Gltf, CacheRereadsRewrittenFilesAndCachesNoFailure) {
  const fs::path model = copyToOutput("scenes/assets/box/Box.glb", "gltf_cache_reread");
  GltfCache cache;
  auto load = [&] {
    Scene s;
    return cache.load(model.string(), "box", s, SourceLocation{}).triangles;
  };
  EXPECT_EQ(load(), 12u);
  EXPECT_EQ(load(), 12u);
  EXPECT_EQ(cache.read(), 1u);
  {  // the same model with 8 bytes of padding after it: a different size
    std::ofstream out(model, std::ios::binary | std::ios::app);
    out << std::string(8, '\0');
  }
  EXPECT_EQ(load(), 12u);
  EXPECT_EQ(cache.read(), 2u);
  fs::resize_file(model, 20);  // a truncated header
  EXPECT_THROW(load(), InputError);
  EXPECT_THROW(load(), InputError);
  EXPECT_EQ(cache.read(), 2u);
  EXPECT_EQ(cache.reused(), 1u);
}

// Every glTF the machine has (assimp-testmodels' glTF2 folder, ../shared/data/models): each loads —
// with every feature Glint does not model named in a warning — or fails with an error that names
// the file. The warnings are printed, model by model, so the log lists what was ignored where.
TEST(Gltf, EveryAvailableModelLoadsOrFailsClearly) {
  std::vector<std::string> files;
  for (const std::string& root : {kAssimp, sourcePath("../shared/data/models")}) {
    if (!fs::exists(root)) continue;
    for (const auto& e : fs::recursive_directory_iterator(root))
      if (e.path().extension() == ".gltf" || e.path().extension() == ".glb") files.push_back(e.path().string());
  }
  if (files.empty()) GTEST_SKIP() << "neither assimp-testmodels nor ../shared/data is on this machine";
  std::sort(files.begin(), files.end());
  size_t loaded = 0, refused = 0;
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    ParseOptions o;
    o.maxMemoryBytes = size_t(2) << 30;
    JsonSource doc = JsonSource::parse(R"({"glint": 1, "objects": [{"shape": {"type": "gltf", "file": ")" + f + R"("}}]})", "<test>");
    try {
      Scene s = parseScene(doc, ".", o);
      ++loaded;
      std::cout << "loaded " << f << " (" << s.triangleCount() << " triangles)\n";
      for (const auto& w : s.warnings.messages) std::cout << "  warning: " << w << "\n";
    } catch (const InputError& e) {
      ++refused;
      std::cout << "refused " << f << ": " << e.what() << "\n";
      EXPECT_NE(std::string(e.what()).find(fs::path(f).filename().string()), std::string::npos) << e.what();
    }
  }
  EXPECT_GT(loaded, refused);
  RecordProperty("models", fmt::format("{} loaded, {} refused", loaded, refused));
}
