// Textures: storage and mip pyramid, wrap modes, filters (against OpenImageIO's TextureSystem and
// a supersampled reference), UV derivatives under perspective, Perlin noise, height and normal maps.
#include <gtest/gtest.h>

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/texture.h>
#include <fmt/format.h>

#include <bit>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include <tbb/global_control.h>

#include "core/step_code.h"
#include <tbb/parallel_for.h>

#include <atomic>

#include "compare/image_metrics.h"
#include "shading/mip_pyramids.h"
#include "shading/material_eval.h"
#include "test_helpers.h"
#include "texture/perlin.h"
#include "texture/sampler.h"
#include "texture/texture_loader.h"

namespace fs = std::filesystem;
using namespace glint;
using namespace glint::test;

namespace {

std::vector<uint8_t> floatBytes(const std::vector<float>& v) {
  std::vector<uint8_t> b(v.size() * 4);
  std::memcpy(b.data(), v.data(), b.size());
  return b;
}

// A w×h float RGB texture with smooth-ish random content (reproducible).
std::shared_ptr<TextureImage> randomTexture(int w, int h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> v(size_t(w) * h * 3);
  for (float& x : v) x = u(rng);
  return std::make_shared<TextureImage>("random", w, h, 3, TexelFormat::Float, ColorSpace::Linear, floatBytes(v));
}

MipLevel constantLevel(int w, int h, float value) {
  MipLevel l;
  l.width = w;
  l.height = h;
  std::vector<float> v(size_t(w) * h, value);
  l.bytes = floatBytes(v);
  return l;
}

// Writes level 0 of `img` as a float EXR for OpenImageIO's TextureSystem, which builds its own
// pyramid on the fly ("automip": a 2×2 box for power-of-two sizes, as ours).
void writeBaseLevel(const TextureImage& img, const std::string& path) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out);
  const MipLevel& l = img.level(0);
  ASSERT_TRUE(out->open(path, OIIO::ImageSpec(l.width, l.height, img.channels(), OIIO::TypeDesc::FLOAT))) << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, l.bytes.data())) << out->geterror();
  out->close();
}

}  // namespace

TEST(Texture, WrapModes) {
  EXPECT_EQ(wrapTexel(-1, 4, WrapMode::Repeat), 3);
  EXPECT_EQ(wrapTexel(4, 4, WrapMode::Repeat), 0);
  EXPECT_EQ(wrapTexel(-9, 4, WrapMode::Repeat), 3);
  EXPECT_EQ(wrapTexel(-1, 4, WrapMode::Clamp), 0);
  EXPECT_EQ(wrapTexel(7, 4, WrapMode::Clamp), 3);
  // Mirrored repeat: 0 1 2 3 | 3 2 1 0 | 0 1 …
  const int expected[] = {0, 1, 2, 3, 3, 2, 1, 0, 0, 1};
  for (int i = 0; i < 10; ++i) EXPECT_EQ(wrapTexel(i, 4, WrapMode::Mirror), expected[i]) << i;
  EXPECT_EQ(wrapTexel(-1, 4, WrapMode::Mirror), 0);
  EXPECT_EQ(wrapTexel(-5, 4, WrapMode::Mirror), 3);
  // Huge coordinates neither overflow nor lose the wrap.
  auto img = makeCheckerboard("c", 2, 2, 2, 2, Rgb(1), Rgb(0));
  SamplerSettings s;
  s.filter = FilterMode::Nearest;
  EXPECT_TRUE(std::isfinite(sampleTexture(*img, s, Vec2(1e30f, -1e30f)).x));
  EXPECT_EQ(sampleTexture(*img, s, Vec2(std::nanf(""), 0.25f)).x, 1.0f);  // NaN reads texel (0, 0)
}

// Non-power-of-two chain as OpenGL defines it, and the polyphase box preserves the mean exactly
// (each level's mean equals the base mean) for odd sizes too.
TEST(Texture, MipChainNonPowerOfTwoPreservesMean) {
  auto img = randomTexture(13, 5, 7);
  ASSERT_EQ(img->levelCount(), 4);  // 13×5, 6×2, 3×1, 1×1
  EXPECT_FALSE(img->mipsBuilt());   // lazily: nothing yet
  const int sizes[4][2] = {{13, 5}, {6, 2}, {3, 1}, {1, 1}};
  auto mean = [&](int k) {
    const MipLevel& l = img->level(k);
    Vec4 m(0.0f);
    for (int y = 0; y < l.height; ++y)
      for (int x = 0; x < l.width; ++x) m += img->texel(l, x, y);
    return m / float(l.width * l.height);
  };
  Vec4 m0 = mean(0);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(img->level(k).width, sizes[k][0]);
    EXPECT_EQ(img->level(k).height, sizes[k][1]);
  }
  EXPECT_TRUE(img->mipsBuilt());
  // 13 → 6 drops no texel: the odd-size taps cover the whole row (weights sum to 13/13).
  for (int k = 1; k < 4; ++k)
    for (int c = 0; c < 3; ++c) {
      // 5 → 2 and 13 → 6 cover everything; 6 → 3 and 2 → 1 are exact halvings.
      EXPECT_NEAR(mean(k)[c], m0[c], 2e-6f) << "level " << k;
    }
}

// 8-bit sRGB mip levels encode through a table of the curve's steps instead of a pow per
// channel: it must give lround(linearToSrgb(v) · 255) for every value (checked offline over
// every float in [0, 2]: 0 of 1.07 G differ). Here: a sweep, every float around every step,
// and the values the curve clamps.
TEST(Texture, SrgbCodesOfMipLevelsAreTheCurvesRounded) {
  EXPECT_TRUE(srgbCodesFromSteps()) << "the sRGB curve's steps no longer fit the step table: codes computed with pow";
  int stepsSeen = 0;
  uint32_t previous = 0;
  const uint32_t top = std::bit_cast<uint32_t>(1.5f);
  for (uint32_t b = 0; b <= top; b += 4099) {
    const float v = std::bit_cast<float>(b);
    ASSERT_EQ(srgbCodeOfLinear(v), srgbCodeOfLinearDirect(v)) << v;
    const float p = std::bit_cast<float>(previous);
    if (srgbCodeOfLinearDirect(p) != srgbCodeOfLinearDirect(v)) {
      ++stepsSeen;
      for (uint32_t c = previous; c <= b; ++c) ASSERT_EQ(srgbCodeOfLinear(std::bit_cast<float>(c)), srgbCodeOfLinearDirect(std::bit_cast<float>(c))) << std::bit_cast<float>(c);
    }
    previous = b;
  }
  EXPECT_EQ(stepsSeen, 255);
  for (float v : {0.0f, -0.0f, -1.0f, 1.0f, 2.0f, 1e30f, std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                  std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::denorm_min()})
    EXPECT_EQ(srgbCodeOfLinear(v), srgbCodeOfLinearDirect(v)) << v;
}

