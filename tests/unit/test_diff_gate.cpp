// `glint diff` as a gate (R11 item 3): --fail and --warn limits on named metrics and their exit
// codes, --json, 8-bit inputs decoded from sRGB, mean and 99th-percentile errors.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>

#include "compare/diff_gate.h"
#include "compare/image_metrics.h"
#include "test_helpers.h"

using namespace glint;
using namespace glint::test;
namespace fs = std::filesystem;

namespace {

// A render, one with a slightly different light, and the first's 8-bit preview.
struct Pair {
  std::string a, b, preview;
};
const Pair& renders() {
  static const Pair p = [] {
    const fs::path dir = outputPath("diff-gate");
    fs::create_directories(dir);
    Pair r{(dir / "a.exr").string(), (dir / "b.exr").string(), (dir / "a.png").string()};
    const std::string scene = sourcePath("scenes/lights-spot.json");
    EXPECT_EQ(runGlint({"render", scene, "-o", r.a, "--preview", r.preview, "-q", "-D", "film.width=96", "-D", "film.height=64"}).code, 0);
    EXPECT_EQ(runGlint({"render", scene, "-o", r.b, "-q", "-D", "film.width=96", "-D", "film.height=64", "-D", "lights.1.intensity=0.7"}).code, 0);
    return r;
  }();
  return p;
}

}  // namespace

TEST(DiffGate, FailExitsOneAndWarnDoesNot) {
  const Pair& p = renders();
  GlintRun same = runGlint({"diff", p.a, p.a, "--fail", "flip=0", "--fail", "rmse=0", "--fail", "ssim=1"});
  EXPECT_EQ(same.code, 0) << same.output;
  GlintRun fail = runGlint({"diff", p.b, p.a, "--fail", "flip=1e-6"});
  EXPECT_EQ(fail.code, 1) << fail.output;
  EXPECT_NE(fail.output.find("FAILURE: flip"), std::string::npos) << fail.output;
  GlintRun loose = runGlint({"diff", p.b, p.a, "--fail", "flip=0.99", "--warn", "rmse=1e-9"});
  EXPECT_EQ(loose.code, 0) << loose.output;
  EXPECT_NE(loose.output.find("WARNING: rmse"), std::string::npos) << loose.output;
  // Similarities are lower bounds: SSIM below 0.9999 fails, above 0 passes.
  EXPECT_EQ(runGlint({"diff", p.b, p.a, "--fail", "ssim=0.9999"}).code, 1);
  EXPECT_EQ(runGlint({"diff", p.b, p.a, "--fail", "ssim=0"}).code, 0);
  GlintRun bad = runGlint({"diff", p.b, p.a, "--fail", "speed=1"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("flip, flip_p99, rmse"), std::string::npos) << bad.output;
  EXPECT_EQ(runGlint({"diff", p.b, p.a, "--fail", "flip=x"}).code, 2);
}

TEST(DiffGate, JsonHasEveryMetricAndTheVerdicts) {
  const Pair& p = renders();
  GlintRun r = runGlint({"diff", p.b, p.a, "--json", "--fail", "flip=1e-6", "--warn", "psnr=200"});
  EXPECT_EQ(r.code, 1);
  const nlohmann::json j = nlohmann::json::parse(r.output);
  for (const std::string& m : metricNames()) EXPECT_TRUE(j["metrics"].contains(m)) << m;
  EXPECT_GT(j["metrics"]["flip"].get<double>(), 0.0);
  ASSERT_EQ(j["failed"].size(), 1u);
  EXPECT_EQ(j["failed"][0].get<std::string>().rfind("flip ", 0), 0u);
  ASSERT_EQ(j["warned"].size(), 1u);
}

// An image against its own 8-bit preview: decoded from sRGB they agree to quantization; read as
// linear values (the old behaviour) they do not.
TEST(DiffGate, EightBitInputsAreDecodedFromSrgb) {
  const Pair& p = renders();
  GlintRun decoded = runGlint({"diff", p.preview, p.a, "--json"});
  ASSERT_EQ(decoded.code, 0) << decoded.output;
  const nlohmann::json d = nlohmann::json::parse(decoded.output);
  EXPECT_TRUE(d["test"]["decoded_from_srgb"].get<bool>());
  EXPECT_FALSE(d["reference"]["decoded_from_srgb"].get<bool>());
  EXPECT_EQ(d["metrics"]["percent"].get<double>(), 0.0);
  EXPECT_LT(d["metrics"]["max"].get<double>(), 0.01);  // half a quantization step of the brightest values, and the clamp
  const nlohmann::json raw = nlohmann::json::parse(runGlint({"diff", p.preview, p.a, "--json", "--colorspace", "linear"}).output);
  EXPECT_GT(raw["metrics"]["percent"].get<double>(), 10.0);
}

// The 99th percentile is by nearest rank: one wrong pixel in 100 is not in it, two are.
TEST(DiffGate, PercentileByNearestRank) {
  RgbImage ref{10, 10, std::vector<float>(300, 0.5f)};
  RgbImage one = ref, two = ref;
  one.rgb[0] = 1.5f;
  two.rgb[0] = 1.5f;
  two.rgb[3] = 1.5f;
  EXPECT_EQ(compareImages(one, ref, 0.05).absP99, 0.0);
  EXPECT_EQ(compareImages(two, ref, 0.05).absP99, 1.0);
  EXPECT_NEAR(compareImages(two, ref, 0.05).meanAbs, 2.0 / 300.0, 1e-12);
}
