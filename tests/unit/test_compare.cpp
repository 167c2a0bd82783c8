// Metrics against known values, the sweep's outputs, and the Pareto front.
#include <gtest/gtest.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "render/tracer_cache.h"
#include "compare/image_files.h"
#include "compare/report_html.h"
#include "compare/sweep.h"
#include "scene/overrides.h"
#include "scene/scene_parser.h"
#include "texture/image_cache.h"
#include "test_helpers.h"

namespace fs = std::filesystem;
using namespace glint;
using namespace glint::test;

namespace {
RgbImage constant(int w, int h, float r, float g, float b) {
  RgbImage img;
  img.width = w;
  img.height = h;
  img.rgb.resize(size_t(w) * h * 3);
  for (size_t i = 0; i < img.rgb.size(); i += 3) { img.rgb[i] = r; img.rgb[i + 1] = g; img.rgb[i + 2] = b; }
  return img;
}
RgbImage gradient(int w, int h) {
  RgbImage img = constant(w, h, 0, 0, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) img.rgb[(size_t(y) * w + x) * 3 + c] = 0.1f + 0.8f * float((x * (c + 1) + y * 3) % 97) / 97.0f;
  return img;
}
// A sweep's results.json.
nlohmann::json resultsOf(const SweepOptions& o) {
  std::ifstream in(fs::path(o.outDir) / "results.json");
  return nlohmann::json::parse(in);
}
}  // namespace

TEST(Metrics, IdenticalImagesHaveZeroError) {
  RgbImage a = gradient(64, 48);
  ImageErrors e = compareImages(a, a, 0.05);
  EXPECT_EQ(e.rmse, 0.0);
  EXPECT_EQ(e.maxAbs, 0.0);
  EXPECT_EQ(e.relMse, 0.0);
  EXPECT_EQ(e.psnr, 999.0);
  EXPECT_EQ(e.percentAbove, 0.0);
  EXPECT_NEAR(e.flip, 0.0, 1e-12);
  EXPECT_NEAR(e.ssim, 1.0, 1e-9);
}

TEST(Metrics, ConstantOffset) {
  // b = 0.5 everywhere, a = b + 0.1: RMSE = max = 0.1, relMSE = 0.01 / (0.25 + 0.01).
  RgbImage a = constant(32, 32, 0.6f, 0.6f, 0.6f), b = constant(32, 32, 0.5f, 0.5f, 0.5f);
  ImageErrors e = compareImages(a, b, 0.05);
  EXPECT_NEAR(e.rmse, 0.1, 1e-6);
  EXPECT_NEAR(e.maxAbs, 0.1, 1e-6);
  EXPECT_NEAR(e.relMse, 0.01 / 0.26, 1e-6);
  // Tone-mapped: sRGB(0.6) − sRGB(0.5) = 0.797738 − 0.735357 = 0.062381 > 0.05 on every pixel.
  EXPECT_NEAR(e.psnr, 10 * std::log10(1.0 / (0.0623810 * 0.0623810)), 1e-3);
  EXPECT_EQ(e.percentAbove, 100.0);
  // Constant images have no structure: SSIM reduces to its luminance term (2μaμb + C1)/(μa² + μb² + C1).
  double ma = 0.797738, mb = 0.735357, c1 = 1e-4;
  EXPECT_NEAR(e.ssim, (2 * ma * mb + c1) / (ma * ma + mb * mb + c1), 1e-4);
}