// core/step_code: the code of bits is the number of steps at or below them, for every bits at
// and around each step, a bucket's first and last bits, steps at a bucket's start, codes whose
// step lies past the top and so are never reached, and code 0 below the first step. A table that
// cannot hold the steps says so: two codes on one step (a jump of two), or steps too close
// together for 2^16 buckets.
TEST(StepCode, CountsTheStepsAtOrBelowEachValue) {
  std::mt19937 rng(5);
  const uint32_t top = 0x3F800000u;  // 1.0f's bits
  for (int trial = 0; trial < 20; ++trial) {
    // Steps 2^17 to 2^23 bits apart from a random start: the last ones often past the top.
    std::vector<uint32_t> step(255);
    uint64_t at = rng() % (1u << 20);
    for (uint32_t& s : step) s = uint32_t(std::min<uint64_t>(at += (1u << 17) + rng() % ((1u << 23) - (1u << 17)), 0x7F800000u));
    if (trial % 2) step[100] = step[100] >> 17 << 17;  // at a bucket's start (the shift is at most 17)
    std::shuffle(step.begin(), step.end(), rng);  // build() must not rely on the order
    StepCode table;
    ASSERT_TRUE(table.build(step, top)) << trial;
    auto counted = [&](uint32_t bits) { return uint32_t(std::count_if(step.begin(), step.end(), [&](uint32_t s) { return s <= bits; })); };
    std::vector<uint32_t> probes = {0, 1, top, top - 1};
    for (uint32_t s : step)
      for (uint32_t d : {0u, 1u, 2u})
        for (uint32_t b : {s - d, s + d})
          if (b <= top) probes.push_back(b);
    for (uint32_t k = 0; k <= (top >> table.shift); k += 7) probes.insert(probes.end(), {k << table.shift, (k << table.shift) + (1u << table.shift) - 1});
    size_t wrong = 0;
    for (uint32_t b : probes)
      if (b <= top && stepCode(table.bucket.data(), table.shift, b) != counted(b) && ++wrong <= 5)
        ADD_FAILURE() << "trial " << trial << ", bits " << b << ": code " << stepCode(table.bucket.data(), table.shift, b) << ", steps at or below " << counted(b);
    EXPECT_EQ(wrong, 0u) << trial;
  }
  std::vector<uint32_t> step(255);
  for (size_t c = 0; c < step.size(); ++c) step[c] = uint32_t(c + 1) * 200;
  StepCode table;
  EXPECT_TRUE(table.build(step, 60000));  // a top small enough for buckets of one bits each
  step[7] = step[6];  // codes 7 and 8 on one step
  EXPECT_FALSE(table.build(step, 60000));
  EXPECT_TRUE(table.bucket.empty());
  for (size_t c = 0; c < step.size(); ++c) step[c] = 0x30000000u + uint32_t(c) * 3;  // 3 bits apart: 2^2-bit buckets up to 1.0f
  EXPECT_FALSE(table.build(step, top));
}

// Every built level is the box filter of the level above it, texel by texel, summed in the
// order the module documents (rows of taps, then columns; halveTaps' weights, restated here)
// and stored as each format stores it; and the same bytes on one thread or two.
TEST(Texture, MipLevelsAreTheBoxFilterOfTheLevelAbove) {
  struct Taps { int first, count; float w[3]; };
  auto taps = [](int n, int i) -> Taps {
    if (n == 1) return {0, 1, {1.0f, 0.0f, 0.0f}};
    if (n % 2 == 0) return {2 * i, 2, {0.5f, 0.5f, 0.0f}};
    const float inv = 1.0f / float(n);
    return {2 * i, 3, {float(n / 2 - i) * inv, float(n / 2) * inv, float(i + 1) * inv}};
  };
  auto encode = [](const TextureImage& img, const Vec4& v, uint8_t* p) {
    const int n = img.channels();
    const float c[4] = {v.x, n == 2 ? v.w : v.y, v.z, v.w};
    for (int k = 0; k < n; ++k) {
      const bool alpha = k == 3 || (n == 2 && k == 1);
      if (img.format() == TexelFormat::U8)
        p[k] = img.colorSpace() == ColorSpace::Srgb && !alpha ? uint8_t(srgbCodeOfLinearDirect(c[k])) : uint8_t(std::lround(std::clamp(c[k], 0.0f, 1.0f) * 255.0f));
      else if (img.format() == TexelFormat::Half) {
        const uint16_t bits = Imath::half(c[k]).bits();
        std::memcpy(p + 2 * k, &bits, 2);
      } else std::memcpy(p + 4 * k, &c[k], 4);
    }
  };
  std::mt19937 rng(11);
  int levelsChecked = 0;
  for (TexelFormat f : {TexelFormat::U8, TexelFormat::Half, TexelFormat::Float})
    for (ColorSpace space : {ColorSpace::Srgb, ColorSpace::Linear})
      for (int channels = 1; channels <= 4; ++channels)
        for (auto [w, h] : {std::pair{13, 5}, {64, 32}, {37, 23}, {1, 8}, {300, 7}, {100, 60}, {194, 4}}) {
          if (f != TexelFormat::U8 && space == ColorSpace::Srgb) continue;
          std::vector<uint8_t> bytes(size_t(w) * size_t(h) * size_t(channels) * texelBytes(f));
          if (f == TexelFormat::U8) for (uint8_t& b : bytes) b = uint8_t(rng());
          else if (f == TexelFormat::Half)
            for (size_t i = 0; i < bytes.size() / 2; ++i) { const uint16_t b = Imath::half(float(rng() % 4096) / 1024.0f).bits(); std::memcpy(&bytes[2 * i], &b, 2); }
          else for (size_t i = 0; i < bytes.size() / 4; ++i) { const float v = float(rng() % 100000) / 7919.0f; std::memcpy(&bytes[4 * i], &v, 4); }
          std::vector<std::vector<uint8_t>> built[2];
          for (int threads : {1, 2}) {
            tbb::global_control control(tbb::global_control::max_allowed_parallelism, size_t(threads));
            TextureImage img("mips", w, h, channels, f, space, bytes);
            for (int k = 1; k < img.levelCount(); ++k) {
              const MipLevel& src = img.level(k - 1);
              const MipLevel& dst = img.level(k);
              ASSERT_EQ(dst.width, std::max(1, src.width / 2));
              ASSERT_EQ(dst.height, std::max(1, src.height / 2));
              std::vector<uint8_t> expected(dst.bytes.size());
              const size_t stride = size_t(channels) * texelBytes(f);
              for (int y = 0; y < dst.height; ++y)
                for (int x = 0; x < dst.width; ++x) {
                  const Taps ty = taps(src.height, y), tx = taps(src.width, x);
                  Vec4 sum(0.0f);
                  for (int j = 0; j < ty.count; ++j)
                    for (int i = 0; i < tx.count; ++i) sum += (ty.w[j] * tx.w[i]) * img.texel(src, tx.first + i, ty.first + j);
                  encode(img, sum, &expected[(size_t(y) * size_t(dst.width) + size_t(x)) * stride]);
                }
              ASSERT_TRUE(expected == dst.bytes) << "level " << k << " of " << w << "×" << h << ", " << channels << " channels, format " << int(f) << ", space " << int(space);
              built[threads - 1].push_back(dst.bytes);
              ++levelsChecked;
            }
          }
          EXPECT_TRUE(built[0] == built[1]) << w << "×" << h;
        }
  EXPECT_GT(levelsChecked, 200);
}

