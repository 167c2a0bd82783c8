// Scene parsing: defaults, every form of every key, -D overrides, and the broken corpus.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "../fuzz/override_input.h"
#include "plan/render_plan.h"
#include "technique/registry.h"
#include "scene/transform_parser.h"
#include "test_helpers.h"

using namespace glint;
using namespace glint::test;

TEST(Parser, MinimalSceneGetsDefaults) {
  Scene s = sceneFromText(R"({"glint": 1, "objects": [{"shape": {"type": "sphere"}}]})");
  EXPECT_EQ(s.film.width, 640);
  EXPECT_EQ(s.film.height, 480);
  EXPECT_EQ(s.film.pixelType, PixelType::Half);
  EXPECT_EQ(s.camera.projection, Projection::Perspective);
  EXPECT_FLOAT_EQ(s.camera.fovYDegrees, 45.0f);
  ASSERT_EQ(s.instances.size(), 1u);
  EXPECT_EQ(s.materials[s.instances[0].material].name, "<default>");
  EXPECT_EQ(s.fog.mode, FogMode::None);
}

TEST(Parser, EveryShippedSceneLoads) {
  for (const auto& f : sceneFiles()) {
    SCOPED_TRACE(f);
    Scene s = loadScene(f);
    EXPECT_FALSE(s.instances.empty());
  }
}

TEST(Parser, TransformForms) {
  auto parse = [](const std::string& text) {
    JsonSource doc = JsonSource::parse(text, "<t>");
    return parseTransform(JsonNode{&doc, &doc.root(), "transform"});
  };
  // Row-major matrix: the translation is the last column as written.
  Mat4 m = parse(R"({"matrix": [1,0,0,5, 0,1,0,6, 0,0,1,7, 0,0,0,1]})");
  EXPECT_EQ(Vec3(m * Vec4(0, 0, 0, 1)), Vec3(5, 6, 7));
  // T·R·S: scale first, then rotate 90° about Z, then translate.
  Mat4 trs = parse(R"({"translate": [1, 0, 0], "rotate": {"axis": [0, 0, 1], "degrees": 90}, "scale": 2})");
  Vec3 p = Vec3(trs * Vec4(1, 0, 0, 1));
  EXPECT_NEAR(p.x, 1.0f, 1e-6f);
  EXPECT_NEAR(p.y, 2.0f, 1e-6f);
  // An array applies its steps in order: translate then rotate moves the point around the origin.
  Mat4 seq = parse(R"([{"translate": [1, 0, 0]}, {"rotate": {"axis": [0, 0, 1], "degrees": 90}}])");
  Vec3 q = Vec3(seq * Vec4(0, 0, 0, 1));
  EXPECT_NEAR(q.x, 0.0f, 1e-6f);
  EXPECT_NEAR(q.y, 1.0f, 1e-6f);
  // look_at: −Z faces the target.
  Mat4 la = parse(R"({"look_at": {"eye": [0, 0, 0], "target": [10, 0, 0], "up": [0, 1, 0]}})");
  Vec3 fwd = -Vec3(la[2]);
  EXPECT_NEAR(fwd.x, 1.0f, 1e-6f);
  EXPECT_THROW(parse(R"({"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "scale": 2})"), InputError);
  EXPECT_THROW(parse(R"({"look_at": {"eye": [0, 0, 0], "target": [0, 5, 0], "up": [0, 1, 0]}})"), InputError);
}