TEST(Metrics, RmseAndPsnrAgreeWithOpenImageIO) {
  RgbImage a = gradient(40, 30), b = gradient(40, 30);
  for (size_t i = 0; i < b.rgb.size(); i += 7) b.rgb[i] += 0.03f;
  OIIO::ImageSpec spec(40, 30, 3, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf A(spec, a.rgb.data()), B(spec, b.rgb.data());
  auto cmp = OIIO::ImageBufAlgo::compare(A, B, 1.0f, 1.0f);
  ImageErrors e = compareImages(a, b, 0.05);
  EXPECT_NEAR(e.rmse, cmp.rms_error, 1e-7);
  EXPECT_NEAR(e.maxAbs, cmp.maxerror, 1e-7);
  // PSNR is on tone-mapped values: compare OIIO's on the tone-mapped pair.
  RgbImage ta = toneMap(a), tb = toneMap(b);
  OIIO::ImageBuf TA(spec, ta.rgb.data()), TB(spec, tb.rgb.data());
  auto tcmp = OIIO::ImageBufAlgo::compare(TA, TB, 1.0f, 1.0f);
  EXPECT_NEAR(e.psnr, tcmp.PSNR, 1e-3);
}

// FLIP of black against white, computed by hand from the paper's colour pipeline (constant
// images: the CSF filters leave them unchanged and there are no features, so Δ = Δc):
//   L*a*b*: black (0, 0, 0), white (100, 0, 0); Hunt leaves them; HyAB = 100.
//   c_max = HyAB(Hunt(green), Hunt(blue))^0.7, green = (87.737, −86.185, 83.181),
//   blue = (32.303, 79.197, −107.864) ⇒ Hunt: (87.737, −75.616, 72.980), (32.303, 25.583, −34.843),
//   HyAB = 55.434 + √(101.199² + 107.823²) = 55.434 + 147.876 = 203.310, c_max = 41.34.
//   e = 100^0.7 = 25.119 ≥ 0.4·c_max = 16.536 ⇒ Δ = 0.95 + (25.119 − 16.536)/(41.34 − 16.536)·0.05 = 0.9673.
TEST(Metrics, FlipOfBlackAgainstWhite) {
  RgbImage black = constant(24, 24, 0, 0, 0), white = constant(24, 24, 1, 1, 1);
  std::vector<float> f = flipMap(black, white);
  for (float v : f) EXPECT_NEAR(v, 0.9673f, 2e-3f);
  // Symmetric, and zero for identical inputs.
  EXPECT_NEAR(flipMap(white, black)[100], f[100], 1e-6f);
  EXPECT_NEAR(flipMap(white, white)[100], 0.0f, 1e-9f);
}

TEST(Metrics, FlipGrowsWithTheError) {
  RgbImage ref = gradient(48, 48);
  double prev = -1;
  for (float off : {0.0f, 0.02f, 0.05f, 0.1f, 0.2f}) {
    RgbImage t = ref;
    for (float& v : t.rgb) v = std::min(1.0f, v + off);
    double m = 0;
    for (float v : flipMap(toneMap(t), toneMap(ref))) m += v;
    m /= 48 * 48;
    EXPECT_GT(m, prev) << off;
    prev = m;
  }
}

TEST(Compare, ParetoFront) {
  std::vector<VariantResult> v(4);
  v[0].seconds = 1; v[0].errors.flip = 0.5;
  v[1].seconds = 2; v[1].errors.flip = 0.1;
  v[2].seconds = 3; v[2].errors.flip = 0.2;   // slower and worse than v[1]
  v[3].seconds = 4; v[3].errors.flip = 0.0;
  markPareto(v);
  EXPECT_TRUE(v[0].pareto);
  EXPECT_TRUE(v[1].pareto);
  EXPECT_FALSE(v[2].pareto);
  EXPECT_TRUE(v[3].pareto);
}

TEST(Compare, VaryParsing) {
  auto [k, vals] = parseVary("lights.key.intensity=[1,0,0],0.5,[0,1,0]");
  EXPECT_EQ(k, "lights.key.intensity");
  ASSERT_EQ(vals.size(), 3u);
  EXPECT_EQ(vals[0], "[1,0,0]");
  EXPECT_THROW(parseVary("nothing"), InputError);
}

// A whole sweep from the scene's own block: the reference is exact, "no reflection" is not, the
// files exist and results.json holds every metric.
TEST(Compare, SceneSweepWritesResults) {
  SweepOptions o;
  o.scenePath = sourcePath("scenes/compare-reflections.json");
  o.outDir = outputPath("compare-reflections");
  o.repeat = 1;
  o.quiet = true;
  SweepResult r = runSweep(o);
  ASSERT_EQ(r.variants.size(), 6u);
  const VariantResult* exact = nullptr;
  for (const auto& v : r.variants) {
    EXPECT_TRUE(fs::exists(fs::path(o.outDir) / v.exr));
    EXPECT_TRUE(fs::exists(fs::path(o.outDir) / v.heatmap));
    if (v.label == "reflection=raytraced, max_depth=6") exact = &v;
    if (v.label.find("reflection=none") != std::string::npos) { EXPECT_GT(v.errors.flip, 0.05) << v.label; }
  }
  ASSERT_TRUE(exact);
  EXPECT_EQ(exact->errors.rmse, 0.0);  // same techniques and depth as the reference
  const auto j = resultsOf(o);
  for (const char* k : {"rmse", "psnr_db", "relmse", "max_abs", "percent_above", "flip", "ssim", "seconds", "phases", "pareto"})
    EXPECT_TRUE(j["variants"][0].contains(k)) << k;
  // Who paid for the shared BVH: the reference's untimed first render, and nobody after it.
  ASSERT_EQ(j["shared"]["bvh_builds"].size(), 1u) << j["shared"].dump();
  EXPECT_EQ(j["shared"]["bvh_builds"][0]["built_by"], "reference");
  EXPECT_GT(j["shared"]["bvh_builds"][0]["seconds"].get<double>(), 0.0);
  EXPECT_TRUE(fs::exists(fs::path(o.outDir) / "results.csv"));
  std::ifstream html(fs::path(o.outDir) / "report.html");
  std::string page((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
  EXPECT_NE(page.find("<svg id=\"plot\""), std::string::npos);
  // The page's data: every variant with its image and heatmap (decoded in tests/unit/test_report.cpp).
  const std::string open = "<script type=\"application/json\" id=\"glint-data\">";
  const size_t from = page.find(open), to = page.find("</script>", from);
  ASSERT_NE(from, std::string::npos);
  const auto data = nlohmann::json::parse(page.substr(from + open.size(), to - from - open.size()));
  ASSERT_EQ(data["variants"].size(), r.variants.size());
  EXPECT_FALSE(data["reference"]["hdr"].get<std::string>().empty());
  for (const auto& v : data["variants"]) {
    EXPECT_FALSE(v["hdr"].get<std::string>().empty());
    EXPECT_FALSE(v["heatmap"].get<std::string>().empty());
  }
}

// Variant labels holding JSON values ({"technique": …}) are valid CSV: quotes doubled, so every
// row parses into the header's fields. And on the thin-occluder scene the shadow map's bias
// leaks light under the plate where stencil volumes do not.
TEST(Compare, CsvQuotesJsonLabelsAndThinOccludersLeakOnlyInShadowMaps) {
  SweepOptions o;
  o.scenePath = sourcePath("scenes/compare-shadows-thin.json");
  o.outDir = outputPath("compare-shadows-thin");
  o.repeat = 1;
  o.quiet = true;
  SweepResult r = runSweep(o);
  std::ifstream in(fs::path(o.outDir) / "results.csv");
  std::string line;
  std::getline(in, line);
  const size_t headerFields = size_t(std::count(line.begin(), line.end(), ',')) + 1;
  EXPECT_EQ(headerFields, 20u) << line;  // … seconds_each, then node, calibration_seconds, seconds_normalized (a distributed sweep's)
  size_t rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    size_t fields = 1;
    bool quoted = false;
    for (size_t i = 0; i < line.size(); ++i) {
      if (line[i] == '"') {
        if (quoted && i + 1 < line.size() && line[i + 1] == '"') { ++i; continue; }  // an escaped quote
        quoted = !quoted;
      } else if (line[i] == ',' && !quoted) {
        ++fields;
      }
    }
    EXPECT_FALSE(quoted) << line;
    EXPECT_EQ(fields, headerFields) << line;
  }
  EXPECT_EQ(rows, r.variants.size());
  double shadowMapDefault = -1.0, stencil = -1.0;
  for (const auto& v : r.variants) {
    if (v.label == "shadow: shadowmap resolution=1024") shadowMapDefault = v.errors.rmse;
    if (v.label == "shadow=stencil") stencil = v.errors.rmse;
  }
  ASSERT_GE(shadowMapDefault, 0.0);
  ASSERT_GE(stencil, 0.0);
  EXPECT_GT(shadowMapDefault, 5.0 * stencil) << "the bias should leak light under the 0.01-high plate";
}

// A sweep's renders share one BVH per geometry and eye: the second render of the same scene
// reuses the first's (and is bit-identical to a render with its own); moving an object, or the
// eye, builds another.
TEST(Compare, RendersShareTheBvhOfTheSameGeometry) {
  TracerCache tracers;
  RenderOptions shared;
  shared.tracers = &tracers;
  Scene s = loadScene(sourcePath("scenes/compare-shadows.json"), {});
  s.render.reference = true;
  const RenderResult first = renderScene(s, shared), second = renderScene(s, shared), alone = renderScene(s);
  EXPECT_FALSE(first.stats.bvhReused);
  EXPECT_TRUE(second.stats.bvhReused);
  EXPECT_TRUE(second.stats.embreeDeviceCreated);
  ASSERT_EQ(second.film.color.size(), alone.film.color.size());
  EXPECT_EQ(std::memcmp(second.film.color.data(), alone.film.color.data(), alone.film.color.size() * sizeof(Rgb)), 0);
  EXPECT_EQ(tracers.size(), 1u);
  ParseOptions moved;
  moved.overrides.push_back(parseOverride(R"(objects.ball.transform={"translate":[-0.8,1,0]})"));
  Scene m = loadScene(sourcePath("scenes/compare-shadows.json"), moved);
  m.render.reference = true;
  EXPECT_FALSE(renderScene(m, shared).stats.bvhReused);
  ParseOptions eye;
  eye.overrides.push_back(parseOverride(R"(camera.look_at={"eye":[0,3.6,6.5],"target":[0,0.5,0]})"));
  Scene e = loadScene(sourcePath("scenes/compare-shadows.json"), eye);
  e.render.reference = true;
  EXPECT_FALSE(renderScene(e, shared).stats.bvhReused);
  EXPECT_EQ(tracers.size(), 3u);
}

namespace {
// A quiet sweep of a shipped scene over one key, into a test-output folder.
SweepOptions sweepOf(const std::string& scene, const std::string& out, const std::string& key, std::vector<std::string> values, int repeat) {
  SweepOptions o;
  o.scenePath = sourcePath(scene);
  o.outDir = outputPath(out);
  o.vary = {{key, std::move(values)}};
  o.repeat = repeat;
  o.quiet = true;
  return o;
}
}  // namespace

// A sweep decodes each image file once: the variants (and the reference) of the environment-map
// scene all read the one decoded environment, and results.json says so.
TEST(Compare, VariantsShareDecodedImages) {
  const SweepOptions o = sweepOf("scenes/envmap-reflections.json", "compare-shared-images", "materials.mirror.reflection.size", {"16", "32", "64"}, 1);
  SweepResult r = runSweep(o);
  ASSERT_EQ(r.variants.size(), 3u);
  EXPECT_EQ(r.imagesDecoded, 1u);
  EXPECT_EQ(r.imageLoadsShared, 3u) << "two more variants and the reference";
  const auto j = resultsOf(o);
  EXPECT_EQ(j["shared"]["images_decoded"], 1);
}

// A sweep reads each glTF file once: the variants and the reference of the glTF shadow scene
// place the one loaded Suzanne.
TEST(Compare, VariantsShareLoadedModels) {
  const SweepOptions o = sweepOf("scenes/compare-shadows-gltf.json", "compare-shared-models", "lights.key.shadow", {"none", "stencil"}, 1);
  SweepResult r = runSweep(o);
  ASSERT_EQ(r.variants.size(), 2u);
  EXPECT_EQ(r.modelsRead, 1u);
  EXPECT_EQ(r.modelLoadsShared, 2u) << "one more variant and the reference";
  const auto j = resultsOf(o);
  EXPECT_EQ(j["shared"]["gltf_files_read"], 1);
  EXPECT_EQ(j["shared"]["gltf_loads_shared"], 2);
}

// A material sweep over a light-mapped light bakes once: later variants with the same bake inputs
// reuse the texels (their times hold no bake), and their images are the bits a fresh render
// gives. Each variant's repeats do the same work (the first variant bakes in both).
TEST(Compare, VariantsShareLightmapBakes) {
  const SweepOptions o =
      sweepOf("scenes/shadows-lightmap.json", "compare-shared-lightmaps", "materials.warm.diffuse", {"[0.8, 0.5, 0.3]", "[0.2, 0.9, 0.4]", "0.5"}, 2);
  SweepResult r = runSweep(o);
  ASSERT_EQ(r.variants.size(), 3u);
  EXPECT_EQ(r.lightmapBakesShared, 2u);
  auto baked = [](const VariantResult& v) {
    for (const auto& [name, s] : v.phases)
      if (name == "lightmap.bake") return true;
    return false;
  };
  EXPECT_EQ(r.variants[0].lightmapsShared, 0);
  EXPECT_TRUE(baked(r.variants[0])) << "both repeats of the first variant bake";
  for (size_t i = 1; i < 3; ++i) {
    EXPECT_EQ(r.variants[i].lightmapsShared, 1) << i;
    EXPECT_FALSE(baked(r.variants[i])) << i;
  }
  // The last variant against a render of its own, with nothing shared.
  ParseOptions po;
  po.overrides.push_back(parseOverride("materials.warm.diffuse=0.5"));
  const Film fresh = renderScene(loadScene(o.scenePath, po)).film;
  const Image written = readExrRgb((fs::path(o.outDir) / r.variants[2].exr).string());
  ASSERT_EQ(written.rgb.size(), fresh.color.size() * 3);
  size_t differ = 0;
  for (size_t i = 0; i < fresh.color.size(); ++i)
    for (int c = 0; c < 3; ++c) differ += written.rgb[3 * i + size_t(c)] != fresh.color[i][c];
  EXPECT_EQ(differ, 0u);
  const auto j = resultsOf(o);
  EXPECT_EQ(j["shared"]["lightmap_bakes_shared"], 2);
}

// The cache hands out one image per file and decoding; a different decoding, or a file rewritten
// since, is decoded again; a file it cannot read is reported as without the cache.
TEST(Compare, ImageCacheKeysByDecodingAndFileState) {
  const fs::path png = copyToOutput("scenes/assets/plain_heightmap.png", "image-cache"), dir = png.parent_path();
  ImageCache cache;
  const SourceLocation where{"test.json", 1, 1, "/textures/t"};
  auto a = cache.load(png.string(), ColorSpaceRequest::Auto, true, where);
  auto b = cache.load((dir / "." / png.filename()).string(), ColorSpaceRequest::Auto, true, where);
  EXPECT_EQ(a.get(), b.get()) << "the same file by another spelling";
  auto linear = cache.load(png.string(), ColorSpaceRequest::Auto, false, where);
  EXPECT_NE(linear.get(), a.get()) << "read as data, an 8-bit image decodes linear";
  EXPECT_EQ(cache.decoded(), 2u);
  EXPECT_EQ(cache.reused(), 1u);
  // Rewritten (another size and a later time): decoded again.
  {
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(png.string());
    ASSERT_TRUE(out);
    OIIO::ImageSpec spec(4, 2, 3, OIIO::TypeDesc::UINT8);
    std::vector<unsigned char> px(4 * 2 * 3, 200);
    ASSERT_TRUE(out->open(png.string(), spec) && out->write_image(OIIO::TypeDesc::UINT8, px.data()) && out->close());
  }
  fs::last_write_time(png, fs::last_write_time(png) + std::chrono::seconds(5));
  auto c = cache.load(png.string(), ColorSpaceRequest::Auto, true, where);
  EXPECT_EQ(c->width(), 4);
  EXPECT_EQ(cache.decoded(), 3u);
  try {
    cache.load((dir / "missing.png").string(), ColorSpaceRequest::Auto, true, where);
    ADD_FAILURE() << "a missing file loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.png"), std::string::npos) << e.what();
  }
}