// A frame builds the pyramids its materials will read before its tiles run, in every kind of
// binding the shading reads, and only those: a bilinear or nearest lookup never needs one, nor
// the alpha mask, which reads its map at level 0.
TEST(Texture, FramesBuildThePyramidsTheirMaterialsRead) {
  Scene scene;
  for (int i = 0; i < 7; ++i) {
    Texture t;
    t.name = fmt::format("t{}", i);  // not "t" + std::to_string(i): GCC 12's false -Wrestrict (bug 105329)
    if (i < 6) t.image = randomTexture(16, 8, uint32_t(i));
    else t.kind = TextureKind::Noise;  // no image
    scene.textures.push_back(std::move(t));
  }
  auto bind = [](int texture, FilterMode f) {
    TextureBinding b;
    b.texture = texture;
    b.sampler.filter = f;
    return b;
  };
  Material a, b;
  a.maps[kMapDiffuse] = bind(0, FilterMode::Trilinear);
  a.maps[kMapSpecular] = bind(1, FilterMode::Bilinear);
  a.normalMap = bind(2, FilterMode::Anisotropic);
  b.pbr.baseColor = bind(3, FilterMode::Ewa);
  b.alphaMap = bind(4, FilterMode::NearestMip);
  b.heightMap = bind(5, FilterMode::Nearest);
  b.maps[kMapAmbient] = bind(6, FilterMode::Trilinear);  // noise: no image
  b.maps[kMapEmission] = bind(0, FilterMode::Trilinear);  // shared with a
  scene.materials = {a, b};
  EXPECT_EQ(buildMipPyramids(scene), 3);
  for (int i : {0, 2, 3}) EXPECT_TRUE(scene.textures[size_t(i)].image->mipsBuilt()) << i;
  for (int i : {1, 4, 5}) EXPECT_FALSE(scene.textures[size_t(i)].image->mipsBuilt()) << i;  // 4: the alpha map, read at level 0
  EXPECT_EQ(buildMipPyramids(scene), 0);  // built once
}