TEST(Parser, OverridesAreTypedAndValidated) {
  const std::string base = R"({"glint": 1, "camera": {"fov": 30},
    "lights": [{"name": "key", "type": "point", "position": [0, 1, 0]}]})";
  Scene s = sceneFromText(base, {"camera.fov=50", "lights.key.intensity=[1,0,0]", "film.width=32", "fog.mode=\"exp\"", "fog.density=0.5"});
  EXPECT_FLOAT_EQ(s.camera.fovYDegrees, 50.0f);
  EXPECT_EQ(s.lights[0].diffuse, Rgb(1, 0, 0));
  EXPECT_EQ(s.film.width, 32);
  EXPECT_EQ(s.fog.mode, FogMode::Exp);
  EXPECT_FLOAT_EQ(s.fog.density, 0.5f);
  // Index form and bracket form reach the same element; a bare word is a string.
  Scene t = sceneFromText(base, {"lights[0].position=[0,2,0]", "fog.mode=linear", "fog.end=3"});
  EXPECT_EQ(t.lights[0].position, DVec3(0, 2, 0));
  EXPECT_EQ(t.fog.mode, FogMode::Linear);
  try {
    sceneFromText(base, {"film.width=abc"});
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("-D film.width=abc"), std::string::npos) << m;
    EXPECT_NE(m.find("expected an integer"), std::string::npos) << m;
  }
  try {
    sceneFromText(base, {"lights.kye.intensity=1"});
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean \"key\""), std::string::npos) << e.what();
  }
  try {
    sceneFromText(base, {"camera.fvo=1"});
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean \"fov\""), std::string::npos) << e.what();
  }
  EXPECT_THROW(parseOverride("camera.fov"), InputError);
  // A JSON number beyond double is a located error, not nlohmann's out_of_range (fuzz_overrides).
  try {
    sceneFromText(base, {"camera.fov=-5e308"});
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("-D camera.fov=-5e308"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("outside the range of a double"), std::string::npos) << e.what();
  }
}

// Every input fuzz_overrides ever crashed on is kept in tests/data/fuzz/overrides-*.txt: each
// now gives a scene or an InputError (any other exception fails the test).
TEST(Parser, OverrideFuzzFindingsLoadOrFailCleanly) {
  size_t replayed = 0;
  for (const auto& e : std::filesystem::directory_iterator(sourcePath("tests/data/fuzz"))) {
    if (e.path().filename().string().rfind("overrides-", 0) != 0) continue;
    SCOPED_TRACE(e.path().string());
    ++replayed;
    std::ifstream in(e.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    try {
      Scene s = fuzz::sceneFromOverrideInput(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), sourcePath("scenes"));
      (void)makeRenderPlan(s);
    } catch (const InputError&) {
    }
  }
  EXPECT_GE(replayed, 1u);
}

TEST(Parser, PathsResolveRelativeToSceneFile) {
  // The same relative path works from any working directory.
  Scene s = loadScene(sourcePath("scenes/gltf-binary.json"));
  EXPECT_EQ(s.instances.size(), 1u);
}

TEST(Parser, InlineMeshRepairIsReported) {
  // A NaN cannot be written in JSON, but zero-area and repeated-index triangles can.
  Scene s = sceneFromText(R"({"glint": 1, "objects": [{"shape": {"type": "mesh",
      "positions": [0,0,0, 1,0,0, 0,1,0, 2,0,0], "indices": [0,1,2, 0,0,1, 0,1,3]}}]})");
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0]->triangleCount(), 1u);
  ASSERT_FALSE(s.warnings.messages.empty());
  EXPECT_NE(s.warnings.messages[0].find("1 triangles with a repeated index dropped"), std::string::npos) << s.warnings.messages[0];
  EXPECT_NE(s.warnings.messages[0].find("1 zero-area triangles dropped"), std::string::npos) << s.warnings.messages[0];
}

TEST(Parser, BrokenCorpusGivesLocatedErrors) {
  std::ifstream in(sourcePath("tests/broken/cases.json"));
  nlohmann::json cases = nlohmann::json::parse(in);
  ASSERT_GE(cases["cases"].size(), 20u);
  for (const auto& c : cases["cases"]) {
    std::string file = c["file"];
    SCOPED_TRACE(file);
    try {
      loadScene(sourcePath("tests/broken/" + file));
      ADD_FAILURE() << "no error for " << file;
    } catch (const InputError& e) {
      std::string msg = e.what();
      for (const auto& expect : c["expect"]) EXPECT_NE(msg.find(expect.get<std::string>()), std::string::npos) << "missing \"" << expect << "\" in: " << msg;
    }
  }
}

TEST(Diagnostics, SuggestionsUseEditDistance) {
  EXPECT_EQ(editDistance("fvo", "fov"), 1);  // transposition
  EXPECT_EQ(editDistance("kitten", "sitting"), 3);
  EXPECT_NE(suggestChoices("diffuse_colour", {"diffuse", "specular"}).find("did you mean"), std::string::npos);
  EXPECT_EQ(suggestChoices("zzzzzz", {"diffuse", "specular"}).find("did you mean"), std::string::npos);
}