// Timing that survives a noisy machine (R11 item 1), on this machine: four identical variants and
// one made deliberately slower (supersampled 4×4: sixteen times the pixels; at 2×2 the frame's
// fixed costs — the 1024² shadow map — left it within noise of the others on a loaded machine).
// The slow one's interval lies above all of the identical ones'; one of those is on the front;
// every repeat is recorded. Whether the identical ones are all on the front or within its noise
// is a 95 % statement, with a false-failure rate of a few per cent by design (five repeats: a
// median's bootstrap interval is about [min, max]); it is asserted over many simulated sweeps in
// WithinNoiseRuleHasItsErrorRatesOverManySweeps instead of on one sweep's real times.
TEST(Compare, IdenticalVariantsRankWithinTheirIntervals) {
  const SweepOptions o = sweepOf("scenes/compare-shadows.json", "compare-timing", "render.supersample", {"1", "1", "1", "1", "4"}, 5);
  SweepResult r = runSweep(o);
  ASSERT_EQ(r.variants.size(), 5u);
  int front = 0, noise = 0;
  for (size_t i = 0; i < 4; ++i) {
    const VariantResult& v = r.variants[i];
    EXPECT_EQ(v.timing.samples.size(), 5u);
    EXPECT_LE(v.timing.ciLow, v.timing.median);
    EXPECT_GE(v.timing.ciHigh, v.timing.median);
    EXPECT_LE(v.timing.min, v.timing.q1);
    EXPECT_LE(v.timing.q1, v.timing.median);
    EXPECT_LE(v.timing.median, v.timing.q3);
    EXPECT_EQ(v.errors.flip, r.variants[0].errors.flip) << "identical renders, identical errors";
    front += v.pareto;
    noise += v.withinNoise;
  }
  EXPECT_GE(front, 1);
  std::cout << "identical variants: " << front << " on the front, " << noise << " within its noise, " << 4 - front - noise
            << " outside it (a 95 % rule; see WithinNoiseRuleHasItsErrorRatesOverManySweeps)\n";
  const VariantResult& slow = r.variants[4];
  for (size_t i = 0; i < 4; ++i) EXPECT_GT(slow.timing.ciLow, r.variants[i].timing.ciHigh) << i;
  const auto j = resultsOf(o);
  EXPECT_EQ(j["variants"][0]["timing"]["each"].size(), 5u);
  EXPECT_FALSE(j["machine"]["cpu"].get<std::string>().empty());
  EXPECT_EQ(j["reference"]["timing"]["each"].size(), 5u);
}