TEST(Texture, SrgbDecodeAndColorSpaces) {
  const std::string path = outputPath("tex_srgb.png");
  {
    std::vector<uint8_t> px = {0, 128, 255, 64};
    auto out = OIIO::ImageOutput::create(path);
    OIIO::ImageSpec spec(4, 1, 1, OIIO::TypeDesc::UINT8);
    ASSERT_TRUE(out->open(path, spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    out->close();
  }
  SourceLocation where{"test", 1, 1, "textures.t"};
  auto colour = loadTextureImage(path, ColorSpaceRequest::Auto, true, where);
  auto data = loadTextureImage(path, ColorSpaceRequest::Auto, false, where);
  EXPECT_EQ(colour->format(), TexelFormat::U8);  // kept 8-bit, decoded per fetch
  EXPECT_NEAR(colour->texel(colour->level(0), 1, 0).x, std::pow((128 / 255.0 + 0.055) / 1.055, 2.4), 1e-6);
  EXPECT_FLOAT_EQ(data->texel(data->level(0), 1, 0).x, 128.0f / 255.0f);
  EXPECT_EQ(colour->texel(colour->level(0), 2, 0).x, 1.0f);
  EXPECT_EQ(colour->texel(colour->level(0), 0, 0).x, 0.0f);
  // sRGB round trip of the encoder used for 8-bit mip levels.
  for (int i = 0; i < 256; ++i) EXPECT_EQ(std::lround(linearToSrgb(srgbToLinear(i / 255.0f)) * 255.0f), i);
}

TEST(Texture, CorruptAndMissingFilesNameTheFile) {
  SourceLocation where{"scene.json", 3, 7, "textures.t.file"};
  const std::string good = outputPath("tex_good.png");
  {
    std::vector<uint8_t> px(64 * 64 * 3, 200);
    auto out = OIIO::ImageOutput::create(good);
    ASSERT_TRUE(out->open(good, OIIO::ImageSpec(64, 64, 3, OIIO::TypeDesc::UINT8)));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    out->close();
  }
  const std::string truncated = outputPath("tex_truncated.png");
  {
    std::ifstream in(good, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  for (const std::string& p : {truncated, outputPath("tex_missing.png")}) {
    try {
      loadTextureImage(p, ColorSpaceRequest::Auto, true, where);
      ADD_FAILURE() << p << " loaded";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("scene.json:3:7"), std::string::npos) << e.what();
    }
  }
}

// The same texture, UVs and derivatives through OpenImageIO's TextureSystem (its own automatic
// pyramid), on a square texture. Bilinear must agree to float rounding (1e-5); trilinear with isotropic footprints
// (where OpenGL's ρ and OIIO's filter width coincide) to 1e-5 per level, see below.
// (Non-square textures differ: OIIO picks their level by another rule than OpenGL's ρ.)
TEST(Texture, BilinearAndTrilinearAgreeWithOpenImageIO) {
  auto img = randomTexture(64, 64, 11);
  const std::string path = outputPath("tex_base.exr");
  writeBaseLevel(*img, path);
  // The process-wide shared TextureSystem, never destroyed: Debian's OIIO 2.4 frees a private one
  // with a mismatched sized delete inside the library (AddressSanitizer reports it).
  OIIO::TextureSystem* ts = OIIO::TextureSystem::create(true);
  ts->attribute("automip", 1);
  OIIO::TextureOpt opt;
  opt.swrap = opt.twrap = OIIO::TextureOpt::WrapPeriodic;
  opt.interpmode = OIIO::TextureOpt::InterpBilinear;
  opt.conservative_filter = false;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.5f, 1.5f);
  const OIIO::ustring name(path);
  SamplerSettings s;
  double worstBilinear = 0.0, worstTrilinear = 0.0;
  for (int i = 0; i < 400; ++i) {
    Vec2 uv(u(rng), u(rng));
    float theirs[3];
    // Bilinear on level 0.
    opt.mipmode = OIIO::TextureOpt::MipModeNoMIP;
    ASSERT_TRUE(ts->texture(name, opt, uv.x, uv.y, 0, 0, 0, 0, 3, theirs)) << ts->geterror();
    s.filter = FilterMode::Bilinear;
    Vec4 ours = sampleTexture(*img, s, uv);
    for (int c = 0; c < 3; ++c) worstBilinear = std::max(worstBilinear, double(std::abs(ours[c] - theirs[c])));
    // Trilinear: an isotropic footprint of 2^λ texels along both axes. At integer λ the two must
    // agree; between levels OpenGL (and Glint) blend linearly in λ while OIIO blends linearly in
    // the footprint width, so ours must equal OIIO's levels d and d+1 blended by λ − d.
    const float lambda = 5.0f * float(i) / 400.0f;
    const int d = int(std::floor(lambda));
    const float f = lambda - float(d);
    auto oiioAt = [&](float l, float* res) {
      const float texels = std::exp2(l);
      ASSERT_TRUE(ts->texture(name, opt, uv.x, uv.y, texels / 64.0f, 0, 0, texels / 64.0f, 3, res)) << ts->geterror();
    };
    opt.mipmode = OIIO::TextureOpt::MipModeTrilinear;
    float lo[3], hi[3];
    oiioAt(float(d), lo);
    oiioAt(float(d + 1), hi);
    const float texels = std::exp2(lambda);
    s.filter = FilterMode::Trilinear;
    ours = sampleTexture(*img, s, uv, {Vec2(texels / 64.0f, 0.0f), Vec2(0.0f, texels / 64.0f)});
    for (int c = 0; c < 3; ++c) worstTrilinear = std::max(worstTrilinear, double(std::abs(ours[c] - ((1.0f - f) * lo[c] + f * hi[c]))));
  }
  EXPECT_LT(worstBilinear, 1e-5);
  EXPECT_LT(worstTrilinear, 1e-5);
  RecordProperty("worst_bilinear", fmt::format("{:.3g}", worstBilinear));
  RecordProperty("worst_trilinear", fmt::format("{:.3g}", worstTrilinear));
}

// The lecture's 2×2 checkerboard spread on a rectangle: nearest shows four sharp squares (only
// the two texel values, changing exactly at the middle); bilinear a smooth blend (values in
// between, monotone across the middle).
TEST(Texture, TwoByTwoCheckerboardNearestVersusBilinear) {
  const std::string scene = R"({"glint": 1, "film": {"width": 64, "height": 64, "background": 0.5},
    "camera": {"type": "orthographic", "height": 2, "near": 0.1, "far": 10, "look_at": {"eye": [0, 5, 0], "target": [0, 0, 0], "up": [0, 0, -1]}},
    "textures": {"c": {"type": "checker", "resolution": 2, "squares": 2}},
    "materials": {"m": {"ambient": 0, "specular": 0, "diffuse": {"texture": "c", "filter": "nearest", "wrap": "clamp"}}},
    "objects": [{"shape": {"type": "plane", "size": 2}, "material": "m"}],
    "lights": [{"type": "directional", "direction": [0, -1, 0]}]})";
  RenderResult nearest = renderText(scene);
  Scene sb = sceneFromText(scene, {"materials.m.diffuse.filter=bilinear"});
  RenderResult bilinear = renderScene(sb);
  int distinctNearest = 0;
  for (const Rgb& c : nearest.film.color) {
    ASSERT_TRUE(c.x == 0.0f || c.x == 1.0f) << c.x;
  }
  // Quadrants: the top-left pixel's colour fills exactly the top-left 32×32 square.
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const bool a = ((x < 32) == (y < 32));
      ASSERT_EQ(nearest.film.color[nearest.film.index(x, y)].x, a ? nearest.film.color[0].x : 1.0f - nearest.film.color[0].x) << x << "," << y;
      distinctNearest += 0;
    }
  // Bilinear: along the middle of the top row of squares, values rise or fall monotonically
  // between the texel centres (x = 16 … 48) with many distinct values in between.
  const int y = 16;
  std::set<float> values;
  float prev = bilinear.film.color[bilinear.film.index(16, y)].x;
  const float first = prev, last = bilinear.film.color[bilinear.film.index(47, y)].x;
  ASSERT_NE(first, last);
  const float sign = last > first ? 1.0f : -1.0f;
  for (int x = 17; x < 48; ++x) {
    float v = bilinear.film.color[bilinear.film.index(x, y)].x;
    EXPECT_GE(sign * (v - prev), 0.0f) << x;
    values.insert(v);
    prev = v;
  }
  EXPECT_GT(values.size(), 25u);
  (void)distinctNearest;
}

// Minification: a checkerboard far away converges to its mean with trilinear filtering; with
// nearest it aliases (pixels stay at the extremes).
TEST(Texture, TrilinearConvergesToTheMeanFarAway) {
  auto img = makeCheckerboard("c", 256, 256, 32, 32, Rgb(1), Rgb(0));
  SamplerSettings tri;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 100; ++i) {
    const Vec2 uv(u(rng), u(rng));
    // A footprint of 512 texels: beyond the last level (1×1, the exact mean 0.5).
    Vec4 v = sampleTexture(*img, tri, uv, {Vec2(2.0f, 0.0f), Vec2(0.0f, 2.0f)});
    EXPECT_NEAR(v.x, 0.5f, 1e-6f);
    // 32 texels: level 5 has 8×8-texel cells averaged to 0.5 exactly.
    v = sampleTexture(*img, tri, uv, {Vec2(32.0f / 256, 0.0f), Vec2(0.0f, 32.0f / 256)});
    EXPECT_NEAR(v.x, 0.5f, 1e-6f);
  }
}

// Derivatives under perspective: a texture whose level k holds the constant k makes trilinear
// filtering return λ itself; compare it per pixel with λ computed independently from ray
// differentials (the UVs where the neighbouring pixels' rays meet the plane).
TEST(Texture, LevelOfDetailMatchesRayDifferentialsUnderPerspective) {
  const std::string text = R"({"glint": 1, "film": {"width": 96, "height": 64, "background": 0},
    "camera": {"fov": 60, "near": 0.1, "far": 100, "look_at": {"eye": [0, 1, 2], "target": [0, 0, -3]}},
    "textures": {"t": {"type": "checker", "resolution": 256}},
    "materials": {"m": {"ambient": 1, "diffuse": 0, "specular": 0, "emission": 0, "ambient": {"texture": "t", "filter": "trilinear"}}},
    "objects": [{"shape": {"type": "plane", "size": 20}, "material": "m"}],
    "lights": [{"type": "ambient", "intensity": 1}]})";
  // Duplicate "ambient" keys are an error: build the material without it.
  std::string fixed = text;
  fixed.replace(fixed.find(R"("ambient": 1, )"), std::string(R"("ambient": 1, )").size(), "");
  Scene scene = sceneFromText(fixed);
  std::vector<MipLevel> levels;
  for (int k = 0, s = 256; k < 9; ++k, s /= 2) levels.push_back(constantLevel(s, s, float(k)));
  scene.textures[0].image = std::make_shared<TextureImage>("lod", 1, TexelFormat::Float, ColorSpace::Linear, std::move(levels));
  RenderResult r = renderScene(scene);
  // Independent λ: camera rays through pixel centres, intersected with y = 0; the plane maps
  // x ∈ [−10, 10] → u ∈ [0, 1] and z ∈ [−10, 10] → v ∈ [0, 1].
  const DVec3 eye(0, 1, 2), target(0, 0, -3);
  const DVec3 f = glm::normalize(target - eye), right = glm::normalize(glm::cross(f, DVec3(0, 1, 0))), up = glm::cross(right, f);
  const double tanHalf = std::tan(glm::radians(30.0)), aspect = 96.0 / 64.0;
  auto uvAt = [&](double px, double py) {
    const double sx = (2.0 * px / 96.0 - 1.0) * tanHalf * aspect, sy = (1.0 - 2.0 * py / 64.0) * tanHalf;
    const DVec3 d = f + sx * right + sy * up;
    const double t = -eye.y / d.y;
    const DVec3 p = eye + t * d;
    return glm::dvec2((p.x + 10.0) / 20.0, (p.z + 10.0) / 20.0);
  };
  int checked = 0;
  double worst = 0.0;
  for (int y = 40; y < 64; y += 3)
    for (int x = 2; x < 94; x += 7) {
      // Central differences of the exact mapping at the pixel centre.
      const double cx = x + 0.5, cy = y + 0.5, h = 1e-3;
      const glm::dvec2 dx = (uvAt(cx + h, cy) - uvAt(cx - h, cy)) / (2 * h) * 256.0;
      const glm::dvec2 dy = (uvAt(cx, cy + h) - uvAt(cx, cy - h)) / (2 * h) * 256.0;
      const double lambda = std::log2(std::max(glm::length(dx), glm::length(dy)));
      if (lambda <= 0.05 || lambda >= 7.95) continue;  // clamped ends
      const float got = r.film.color[r.film.index(x, y)].x;
      worst = std::max(worst, std::abs(got - lambda));
      ++checked;
    }
  EXPECT_GT(checked, 40);
  EXPECT_LT(worst, 2e-3) << "λ from the shade pass's analytic derivatives vs ray differentials";
}

// Anisotropic filtering is measurably closer than trilinear to the 16×16-supersampled reference
// on the grazing checkerboard scene; nearest (no filtering) is the worst.
TEST(Texture, AnisotropicBeatsTrilinearAgainstSupersampledReference) {
  const std::string path = sourcePath("scenes/textures-filtering.json");
  auto render = [&](std::vector<std::string> defines) {
    ParseOptions o;
    for (const auto& d : defines) o.overrides.push_back(parseOverride(d));
    return renderScene(loadScene(path, o)).film;
  };
  Film ref = render({"render.supersample=16", "materials.floor.diffuse.filter=bilinear"});
  auto rmse = [&](const std::string& filter) {
    Film f = render({"materials.floor.diffuse.filter=" + filter});
    double sum = 0.0;
    for (size_t i = 0; i < f.color.size(); ++i) {
      Rgb d = f.color[i] - ref.color[i];
      sum += glm::dot(d, d) / 3.0;
    }
    return std::sqrt(sum / double(f.color.size()));
  };
  const double nearest = rmse("nearest"), trilinear = rmse("trilinear"), aniso = rmse("anisotropic"), ewa = rmse("ewa");
  RecordProperty("rmse", fmt::format("nearest {:.4f} trilinear {:.4f} anisotropic {:.4f} ewa {:.4f}", nearest, trilinear, aniso, ewa));
  EXPECT_LT(trilinear, nearest);
  EXPECT_LT(aniso, 0.5 * trilinear);
  EXPECT_LT(ewa, trilinear);
}