namespace {
// A standard normal from the generator's raw bits (Box-Muller): the same numbers from every
// standard library, unlike std::normal_distribution.
double standardNormal(std::mt19937_64& rng) {
  const double u1 = (double(rng() >> 11) + 0.5) * 0x1p-53, u2 = double(rng() >> 11) * 0x1p-53;  // u1 ∈ (0, 1): log finite
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

struct SimulatedSweeps {
  int sweeps = 0;
  int anyIdenticalOutside = 0;          // sweeps with an identical variant neither on the front nor within its noise
  std::vector<int> outside;             // per identical variant
  int slowFlagged = 0;                  // sweeps where the slow variant is off the front and not within noise
};

// `sweeps` sweeps of `identical` variants with the same true time and one `slowdown` times slower,
// `repeats` rounds each, as markPareto sees them: every variant's times summarized as runSweep
// does, the same errors. A time is true time × the round's drift (lognormal, σ `drift`: shared by
// every render of the round) × its own noise (lognormal, σ `noise`).
SimulatedSweeps simulateSweeps(int sweeps, int identical, double slowdown, int repeats, double drift, double noise, uint64_t seed) {
  std::mt19937_64 rng(seed);
  SimulatedSweeps s;
  s.sweeps = sweeps;
  s.outside.assign(size_t(identical), 0);
  for (int t = 0; t < sweeps; ++t) {
    std::vector<double> roundDrift(static_cast<size_t>(repeats));
    for (double& d : roundDrift) d = std::exp(drift * standardNormal(rng));
    std::vector<VariantResult> v(size_t(identical) + 1);
    for (size_t i = 0; i < v.size(); ++i) {
      std::vector<double> times;
      const double truth = i < size_t(identical) ? 0.1 : 0.1 * slowdown;
      for (int r = 0; r < repeats; ++r) times.push_back(truth * roundDrift[size_t(r)] * std::exp(noise * standardNormal(rng)));
      v[i].timing = summarizeTimes(times, kSweepOrderSeed + i);
      v[i].seconds = v[i].timing.median;
      v[i].errors.flip = 0.25;
    }
    markPareto(v);
    bool any = false;
    for (int i = 0; i < identical; ++i)
      if (!v[size_t(i)].pareto && !v[size_t(i)].withinNoise) { ++s.outside[size_t(i)]; any = true; }
    s.anyIdenticalOutside += any;
    s.slowFlagged += !v.back().pareto && !v.back().withinNoise;
  }
  return s;
}
}  // namespace

// The within-noise rule's two error rates, over 1000 simulated sweeps of the real test's shape
// (four identical variants, one slower, five rounds). False alarms: on a heavily loaded machine
// (each render's time ±20 %, each round's ±15 %), an identical variant is called slower than the
// front in at most 2 % of sweeps, and some identical variant in at most 6 % (the rule is a 95 %
// one per comparison; five repeats make it [min, max] overlap). Power: on a quiet machine (±3 %
// per render), a variant 25 % slower is called slower in at least 99 % of sweeps; under the
// heavy load, one 16 × slower (the real test's) always. Seeded: the same counts every run.
TEST(Compare, WithinNoiseRuleHasItsErrorRatesOverManySweeps) {
  const SimulatedSweeps loaded = simulateSweeps(1000, 4, 16.0, 5, 0.15, 0.20, 1);
  for (size_t i = 0; i < loaded.outside.size(); ++i) EXPECT_LE(loaded.outside[i], 20) << "identical variant " << i << " called slower";
  EXPECT_LE(loaded.anyIdenticalOutside, 60) << "sweeps with an identical variant called slower, of " << loaded.sweeps;
  EXPECT_EQ(loaded.slowFlagged, loaded.sweeps) << "a 16× slower variant, loaded machine";
  const SimulatedSweeps quiet = simulateSweeps(1000, 4, 1.25, 5, 0.02, 0.03, 2);
  EXPECT_GE(quiet.slowFlagged, 990) << "a 25 % slower variant, quiet machine";
  EXPECT_LE(quiet.anyIdenticalOutside, 60) << "quiet machine";
  std::cout << "loaded: " << loaded.anyIdenticalOutside << " of " << loaded.sweeps << " sweeps call an identical variant slower; quiet: "
            << quiet.anyIdenticalOutside << "; a 25 % slower one found in " << quiet.slowFlagged << "\n";
  for (int i : loaded.outside) std::cout << "  loaded, one identical variant called slower in " << i << "\n";
}

TEST(Compare, TimingStatisticsAndRoundOrders) {
  const TimingSummary t = summarizeTimes({5, 1, 4, 2, 3}, 7);
  EXPECT_EQ(t.min, 1);
  EXPECT_EQ(t.median, 3);
  EXPECT_EQ(t.q1, 2);
  EXPECT_EQ(t.q3, 4);
  EXPECT_GE(t.ciLow, 1);
  EXPECT_LE(t.ciHigh, 5);
  EXPECT_LT(t.ciLow, t.ciHigh);
  EXPECT_EQ(summarizeTimes({5, 1, 4, 2, 3}, 7).ciLow, t.ciLow) << "deterministic";
  const TimingSummary one = summarizeTimes({2.5}, 1);
  EXPECT_EQ(one.ciLow, 2.5);
  EXPECT_EQ(one.ciHigh, 2.5);
  // Each round is a permutation, and the rounds differ.
  std::vector<size_t> a = roundOrder(8, 0, 42), b = roundOrder(8, 1, 42);
  EXPECT_NE(a, b);
  std::sort(a.begin(), a.end());
  for (size_t i = 0; i < 8; ++i) EXPECT_EQ(a[i], i);
  EXPECT_EQ(roundOrder(8, 1, 42), b);
}

// Any sweep (R11 item 2): named variants and groups from a file, base overrides under every
// variant and the reference, readable labels, and a technique written as a string varied by its
// keys. A group holds shadow maps × resolutions where a plain product with stencil would not parse.
TEST(Compare, GroupsNamedVariantsAndBaseOverrides) {
  const fs::path dir = outputPath("compare-groups");
  fs::create_directories(dir);
  const std::string file = (dir / "sweep.json").string();
  {
    std::ofstream f(file);
    f << R"({"groups": [{"name": "map", "set": {"lights.key.shadow.technique": "shadowmap"}, "vary": {"lights.key.shadow.resolution": [128, 512]}},
                       {"name": "volumes", "set": {"lights.key.shadow": "stencil"}}],
             "variants": [{"name": "unshadowed", "set": {"lights.key.shadow": "none"}}]})";
  }
  SweepOptions o;
  o.scenePath = sourcePath("scenes/shadows-raytraced.json");  // "shadow": "raytraced", a string
  o.outDir = (dir / "out").string();
  o.repeat = 1;
  o.quiet = true;
  o.groups = loadSweepFile(file);
  o.baseOverrides = {{"film.width", "64"}, {"film.height", "40"}};
  SweepResult r = runSweep(o);
  ASSERT_EQ(r.variants.size(), 4u);
  EXPECT_EQ(r.variants[0].label, "unshadowed");
  EXPECT_EQ(r.variants[1].label, "map: resolution=128");
  EXPECT_EQ(r.variants[2].label, "map: resolution=512");
  EXPECT_EQ(r.variants[3].label, "volumes");
  EXPECT_GT(r.variants[0].errors.flip, r.variants[3].errors.flip) << "stencil volumes are exact, no shadows are not";
  const Image ref = readExrRgb((fs::path(o.outDir) / "reference.exr").string());
  EXPECT_EQ(ref.width, 64) << "base overrides apply to the reference too";
  const Image v = readExrRgb((fs::path(o.outDir) / r.variants[1].exr).string());
  EXPECT_EQ(v.width, 64);
  // A file that names nothing, or an unknown key, is refused with its place.
  {
    std::ofstream f(file);
    f << R"({"variants": [{"name": "x", "sett": {}}]})";
  }
  try {
    (void)loadSweepFile(file);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("set"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("variants[0]"), std::string::npos) << e.what();
  }
}