TEST(Perlin, ZeroAtLatticeBoundedContinuousDeterministic) {
  PerlinNoise a(42), b(42), c(43);
  for (int i = -5; i <= 5; ++i)
    for (int j = -5; j <= 5; ++j) {
      EXPECT_EQ(a.noise1(float(i)), 0.0f);
      EXPECT_EQ(a.noise2(float(i), float(j)), 0.0f);
      EXPECT_EQ(a.noise3(float(i), float(j), 3.0f), 0.0f);
    }
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-50.0f, 50.0f);
  float maxAbs[3] = {0, 0, 0};
  int differ = 0;
  for (int i = 0; i < 20000; ++i) {
    Vec3 p(u(rng), u(rng), u(rng));
    for (int d = 1; d <= 3; ++d) {
      float v = a.noise(p, d);
      maxAbs[d - 1] = std::max(maxAbs[d - 1], std::abs(v));
      ASSERT_EQ(v, b.noise(p, d));  // same seed, same noise
      differ += v != c.noise(p, d);
      // Continuity: the gradient is bounded (|∇| ≤ a few), so a step of 1e-3 changes little.
      Vec3 q = p + Vec3(1e-3f);
      ASSERT_LT(std::abs(a.noise(q, d) - v), 1e-2f);
    }
  }
  EXPECT_LE(maxAbs[0], 0.5f);
  EXPECT_LE(maxAbs[1], std::sqrt(2.0f) / 2.0f);
  EXPECT_LE(maxAbs[2], std::sqrt(3.0f) / 2.0f);
  EXPECT_GT(maxAbs[2], 0.2f);  // not trivially flat
  EXPECT_GT(differ, 50000);    // another seed gives other noise
  // The lecture's fractal sum is expressible and within its bound.
  FractalNoise f;
  f.noise = PerlinNoise(7);
  f.dimensions = 2;
  f.octaves = {{0.3f, 2.0f}, {1.0f, 1.0f}, {2.0f, 0.3f}, {4.0f, 0.1f}};
  for (int i = 0; i < 1000; ++i) EXPECT_LE(std::abs(f(Vec3(u(rng), u(rng), 0.0f))), f.bound());
}

// The lecture's height-map normals against the analytic normal of h = A·sin(2πu)·sin(2πv).
TEST(Texture, HeightMapNormalsMatchAnalyticHeightField) {
  const int n = 1024;
  const float A = 0.02f;  // height in UV units
  std::vector<float> v(size_t(n) * n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x)
      v[size_t(y) * n + x] = std::sin(2.0f * float(M_PI) * (x + 0.5f) / n) * std::sin(2.0f * float(M_PI) * (y + 0.5f) / n);
  Scene scene;
  Texture t;
  t.image = std::make_shared<TextureImage>("h", n, n, 1, TexelFormat::Float, ColorSpace::Linear, floatBytes(v));
  scene.textures.push_back(t);
  Material m;
  m.heightMap.texture = 0;
  m.heightMap.sampler.filter = FilterMode::Bilinear;
  m.heightStrength = A;
  SurfaceFrame frame;
  frame.dpdu = Vec3(1, 0, 0);  // the UV plane itself: u along x, v along y, normal z
  frame.dpdv = Vec3(0, 1, 0);
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  double worstDegrees = 0.0;
  for (int i = 0; i < 500; ++i) {
    TexturePoint tp;
    tp.uv = Vec2(u(rng), u(rng));
    Vec3 got = mapNormal(scene, m, tp, frame, Vec3(0, 0, 1));
    const double k = 2.0 * M_PI;
    const double hu = A * k * std::cos(k * tp.uv.x) * std::sin(k * tp.uv.y), hv = A * k * std::sin(k * tp.uv.x) * std::cos(k * tp.uv.y);
    glm::dvec3 want = glm::normalize(glm::dvec3(-hu, -hv, 1.0));
    double angle = glm::degrees(std::acos(std::clamp(glm::dot(want, glm::dvec3(got)), -1.0, 1.0)));
    worstDegrees = std::max(worstDegrees, angle);
  }
  // One-sided differences over one texel: error O(ε) = O(1/1024) of the slope (≤ 7°).
  EXPECT_LT(worstDegrees, 0.1);
  RecordProperty("worst_degrees", fmt::format("{:.4f}", worstDegrees));
}

// A flat normal map (0.5, 0.5, 1) leaves the normal unchanged; a tilted one bends it towards
// +u (red) and the image's top (green), OpenGL/glTF convention.
TEST(Texture, NormalMapConvention) {
  Scene scene;
  auto tex = [&](Rgb c) {
    Texture t;
    t.image = makeCheckerboard("n", 1, 1, 1, 1, c, c);
    scene.textures.push_back(t);
    return int(scene.textures.size() - 1);
  };
  Material m;
  SurfaceFrame frame;
  frame.dpdu = Vec3(1, 0, 0);
  frame.dpdv = Vec3(0, -1, 0);  // v grows down the image: the image's top is +y
  m.normalMap.texture = tex(Rgb(0.5f, 0.5f, 1.0f));
  Vec3 n = mapNormal(scene, m, {}, frame, Vec3(0, 0, 1));
  EXPECT_NEAR(n.z, 1.0f, 1e-6f);
  m.normalMap.texture = tex(Rgb(1.0f, 0.5f, 0.5f));  // (1, 0, 0): along +u
  n = mapNormal(scene, m, {}, frame, Vec3(0, 0, 1));
  EXPECT_NEAR(n.x, 1.0f, 1e-6f);
  m.normalMap.texture = tex(Rgb(0.5f, 1.0f, 0.5f));  // (0, 1, 0): towards the image's top
  n = mapNormal(scene, m, {}, frame, Vec3(0, 0, 1));
  EXPECT_NEAR(n.y, 1.0f, 1e-6f);
}

TEST(TextureParser, UnknownTextureUnusedAndConflicts) {
  const std::string base = R"({"glint": 1, "textures": {"checker": {"type": "checker"}, "spare": {"type": "checker"}},
    "materials": {"m": {"diffuse": {"texture": "checkr"}}}})";
  try {
    sceneFromText(base);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean \"checker\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("materials.m.diffuse.texture"), std::string::npos) << e.what();
  }
  Scene s = sceneFromText(R"({"glint": 1, "textures": {"checker": {"type": "checker"}, "spare": {"type": "checker"}},
    "materials": {"m": {"diffuse": {"texture": "checker", "filter": "ewa", "wrap_u": "mirror"}}}})");
  ASSERT_EQ(s.textures.size(), 1u);  // "spare" is not loaded
  EXPECT_EQ(s.materials[0].maps[kMapDiffuse].sampler.filter, FilterMode::Ewa);
  EXPECT_EQ(s.materials[0].maps[kMapDiffuse].sampler.wrapU, WrapMode::Mirror);
  EXPECT_EQ(s.materials[0].maps[kMapDiffuse].sampler.wrapV, WrapMode::Repeat);
  bool warned = false;
  for (const auto& w : s.warnings.messages) warned |= w.find("\"spare\" is never used") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_THROW(sceneFromText(R"({"glint": 1, "textures": {"c": {"type": "checker"}},
    "materials": {"m": {"normal_map": {"texture": "c"}, "height_map": {"texture": "c"}}}})"), InputError);
  EXPECT_THROW(sceneFromText(R"({"glint": 1, "textures": {"c": {"type": "checker"}},
    "materials": {"m": {"diffuse": {"texture": "c", "filtr": "ewa"}}}})"), InputError);
}

// Look-up tables: linear between entry centres, clamped beyond; 3D tables indexed by direction.
TEST(Texture, LookupTablesInterpolateAndClamp) {
  LookupTable t;
  t.dims = 1;
  t.size[0] = 4;
  t.values = {0.0f, 1.0f, 3.0f, 7.0f};
  EXPECT_FLOAT_EQ(t.sample(Vec3(0.125f, 0, 0)).x, 0.0f);  // first entry centre
  EXPECT_FLOAT_EQ(t.sample(Vec3(0.375f, 0, 0)).x, 1.0f);
  EXPECT_FLOAT_EQ(t.sample(Vec3(0.5f, 0, 0)).x, 2.0f);    // halfway between 1 and 3
  EXPECT_FLOAT_EQ(t.sample(Vec3(-5.0f, 0, 0)).x, 0.0f);   // clamped
  EXPECT_FLOAT_EQ(t.sample(Vec3(1.0f, 0, 0)).x, 7.0f);
  EXPECT_FLOAT_EQ(t.sample(Vec3(std::nanf(""), 0, 0)).x, 0.0f);
  // 3D: a table of x + 10y + 100z (trilinear reproduces an affine function exactly inside).
  LookupTable c;
  c.dims = 3;
  c.size[0] = c.size[1] = c.size[2] = 5;
  for (int z = 0; z < 5; ++z)
    for (int y = 0; y < 5; ++y)
      for (int x = 0; x < 5; ++x) c.values.push_back(float(x + 10 * y + 100 * z));
  const Vec3 p(0.37f, 0.52f, 0.71f);
  const Vec3 idx = p * 5.0f - 0.5f;
  EXPECT_NEAR(c.sample(p).x, idx.x + 10 * idx.y + 100 * idx.z, 1e-3f);
  // Bound to a term and indexed by the reflection direction, in a whole scene.
  Scene s = loadScene(sourcePath("scenes/textures-lut.json"));
  const Material* lut = nullptr;
  for (const Material& m : s.materials) if (m.name == "lut") lut = &m;
  ASSERT_TRUE(lut);
  ASSERT_EQ(s.textures[size_t(lut->maps[kMapEmission].texture)].kind, TextureKind::Table);
  EXPECT_EQ(lut->maps[kMapEmission].coordinates, TexCoordSource::Reflection);
  RenderResult r = renderScene(s);
  float brightest = 0.0f;
  for (const Rgb& px : r.film.color) brightest = std::max(brightest, px.x);
  EXPECT_GT(brightest, 0.8f);  // the table's highlight shows
}

TEST(TextureParser, TablesAndBakedNoise) {
  EXPECT_THROW(sceneFromText(R"({"glint": 1, "textures": {"t": {"type": "table", "size": [2, 2], "values": [1, 2, 3]}},
    "materials": {"m": {"diffuse": {"texture": "t"}}}})"), InputError);  // 3 values for 4 entries
  Scene s = sceneFromText(R"({"glint": 1, "textures": {"n": {"type": "noise", "dimensions": 2, "frequency": 4, "bake": 64}},
    "materials": {"m": {"diffuse": {"texture": "n", "filter": "trilinear"}}}})");
  ASSERT_EQ(s.textures[0].kind, TextureKind::Image);
  ASSERT_EQ(s.textures[0].image->width(), 64);
  // Baked texels are the noise at the texel centres.
  PerlinNoise p(0);
  const MipLevel& l = s.textures[0].image->level(0);
  EXPECT_FLOAT_EQ(s.textures[0].image->texel(l, 5, 9).x, 0.5f + 0.5f * p.noise2(4.0f * 5.5f / 64, 4.0f * 9.5f / 64));
}

// Hostile derivatives and coordinates (huge, infinite, NaN) through every filter: finite results
// within the texture's range, no hang (the EWA loop is bounded).
TEST(Texture, HostileDerivativesStayFiniteInEveryFilter) {
  auto img = makeCheckerboard("c", 64, 64, 8, 8, Rgb(1), Rgb(0));
  const float inf = std::numeric_limits<float>::infinity(), nan = std::nanf("");
  const std::vector<Vec2> values = {Vec2(0.0f), Vec2(1e-30f, 0.0f), Vec2(1e30f, 1e-30f), Vec2(inf, 0.0f), Vec2(nan, 1.0f), Vec2(3e38f, 3e38f), Vec2(-1e20f, 5.0f)};
  for (int f = 0; f <= int(FilterMode::Ewa); ++f)
    for (WrapMode w : {WrapMode::Repeat, WrapMode::Clamp, WrapMode::Mirror}) {
      SamplerSettings s;
      s.filter = FilterMode(f);
      s.wrapU = s.wrapV = w;
      for (const Vec2& uv : values)
        for (const Vec2& dx : values)
          for (const Vec2& dy : values) {
            Vec4 v = sampleTexture(*img, s, uv, {dx, dy});
            ASSERT_TRUE(std::isfinite(v.x) && v.x >= -1e-6f && v.x <= 1.0f + 1e-6f) << "filter " << f << " value " << v.x;
          }
    }
}

// The pyramid is built by whichever thread first needs a level above 0, while others may be
// reading level 0: many threads sampling a fresh texture at once must all see valid levels
// (AddressSanitizer caught level 0 moving under readers when the pyramid was appended).
TEST(Texture, ConcurrentFirstUseBuildsThePyramidOnce) {
  // Many fresh textures: each round has one window (the start of the build) for the race.
  for (int round = 0; round < 3000; ++round) {
    auto img = randomTexture(32, 16, uint32_t(round));
    std::atomic<int> bad{0};
    tbb::parallel_for(0, 64, [&](int i) {
      SamplerSettings s;
      s.filter = i % 2 ? FilterMode::Trilinear : FilterMode::Bilinear;
      const float t = std::exp2(float(i % 6)) / 32.0f;
      Vec4 v = sampleTexture(*img, s, Vec2(float(i) * 0.001f, 0.3f), {Vec2(t, 0.0f), Vec2(0.0f, t)});
      if (!(v.x >= 0.0f && v.x <= 1.0f)) ++bad;
    });
    ASSERT_EQ(bad.load(), 0);
    EXPECT_TRUE(img->mipsBuilt());
  }
}