// The fast FLIP (padded rows, row-wise vertical passes, threads, recycled planes) equals the
// plain per-pixel convolution within 1e-6 per pixel, on a render with edges, gradients and
// shadows, at the film's odd size (borders on every side).
TEST(Metrics, FastFlipEqualsTheStraightforwardOne) {
  const Film a = renderScene(sceneFromText(R"({"glint": 1, "film": {"width": 123, "height": 77},
    "objects": [{"shape": {"type": "sphere"}}, {"shape": {"type": "plane", "size": 6}, "transform": {"translate": [0, -1, 0]}}],
    "lights": [{"type": "spot", "position": [2, 4, 3], "target": [0, 0, 0], "shadow": "raytraced"}, {"type": "ambient", "intensity": 0.1}]})")).film;
  RgbImage test{a.width, a.height, {}}, ref{a.width, a.height, {}};
  for (size_t i = 0; i < a.color.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      test.rgb.push_back(toSrgb(a.color[i][c]));
      ref.rgb.push_back(toSrgb(a.color[i][c] * (0.8f + 0.4f * float((i * 7919) % 13) / 13.0f)));
    }
  const std::vector<float> fast = flipMap(test, ref), plain = flipMapStraightforward(test, ref);
  ASSERT_EQ(fast.size(), plain.size());
  double worst = 0.0, mean = 0.0;
  for (size_t i = 0; i < fast.size(); ++i) {
    worst = std::max(worst, double(std::abs(fast[i] - plain[i])));
    mean += fast[i] / double(fast.size());
  }
  EXPECT_LE(worst, 1e-6);
  EXPECT_GT(mean, 0.01) << "the pair must differ for the test to mean something";
}