// The shade batch's lane-wise lookups must give exactly what one lookup per pixel gives: every
// format, channel count, filter, wrap and bias, level sizes that are not powers of two, and lanes
// with hostile coordinates and derivatives mixed among ordinary ones. Bits are compared (NaN,
// from a texel that holds one, only as NaN).
// The lane lookups number a level's texels in 32 bits, so a level of more than 2^32 texels is
// refused when the image is made (nothing is read: the texel bytes may be empty here).
TEST(Texture, ALevelHoldsAtMostTwoToThe32Texels) {
  EXPECT_NO_THROW(TextureImage("edge", 65536, 65536, 1, TexelFormat::U8, ColorSpace::Linear, {}));
  EXPECT_THROW(TextureImage("over", 65537, 65536, 1, TexelFormat::U8, ColorSpace::Linear, {}), std::invalid_argument);
  EXPECT_THROW(TextureImage("over", 1 << 30, 5, 4, TexelFormat::Float, ColorSpace::Linear, {}), std::invalid_argument);
  std::vector<MipLevel> chain(1);  // refused for its size before its missing levels
  chain[0].width = 1 << 17;
  chain[0].height = 1 << 16;
  try {
    TextureImage("over", 1, TexelFormat::U8, ColorSpace::Linear, std::move(chain));
    ADD_FAILURE() << "a 2^33-texel level was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("2^32"), std::string::npos) << e.what();
  }
}

TEST(Texture, LaneLookupsAreBitIdenticalToSingleLookups) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const float inf = std::numeric_limits<float>::infinity(), nan = std::nanf("");
  auto image = [&](TexelFormat format, int channels, ColorSpace space, int w, int h) {
    const size_t count = size_t(w) * size_t(h) * size_t(channels);
    std::vector<uint8_t> bytes;
    if (format == TexelFormat::U8) {
      for (size_t i = 0; i < count; ++i) bytes.push_back(uint8_t(rng() & 255u));
    } else {
      std::vector<float> v(count);
      for (float& x : v) x = 4.0f * unit(rng) - 1.0f;
      if (format == TexelFormat::Float && count > 4) { v[1] = inf; v[3] = nan; }
      if (format == TexelFormat::Float) bytes = floatBytes(v);
      else
        for (float x : v) {
          const uint16_t bits = Imath::half(x).bits();
          bytes.push_back(uint8_t(bits & 255u));
          bytes.push_back(uint8_t(bits >> 8));
        }
    }
    return std::make_shared<TextureImage>("lanes", w, h, channels, format, space, std::move(bytes));
  };
  auto same = [](float a, float b) { return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b) || (std::isnan(a) && std::isnan(b)); };
  const float hostile[] = {nan, inf, -inf, 1e30f, -1e30f, 3e38f, 1e-30f, 0.0f};
  int compared = 0, mipmapped = 0;
  for (TexelFormat format : {TexelFormat::U8, TexelFormat::Half, TexelFormat::Float})
    for (int channels = 1; channels <= 4; ++channels)
      for (auto [w, h] : {std::pair{64, 64}, std::pair{37, 23}, std::pair{1, 1}, std::pair{1, 8}}) {
        const ColorSpace space = (format == TexelFormat::U8 && channels % 2) ? ColorSpace::Srgb : ColorSpace::Linear;
        auto img = image(format, channels, space, w, h);
        for (int f = 0; f <= int(FilterMode::Ewa); ++f)
          for (WrapMode wrap : {WrapMode::Repeat, WrapMode::Clamp, WrapMode::Mirror})
            for (float bias : {0.0f, 1.5f, -2.0f}) {
              SamplerSettings s;
              s.filter = FilterMode(f);
              s.wrapU = wrap;
              s.wrapV = wrap == WrapMode::Clamp ? WrapMode::Repeat : wrap;
              s.lodBias = bias;
              s.maxAnisotropy = 4;
              for (int n : {kMaxTextureLanes, 37, 1}) {
                TextureLanes in;
                for (int k = 0; k < n; ++k) {
                  const float scale = std::exp2(16.0f * unit(rng) - 12.0f);  // from 1/4096 to 16 texels per pixel…
                  in.u[k] = 6.0f * unit(rng) - 3.0f;
                  in.v[k] = 6.0f * unit(rng) - 3.0f;
                  in.dudx[k] = scale * (unit(rng) - 0.5f);
                  in.dvdx[k] = scale * (unit(rng) - 0.5f);
                  in.dudy[k] = scale * (unit(rng) - 0.5f);
                  in.dvdy[k] = scale * (unit(rng) - 0.5f);
                  if (k % 7 == 3) {  // …and every seventh lane gets a hostile value somewhere
                    float* field[] = {&in.u[k], &in.v[k], &in.dudx[k], &in.dvdx[k], &in.dudy[k], &in.dvdy[k]};
                    *field[rng() % 6] = hostile[rng() % std::size(hostile)];
                  }
                }
                TexelLanes out;
                sampleTextureLanes(*img, s, n, in, out);
                for (int k = 0; k < n; ++k) {
                  const Vec4 one = sampleTexture(*img, s, Vec2(in.u[k], in.v[k]), {Vec2(in.dudx[k], in.dvdx[k]), Vec2(in.dudy[k], in.dvdy[k])});
                  ASSERT_TRUE(same(out.r[k], one.x) && same(out.g[k], one.y) && same(out.b[k], one.z) && same(out.a[k], one.w))
                      << "format " << int(format) << " channels " << channels << " size " << w << "x" << h << " filter " << f << " wrap "
                      << int(wrap) << " bias " << bias << " lane " << k << " of " << n << ": (" << out.r[k] << ", " << out.g[k] << ", "
                      << out.b[k] << ", " << out.a[k] << ") vs (" << one.x << ", " << one.y << ", " << one.z << ", " << one.w << ")";
                  ++compared;
                }
              }
            }
        mipmapped += img->mipsBuilt();
      }
  EXPECT_EQ(compared, 3 * 4 * 4 * 6 * 3 * 3 * (kMaxTextureLanes + 37 + 1));
  EXPECT_GT(mipmapped, 0);  // the mip filters did read levels above 0
}
