// What `glint render` writes: the coverage channel A (raster, ray-traced primaries and
// supersampling alike), the formats chosen by the output's extension, and EXR compression.
#include <gtest/gtest.h>
#include <OpenImageIO/fmath.h>
#include <OpenImageIO/imageio.h>
#include <sys/wait.h>

#include <Imath/half.h>
#include <zlib.h>

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "compare/image_files.h"
#include "film/exr_chunk_writer.h"
#include "film/half_samples.h"
#include "film/exr_writer.h"
#include "film/igzip_level1.h"
#include "film/png_writer.h"
#include "film/view_transform.h"
#include "scene/overrides.h"
#include "scene/scene_parser.h"
#include "render/renderer.h"
#include "test_helpers.h"

namespace fs = std::filesystem;
using namespace glint;
using namespace glint::test;

namespace {
const char* kSphere = R"({"glint": 1, "film": {"width": 64, "height": 48, "background": [0, 0, 0]},
  "objects": [{"shape": {"type": "sphere"}}], "lights": [{"type": "point", "position": [2, 3, 4]}]})";

int runGlint(const std::string& args, std::string* output = nullptr) {
  FILE* p = popen((std::string(GLINT_EXE) + " " + args + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int status = pclose(p);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct ReadBack {
  OIIO::ImageSpec spec;
  std::vector<float> pixels;
};
ReadBack readBack(const std::string& path) {
  ReadBack r;
  auto in = OIIO::ImageInput::open(path);
  if (!in) return r;
  r.spec = in->spec();
  r.pixels.resize(size_t(r.spec.width) * r.spec.height * r.spec.nchannels);
  in->read_image(0, 0, 0, -1, OIIO::TypeDesc::FLOAT, r.pixels.data());
  return r;
}
}  // namespace

// Alpha is 1 on the sphere and 0 around it; where it is 0 a black background leaves RGB 0 (so RGB
// is premultiplied); ray-traced primaries cover the same pixels.
TEST(Outputs, AlphaIsCoverage) {
  const Film raster = renderScene(sceneFromText(kSphere)).film;
  ASSERT_EQ(raster.alpha.size(), raster.color.size());
  size_t covered = 0, empty = 0;
  for (size_t i = 0; i < raster.alpha.size(); ++i) {
    ASSERT_TRUE(raster.alpha[i] == 0.0f || raster.alpha[i] == 1.0f) << i;
    if (raster.alpha[i] == 1.0f) ++covered;
    else {
      ++empty;
      EXPECT_EQ(raster.color[i], Rgb(0.0f)) << i;
    }
  }
  EXPECT_GT(covered, 200u);
  EXPECT_GT(empty, 200u);
  const Film traced = renderScene(sceneFromText(kSphere, {"render.primary=\"raytraced\""})).film;
  size_t differ = 0;
  for (size_t i = 0; i < raster.alpha.size(); ++i) differ += raster.alpha[i] != traced.alpha[i];
  EXPECT_LE(differ, raster.alpha.size() / 200) << "ray-traced primaries disagree about coverage on " << differ << " pixels";
  EXPECT_TRUE(renderScene(sceneFromText(kSphere, {"film.alpha=false"})).film.alpha.empty());
}

// Supersampled, A is the covered fraction: fractional on the silhouette, and RGB over a black
// background is at most A times the brightest covered pixel (premultiplied).
TEST(Outputs, SupersampledAlphaIsTheCoveredFraction) {
  const Film f = renderScene(sceneFromText(kSphere, {"render.supersample=4"})).film;
  size_t partial = 0;
  float brightest = 0;
  for (size_t i = 0; i < f.alpha.size(); ++i)
    if (f.alpha[i] == 1.0f) brightest = std::max({brightest, f.color[i][0], f.color[i][1], f.color[i][2]});
  for (size_t i = 0; i < f.alpha.size(); ++i) {
    ASSERT_GE(f.alpha[i], 0.0f);
    ASSERT_LE(f.alpha[i], 1.0f);
    if (f.alpha[i] > 0.0f && f.alpha[i] < 1.0f) {
      ++partial;
      EXPECT_LE(f.color[i][0], f.alpha[i] * brightest * 1.0001f) << i;
    }
  }
  EXPECT_GT(partial, 20u);  // the silhouette's pixels
}

// The output's extension picks the format; a format Glint does not write is refused, naming the
// choices; the EXR holds A beside RGB.
TEST(Outputs, FormatByExtension) {
  const std::string dir = outputPath("outputs-formats");
  fs::create_directories(dir);
  const std::string scene = dir + "/sphere.json";
  {
    FILE* f = fopen(scene.c_str(), "w");
    fputs(kSphere, f);
    fclose(f);
  }
  ASSERT_EQ(runGlint("render " + scene + " -q -o " + dir + "/a.exr --preview " + dir + "/preview.png"), 0);
  const ReadBack exr = readBack(dir + "/a.exr");
  ASSERT_EQ(exr.spec.nchannels, 4);
  EXPECT_EQ(exr.spec.channelnames[3], "A");
  EXPECT_EQ(exr.spec.alpha_channel, 3);
  struct Case { const char* ext; int channels; OIIO::TypeDesc type; };
  for (const Case& c : {Case{"tif", 4, OIIO::TypeDesc::FLOAT}, Case{"hdr", 3, OIIO::TypeDesc::FLOAT}, Case{"png", 3, OIIO::TypeDesc::UINT8},
                        Case{"jpg", 3, OIIO::TypeDesc::UINT8}}) {
    const std::string out = dir + "/a." + c.ext;
    ASSERT_EQ(runGlint("render " + scene + " -q -o " + out), 0) << c.ext;
    const ReadBack r = readBack(out);
    EXPECT_EQ(r.spec.nchannels, c.channels) << c.ext;
    EXPECT_EQ(r.spec.format, c.type) << c.ext;
    EXPECT_EQ(r.spec.width, 64) << c.ext;
  }
  // Linear TIFF equals the EXR (half) within half's precision; the PNG is the preview.
  const ReadBack tif = readBack(dir + "/a.tif");
  for (size_t i = 0; i < exr.pixels.size(); ++i) EXPECT_NEAR(tif.pixels[i], exr.pixels[i], 1e-3f * std::max(1.0f, exr.pixels[i])) << i;
  EXPECT_EQ(readBack(dir + "/a.png").pixels, readBack(dir + "/preview.png").pixels);
  std::string said;
  EXPECT_EQ(runGlint("render " + scene + " -q -o " + dir + "/a.bmp", &said), 2);
  EXPECT_NE(said.find(".exr, .tif, .tiff, .hdr, .png, .jpg, .jpeg"), std::string::npos) << said;
  EXPECT_FALSE(fs::exists(dir + "/a.bmp"));
}

// Lossless compressions give the same pixels; DWAA is lossy but close; the file says which.
TEST(Outputs, ExrCompression) {
  const Film f = renderScene(sceneFromText(kSphere)).film;
  const std::string dir = outputPath("outputs-compression");
  fs::create_directories(dir);
  std::vector<float> zip;
  for (const auto& [name, mode] : {std::pair{"zip", ExrCompression::Zip}, std::pair{"piz", ExrCompression::Piz}, std::pair{"none", ExrCompression::None},
                                   std::pair{"dwaa", ExrCompression::Dwaa}}) {
    const std::string path = dir + "/" + name + ".exr";
    writeExr(f, PixelType::Half, path, {}, mode);
    const ReadBack r = readBack(path);
    EXPECT_EQ(r.spec.get_string_attribute("compression").substr(0, std::string(name).size()), name);
    if (zip.empty()) zip = r.pixels;
    if (mode == ExrCompression::Dwaa) {
      double worst = 0;
      for (size_t i = 0; i < zip.size(); ++i) worst = std::max(worst, double(std::abs(r.pixels[i] - zip[i])));
      EXPECT_LT(worst, 0.05) << "dwaa";
    } else {
      EXPECT_EQ(r.pixels, zip) << name;
    }
  }
  EXPECT_EQ(sceneFromText(kSphere, {"film.compression=\"piz\""}).film.compression, ExrCompression::Piz);
  // Every zip level writes the same samples; level 1 (igzip) and 2 (libdeflate) are different
  // encoders, so their files differ, and level 9 is no larger than 2.
  std::vector<uintmax_t> sizes(10);
  for (int level = 1; level <= 9; ++level) {
    const std::string path = dir + "/zip" + std::to_string(level) + ".exr";
    writeExr(f, PixelType::Half, path, {}, ExrCompression::Zip, {}, level);
    const ReadBack r = readBack(path);
    EXPECT_EQ(r.spec.get_string_attribute("compression").substr(0, 3), "zip") << level;
    EXPECT_EQ(r.pixels, zip) << "zip level " << level;
    sizes[size_t(level)] = fs::file_size(path);
  }
  EXPECT_NE(sizes[1], sizes[2]);
  EXPECT_LE(sizes[9], sizes[2]);
  EXPECT_EQ(sceneFromText(kSphere).film.zipLevel, kDefaultZipLevel);
  EXPECT_EQ(sceneFromText(kSphere, {"film.zip_level=6"}).film.zipLevel, 6);
  for (const char* bad : {"film.zip_level=0", "film.zip_level=10", "film.zip_level=2.5"})
    EXPECT_THROW(sceneFromText(kSphere, {bad}), InputError) << bad;
  try {
    sceneFromText(kSphere, {"film.compression=\"piz\"", "film.zip_level=4"});
    ADD_FAILURE() << "zip_level with piz was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("zip_level is zip's encoder effort, but compression is \"piz\""), std::string::npos) << e.what();
  }
}

// A crop window's pixels are bit for bit the full frame's, on every path: rasterized with
// screen-space (stencil) and map shadows, ray-traced primaries, supersampled; outside it nothing
// is shaded.
TEST(Outputs, CropIsTheFullFramesPixels) {
  const PixelWindow crop{13, 77, 9, 50};  // not aligned to the tiles
  const std::string scene = sourcePath("scenes/compare-shadows.json");
  for (const std::vector<std::string>& defines :
       {std::vector<std::string>{"lights.key.shadow=\"stencil\""}, {"lights.key.shadow={\"technique\":\"shadowmap\",\"resolution\":512,\"pcf\":3}"},
        {"render.primary=\"raytraced\""}, {"render.supersample=2"}, {"film.aovs=[\"depth\",\"normal\"]"},
        {"film.aovs=[\"position\",\"uv\",\"albedo\",\"instance_id\",\"material_id\"]"},
        {"film.aovs=[\"position\",\"albedo\",\"instance_id\"]", "render.supersample=2"},
        {"render.msaa=4", "film.aovs=[\"depth\",\"normal\",\"position\",\"instance_id\"]"}, {"render.msaa=4", "lights.key.shadow=\"stencil\""},
        {"render.msaa=8", "render.primary=\"raytraced\""}, {"render.msaa=2", "render.supersample=2"}}) {
    std::vector<std::string> all = {"film.width=128", "film.height=96", "film.pixel_type=\"float\""};
    all.insert(all.end(), defines.begin(), defines.end());
    ParseOptions po;
    for (const std::string& d : all) po.overrides.push_back(parseOverride(d));
    const Scene s = loadScene(scene, po);
    // The cropped render first, into a film poisoned with NaN, so that no pixel can pass by
    // holding what an earlier render left in reused memory.
    RenderOptions o;
    o.crop = crop;
    RenderResult cropped;
    cropped.film = Film(s.film);
    std::fill(cropped.film.color.begin(), cropped.film.color.end(), Rgb(std::nanf("")));
    cropped.stats = renderInto(s, o, cropped.film);
    const uint64_t shaded = cropped.stats.fragmentsShaded;
    const Film full = renderScene(s).film;
    for (int y = crop.y0; y < crop.y1; ++y)
      for (int x = crop.x0; x < crop.x1; ++x) {
        const size_t i = full.index(x, y);
        ASSERT_EQ(std::memcmp(&full.color[i], &cropped.film.color[i], sizeof(Rgb)), 0) << defines[0] << " at " << x << "," << y;
        ASSERT_EQ(full.alpha[i], cropped.film.alpha[i]) << defines[0];
        if (!full.depth.empty()) { ASSERT_EQ(std::memcmp(&full.depth[i], &cropped.film.depth[i], sizeof(float)), 0) << defines[0]; }
        if (!full.normal.empty()) { ASSERT_EQ(std::memcmp(&full.normal[i], &cropped.film.normal[i], sizeof(Vec3)), 0) << defines[0]; }
        if (!full.position.empty()) { ASSERT_EQ(std::memcmp(&full.position[i], &cropped.film.position[i], sizeof(Vec3)), 0) << defines[0]; }
        if (!full.uv.empty()) { ASSERT_EQ(std::memcmp(&full.uv[i], &cropped.film.uv[i], sizeof(Vec2)), 0) << defines[0]; }
        if (!full.albedo.empty()) { ASSERT_EQ(std::memcmp(&full.albedo[i], &cropped.film.albedo[i], sizeof(Rgb)), 0) << defines[0]; }
        if (!full.instanceId.empty()) { ASSERT_EQ(full.instanceId[i], cropped.film.instanceId[i]) << defines[0]; }
        if (!full.materialId.empty()) { ASSERT_EQ(full.materialId[i], cropped.film.materialId[i]) << defines[0]; }
      }
    EXPECT_LT(shaded, renderScene(s).stats.fragmentsShaded) << defines[0] << ": the crop shaded as much as the frame";
  }
}

// --crop writes an EXR whose data window is the crop inside the full display window, with the
// full frame's pixels there; bad windows are refused, saying what was expected.
TEST(Outputs, CropCommandLine) {
  const std::string dir = outputPath("outputs-crop");
  fs::create_directories(dir);
  const std::string scene = sourcePath("scenes/compare-shadows.json"), size = " -D film.width=128 -D film.height=96 -D film.pixel_type=\"float\"";
  ASSERT_EQ(runGlint("render " + scene + " -q -o " + dir + "/full.exr" + size), 0);
  ASSERT_EQ(runGlint("render " + scene + " -q -o " + dir + "/crop.exr --crop 13,77,9,50" + size), 0);
  const ReadBack full = readBack(dir + "/full.exr"), crop = readBack(dir + "/crop.exr");
  EXPECT_EQ(crop.spec.x, 13);
  EXPECT_EQ(crop.spec.y, 9);
  EXPECT_EQ(crop.spec.width, 64);
  EXPECT_EQ(crop.spec.height, 41);
  EXPECT_EQ(crop.spec.full_width, 128);
  EXPECT_EQ(crop.spec.full_height, 96);
  EXPECT_EQ(crop.spec.get_string_attribute("glint:crop"), "13,77,9,50");
  const int nch = full.spec.nchannels;
  ASSERT_EQ(crop.spec.nchannels, nch);
  for (int y = 0; y < 41; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < nch; ++c)
        ASSERT_EQ(crop.pixels[(size_t(y) * 64 + x) * nch + c], full.pixels[(size_t(y + 9) * 128 + x + 13) * nch + c]) << x << "," << y << " channel " << c;
  for (const char* bad : {"0,0,0,10", "10,5,0,10", "0,129,0,10", "-1,10,0,10", "1,2,3", "1,2,3,4,5", "a,b,c,d", "1,2,3,4x"}) {
    std::string said;
    EXPECT_EQ(runGlint("render " + scene + " -q -o " + dir + "/bad.exr --crop " + bad + size, &said), 2) << bad;
    EXPECT_NE(said.find("--crop expects x0,x1,y0,y1"), std::string::npos) << bad << ": " << said;
    EXPECT_NE(said.find("128×96"), std::string::npos) << said;
  }
  EXPECT_FALSE(fs::exists(dir + "/bad.exr"));
}

// Progress names each phase as it starts and reports the long ones' fractions, in order: the BVH,
// the light-map bake (its charts, rising to 1), the tiles (rising to 1).
TEST(Outputs, ProgressReportsEveryPhase) {
  ParseOptions po;
  for (const char* d : {"film.width=320", "film.height=240"}) po.overrides.push_back(parseOverride(d));  // 20 tiles
  const Scene s = loadScene(sourcePath("scenes/shadows-lightmap.json"), po);
  std::mutex m;
  std::vector<std::pair<std::string, double>> seen;
  RenderOptions o;
  o.lightmapCache = "";  // bake now
  o.progress = [&](const std::string& phase, double f) {
    std::lock_guard<std::mutex> lock(m);
    seen.emplace_back(phase, f);
  };
  (void)renderScene(s, o);
  auto first = [&](const std::string& phase) {
    for (size_t i = 0; i < seen.size(); ++i)
      if (seen[i].first == phase) return i;
    return seen.size();
  };
  const size_t bvh = first("bvh"), bake = first("lightmap.bake"), tiles = first("raster+shade");
  ASSERT_LT(bake, seen.size()) << "no bake progress";
  ASSERT_LT(tiles, seen.size());
  EXPECT_LT(bvh, bake);
  EXPECT_LT(bake, tiles);
  for (const std::string phase : {"lightmap.bake", "raster+shade"}) {
    double top = 0;
    size_t reports = 0;
    for (const auto& [p, f] : seen)
      if (p == phase) {
        ++reports;
        top = std::max(top, f);
      }
    EXPECT_EQ(top, 1.0) << phase;
    EXPECT_GT(reports, 2u) << phase << " reported no progress within it (" << reports << " reports)";
  }
}

namespace {
const char* kAovScene = R"({"glint": 1, "film": {"width": 160, "height": 120, "background": [0, 0, 0], "pixel_type": "float",
    "aovs": ["depth", "position", "uv", "albedo", "instance_id", "material_id"]},
  "textures": {"checker": {"type": "checker", "resolution": 64, "squares": 8, "colors": [[0.9, 0.9, 0.9], [0.05, 0.05, 0.05]]}},
  "materials": {"red": {"diffuse": [0.8, 0.1, 0.1]}, "floor": {"diffuse": {"texture": "checker", "filter": "nearest"}}},
  "objects": [{"name": "ball", "shape": {"type": "sphere", "tessellation": 256}, "material": "red"},
              {"name": "floor", "shape": {"type": "plane", "size": 6}, "material": "floor", "transform": {"translate": [0, -1, 0]}}],
  "lights": [{"type": "point", "position": [2, 3, 4]}]})";

size_t materialIndex(const Scene& s, const std::string& name) {
  for (size_t i = 0; i < s.materials.size(); ++i)
    if (s.materials[i].name == name) return i;
  return s.materials.size();
}
}  // namespace

// The surface AOVs say what each pixel sees: ids 1 + the instance's and material's index (0 on
// the background, where everything is 0), the world position on the unit sphere or on the floor
// y = −1, the floor's UV in [0, 1], the albedo the material's diffuse colour — the checker's
// texel at that UV on the floor. Ray-traced primaries record the same.
TEST(Outputs, SurfaceAovsSayWhatThePixelSees) {
  const Scene scene = sceneFromText(kAovScene);
  const Film f = renderScene(scene).film;
  const uint32_t red = uint32_t(materialIndex(scene, "red")) + 1, floor = uint32_t(materialIndex(scene, "floor")) + 1;
  ASSERT_NE(red, floor);
  size_t ball = 0, ground = 0, background = 0, checkerMatches = 0;
  for (size_t i = 0; i < f.color.size(); ++i) {
    if (f.alpha[i] == 0.0f) {
      ++background;
      EXPECT_EQ(f.instanceId[i], 0u);
      EXPECT_EQ(f.materialId[i], 0u);
      EXPECT_EQ(f.position[i], Vec3(0.0f));
      EXPECT_EQ(f.albedo[i], Rgb(0.0f));
      continue;
    }
    if (f.instanceId[i] == 1) {
      ++ball;
      EXPECT_EQ(f.materialId[i], red);
      EXPECT_NEAR(glm::length(f.position[i]), 1.0f, 1e-3f) << i;  // the tessellation's chords: ≤ 1 − cos(π/256)
      EXPECT_EQ(f.albedo[i], Rgb(0.8f, 0.1f, 0.1f));
    } else {
      ASSERT_EQ(f.instanceId[i], 2u) << i;
      ++ground;
      EXPECT_EQ(f.materialId[i], floor);
      EXPECT_NEAR(f.position[i].y, -1.0f, 1e-6f);
      EXPECT_TRUE(f.uv[i].x >= 0.0f && f.uv[i].x <= 1.0f && f.uv[i].y >= 0.0f && f.uv[i].y <= 1.0f) << f.uv[i].x << "," << f.uv[i].y;
      // The checker's square at this UV (away from the squares' edges, where the mip level may mix).
      const Vec2 cell = f.uv[i] * 8.0f;
      const Vec2 frac = cell - glm::floor(cell);
      if (std::min({frac.x, frac.y, 1.0f - frac.x, 1.0f - frac.y}) < 0.1f) continue;
      const bool odd = (int(cell.x) + int(cell.y)) % 2 == 1;
      const float expected = odd ? 0.05f : 0.9f;
      checkerMatches += std::abs(f.albedo[i].x - expected) < 1e-3f;
    }
  }
  EXPECT_GT(ball, 2000u);
  EXPECT_GT(ground, 2000u);
  EXPECT_GT(background, 500u);
  EXPECT_GT(checkerMatches, ground / 2) << "the floor's albedo is the checker at its UV";

  Scene traced = scene;
  traced.render.rayTracedPrimary = true;
  const Film t = renderScene(traced).film;
  size_t same = 0, covered = 0;
  for (size_t i = 0; i < f.color.size(); ++i) {
    if (f.alpha[i] == 0.0f || t.alpha[i] == 0.0f) continue;
    ++covered;
    same += f.instanceId[i] == t.instanceId[i] && glm::length(f.position[i] - t.position[i]) < 1e-3f;
  }
  EXPECT_GT(double(same), 0.995 * double(covered));
}

// Supersampled: the ids are the centre sample's, positions average only covered samples (a
// silhouette pixel's point stays on the sphere rather than being pulled towards 0).
TEST(Outputs, SupersampledSurfaceAovsAverageCoveredSamples) {
  const Scene scene = sceneFromText(kAovScene, {"render.supersample=3"});
  const Film f = renderScene(scene).film;
  size_t partial = 0;
  for (size_t i = 0; i < f.color.size(); ++i) {
    if (f.alpha[i] == 0.0f || f.alpha[i] == 1.0f) continue;
    if (f.instanceId[i] != 1 || std::abs(f.position[i].y) > 0.5f) continue;  // the ball's sides, against the background
    ++partial;
    EXPECT_GT(glm::length(f.position[i]), 0.9f) << i;
  }
  EXPECT_GT(partial, 20u);
}

// In the EXR: the ids are uint32 channels holding the film's values, the names of what they
// index are in glint:instances and glint:materials.
TEST(Outputs, IdChannelsAreUnsignedIntegers) {
  const std::string scenePath = outputPath("aov-ids.json"), exr = outputPath("aov-ids.exr");
  { std::ofstream(scenePath) << kAovScene; }
  ASSERT_EQ(runGlint("render " + scenePath + " -q -o " + exr), 0);
  auto in = OIIO::ImageInput::open(exr);
  ASSERT_TRUE(in);
  const OIIO::ImageSpec& spec = in->spec();
  ASSERT_EQ(spec.nchannels, 15);  // R G B A Z, P.X–Z, UV.U UV.V, albedo.R–B, the two ids
  EXPECT_EQ(spec.channelnames[13], "id.instance");
  EXPECT_EQ(spec.channelnames[14], "id.material");
  EXPECT_EQ(spec.channelformat(13), OIIO::TypeDesc::UINT32);
  EXPECT_EQ(spec.channelformat(0), OIIO::TypeDesc::FLOAT);
  EXPECT_EQ(spec.get_string_attribute("glint:instances"), "[\"ball\",\"floor\"]");
  std::vector<uint32_t> ids(size_t(spec.width) * spec.height * 2);
  ASSERT_TRUE(in->read_image(0, 0, 13, 15, OIIO::TypeDesc::UINT32, ids.data()));
  std::vector<float> pos(size_t(spec.width) * spec.height * 3);
  ASSERT_TRUE(in->read_image(0, 0, 5, 8, OIIO::TypeDesc::FLOAT, pos.data()));
  const Film f = renderScene(sceneFromText(kAovScene)).film;
  for (size_t i = 0; i < f.instanceId.size(); ++i) {
    ASSERT_EQ(ids[2 * i], f.instanceId[i]) << i;
    ASSERT_EQ(ids[2 * i + 1], f.materialId[i]) << i;
    ASSERT_EQ(pos[3 * i + 1], f.position[i].y) << i;
  }
  // A half film keeps positions and UVs in float (half would round a point 1 unit away to 1/2048).
  const std::string halfExr = outputPath("aov-ids-half.exr");
  ASSERT_EQ(runGlint("render " + scenePath + " -q -D film.pixel_type=\"half\" -o " + halfExr), 0);
  auto h = OIIO::ImageInput::open(halfExr);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->spec().channelformat(0), OIIO::TypeDesc::HALF);    // R
  EXPECT_EQ(h->spec().channelformat(5), OIIO::TypeDesc::FLOAT);   // P.X
  EXPECT_EQ(h->spec().channelformat(8), OIIO::TypeDesc::FLOAT);   // UV.U
  EXPECT_EQ(h->spec().channelformat(10), OIIO::TypeDesc::HALF);   // albedo.R
  EXPECT_EQ(h->spec().channelformat(13), OIIO::TypeDesc::UINT32); // id.instance
  std::vector<float> halfPos(size_t(spec.width) * spec.height * 3);
  ASSERT_TRUE(h->read_image(0, 0, 5, 8, OIIO::TypeDesc::FLOAT, halfPos.data()));
  EXPECT_EQ(halfPos, pos) << "the same float positions as the float film's";
}

// The visibility AOV is each light's shadow factor as its technique computed it: ray-traced
// shadows give 0 or 1, stencil volumes the same pixels (both are exact), a filtered shadow map
// fractions that agree almost everywhere, no shadows 1; 0 on the background.
TEST(Outputs, VisibilityAovIsTheTechniquesShadowFactor) {
  auto render = [](const std::string& shadow) {
    ParseOptions po;
    for (const std::string& d : {std::string("film.width=128"), std::string("film.height=96"), std::string("film.aovs=[\"visibility\"]"),
                                 "lights.key.shadow=" + shadow})
      po.overrides.push_back(parseOverride(d));
    return renderScene(loadScene(sourcePath("scenes/compare-shadows.json"), po)).film;
  };
  const Film traced = render("\"raytraced\""), stencil = render("\"stencil\""), none = render("\"none\"");
  const Film pcf = render("{\"technique\":\"shadowmap\",\"resolution\":1024,\"pcf\":3}");
  size_t key = traced.visibility.size();
  for (size_t l = 0; l < traced.visibilityNames.size(); ++l)
    if (traced.visibilityNames[l] == "key") key = l;
  ASSERT_LT(key, traced.visibility.size());
  ASSERT_EQ(traced.visibility[key].size(), traced.color.size());
  size_t shadowed = 0, lit = 0, stencilSame = 0, pcfClose = 0, pcfFraction = 0, covered = 0;
  for (size_t i = 0; i < traced.color.size(); ++i) {
    const float v = traced.visibility[key][i];
    if (traced.alpha[i] == 0.0f) {
      EXPECT_EQ(v, 0.0f);
      continue;
    }
    ++covered;
    ASSERT_TRUE(v == 0.0f || v == 1.0f) << v;
    (v == 0.0f ? shadowed : lit)++;
    EXPECT_EQ(none.visibility[key][i], 1.0f);
    stencilSame += stencil.visibility[key][i] == v;
    const float p = pcf.visibility[key][i];
    pcfClose += std::abs(p - v) < 0.5f;
    pcfFraction += p > 0.0f && p < 1.0f;
  }
  EXPECT_GT(shadowed, 500u);
  EXPECT_GT(lit, 2000u);
  EXPECT_GE(double(stencilSame), 0.999 * double(covered));
  EXPECT_GE(double(pcfClose), 0.98 * double(covered));
  EXPECT_GT(pcfFraction, 20u) << "PCF's penumbra holds fractions";
}

// compare --channel V.key measures visibility alone: the exact techniques score 0, a shadow map
// does not; an unknown channel is refused with the choices; diff --channel reads one channel.
TEST(Outputs, CompareMeasuresOneChannel) {
  const std::string out = outputPath("compare-visibility");
  std::string text;
  ASSERT_EQ(runGlint("compare " + sourcePath("scenes/compare-shadows.json") +
                         " --vary 'lights.key.shadow=\"raytraced\",\"shadowmap\"' -D film.width=96 -D film.height=72 --channel V.key --repeat 1 -q -o " + out,
                     &text),
            0)
      << text;
  std::ifstream in(out + "/results.json");
  const nlohmann::json r = nlohmann::json::parse(in);
  EXPECT_EQ(r["channel"], "V.key");
  EXPECT_EQ(r["variants"][0]["rmse"].get<double>(), 0.0);
  EXPECT_GT(r["variants"][1]["rmse"].get<double>(), 0.0);
  // The shadow map's RMSE is that of the two files' V.key channels (not of their colour).
  const RgbImage a = readRgbImage(out + "/variant-01.exr", nullptr, ImageEncoding::Auto, nullptr, "V.key");
  const RgbImage b = readRgbImage(out + "/reference.exr", nullptr, ImageEncoding::Auto, nullptr, "V.key");
  ASSERT_EQ(a.rgb.size(), b.rgb.size());
  double sum = 0.0;
  for (size_t i = 0; i < a.rgb.size(); ++i) sum += (double(a.rgb[i]) - b.rgb[i]) * (double(a.rgb[i]) - b.rgb[i]);
  EXPECT_NEAR(r["variants"][1]["rmse"].get<double>(), std::sqrt(sum / double(a.rgb.size())), 1e-6);
  EXPECT_EQ(runGlint("compare " + sourcePath("scenes/compare-shadows.json") + " --vary 'lights.key.shadow=\"raytraced\"' --channel V.moon -q -o " + out, &text), 2);
  EXPECT_NE(text.find("expected one of A, Z, V.key"), std::string::npos) << text;
  ASSERT_EQ(runGlint("diff " + out + "/variant-01.exr " + out + "/reference.exr --channel V.key --json", &text), 0) << text;
  EXPECT_NE(text.find("\"rmse\""), std::string::npos);
  EXPECT_NE(runGlint("diff " + out + "/variant-01.exr " + out + "/reference.exr --channel V.moon", &text), 0);
  EXPECT_NE(text.find("no channel \"V.moon\""), std::string::npos) << text;
}

namespace {
// A one-row film holding `values` as grey, written as an 8-bit preview and read back (one code
// value per input).
std::vector<int> previewCodes(const std::vector<float>& values, DisplayView view, float exposure, const std::string& name) {
  FilmSettings fs;
  fs.width = int(values.size());
  fs.height = 1;
  Film film(fs);
  for (size_t i = 0; i < values.size(); ++i) film.color[i] = Rgb(values[i]);
  const std::string path = outputPath(name + ".png");
  writePreviewPng(film, path, {}, view, exposure);
  const ReadBack r = readBack(path);
  std::vector<int> codes;
  for (size_t i = 0; i < values.size(); ++i) codes.push_back(int(std::lround(r.pixels[3 * i] * 255.0f)));
  return codes;
}
}  // namespace

// Previews go through OpenColorIO: the standard view is the sRGB curve (IEC 61966-2-1) to the
// 8-bit code value, exposure multiplies by 2^stops first, and the filmic view (ACES 1.0
// SDR-video) keeps highlights apart that the standard view clips to white.
TEST(Outputs, PreviewViewsThroughOpenColorIO) {
  std::vector<float> ramp;
  for (int i = 0; i <= 400; ++i) ramp.push_back(float(i) / 400.0f * 1.2f);
  const std::vector<int> standard = previewCodes(ramp, DisplayView::Standard, 0.0f, "view-standard");
  size_t exact = 0;
  for (size_t i = 0; i < ramp.size(); ++i) {
    const float v = std::min(ramp[i], 1.0f);
    const double srgb = v <= 0.0031308f ? 12.92 * v : 1.055 * std::pow(double(v), 1.0 / 2.4) - 0.055;
    const int expected = int(std::lround(srgb * 255.0));
    EXPECT_LE(std::abs(standard[i] - expected), 1) << ramp[i];
    exact += standard[i] == expected;
  }
  EXPECT_GE(exact, ramp.size() * 99 / 100);
  // +2 stops of v is the standard view of 4v.
  std::vector<float> quarter;
  for (float v : ramp) quarter.push_back(v / 4.0f);
  EXPECT_EQ(previewCodes(quarter, DisplayView::Standard, 2.0f, "view-exposure"), standard);
  // Filmic: monotonic, and 1, 2, 4 and 8 stay distinct where the standard view gives all four 255.
  const std::vector<float> highlights = {0.18f, 1.0f, 2.0f, 4.0f, 8.0f};
  const std::vector<int> filmic = previewCodes(highlights, DisplayView::Filmic, 0.0f, "view-filmic");
  const std::vector<int> clipped = previewCodes(highlights, DisplayView::Standard, 0.0f, "view-clipped");
  for (size_t i = 1; i < highlights.size(); ++i) EXPECT_GT(filmic[i], filmic[i - 1]) << highlights[i];
  for (size_t i = 1; i < highlights.size(); ++i) EXPECT_EQ(clipped[i], 255);
  RecordProperty("filmic_codes", fmt::format("{}", fmt::join(filmic, ",")));
  std::cout << "filmic codes for 0.18, 1, 2, 4, 8: " << fmt::format("{}", fmt::join(filmic, ", ")) << "\n";
}

// A render that reads no image file other than PNG and JPEG textures and writes EXR or PNG never
// loads the image module (OpenImageIO's 261 libraries: 0.5 s at every start, core/image_module.h;
// texture/direct_decode.h); a JPEG output or an EXR environment loads it.
TEST(Outputs, ImageModuleLoadsOnlyWhenNeeded) {
  const std::string scenePath = outputPath("module-sphere.json"), stats = outputPath("module-stats.json");
  { std::ofstream(scenePath) << kSphere; }
  auto loaded = [&](const std::string& scene, const std::string& output) {
    EXPECT_EQ(runGlint("render " + scene + " -q -o " + outputPath(output) + " --stats " + stats), 0) << scene;
    std::ifstream in(stats);
    return nlohmann::json::parse(in).at("image_module_loaded").get<bool>();
  };
  EXPECT_FALSE(loaded(scenePath, "module-sphere.exr"));
  EXPECT_FALSE(loaded(scenePath, "module-sphere.png"));
  EXPECT_TRUE(loaded(scenePath, "module-sphere.jpg"));
  EXPECT_FALSE(loaded(std::string(GLINT_SOURCE_DIR) + "/scenes/textures-maps.json -D film.width=64 -D film.height=48", "module-textures.exr"));
  EXPECT_FALSE(loaded(std::string(GLINT_SOURCE_DIR) + "/scenes/showcase.json -D film.width=64 -D film.height=48", "module-gltf.exr"));  // Suzanne's PNGs
  // EXR environments are read with OpenEXR itself (texture/exr_decode), so the lat-long, cube,
  // sphere and HEALPix files of envmap-layouts load nothing more; a TIFF sky still needs the module.
  EXPECT_FALSE(loaded(std::string(GLINT_SOURCE_DIR) + "/scenes/envmap-layouts.json -D film.width=64 -D film.height=32", "module-envmap.exr"));
  const std::string tiff = outputPath("module-sky.tif"), skyScene = outputPath("module-sky.json");
  {
    std::vector<float> sky(32 * 16 * 3, 0.5f);
    auto out = OIIO::ImageOutput::create(tiff);
    ASSERT_TRUE(out && out->open(tiff, OIIO::ImageSpec(32, 16, 3, OIIO::TypeDesc::FLOAT)) && out->write_image(OIIO::TypeDesc::FLOAT, sky.data()) &&
                out->close());
    nlohmann::json scene = nlohmann::json::parse(kSphere);
    scene["environment"] = {{"file", tiff}, {"layout", "latlong"}};
    std::ofstream(skyScene) << scene.dump();
  }
  EXPECT_TRUE(loaded(skyScene, "module-sky.exr"));
}

// OpenColorIO is in the colour module (colorio/view_processor.h), loaded only when a preview needs
// its values: not by an EXR render, nor by a Standard preview or PNG output (codes from the baked
// steps); the Filmic view loads it.
TEST(Outputs, ColorModuleLoadsOnlyForOpenColorIosValues) {
  const std::string scenePath = outputPath("colorio-sphere.json"), stats = outputPath("colorio-stats.json");
  { std::ofstream(scenePath) << kSphere; }
  auto loaded = [&](const std::string& args) {
    EXPECT_EQ(runGlint("render " + scenePath + " -q -o " + outputPath("colorio.exr") + " --stats " + stats + " " + args), 0) << args;
    std::ifstream in(stats);
    return nlohmann::json::parse(in).at("color_module_loaded").get<bool>();
  };
  EXPECT_FALSE(loaded(""));
  EXPECT_FALSE(loaded("--preview " + outputPath("colorio.png")));
  EXPECT_TRUE(loaded("--preview " + outputPath("colorio-filmic.png") + " -D film.view=filmic"));
}

// Embree is loaded by the first render that builds a BVH (trace/embree_library.h), not at every
// start: a rasterized scene, shadow maps included, never loads it; the shadow-mapped scene's
// reference (--reference: ray-traced shadows) and a scene's own ray-traced shadows do.
TEST(Outputs, EmbreeLoadsOnlyWhenRaysAreTraced) {
  const std::string scenePath = outputPath("embree-sphere.json"), stats = outputPath("embree-stats.json");
  { std::ofstream(scenePath) << kSphere; }
  auto loaded = [&](const std::string& args) {
    EXPECT_EQ(runGlint("render " + args + " -q -o " + outputPath("embree.exr") + " --stats " + stats + " -D film.width=64 -D film.height=48"), 0) << args;
    std::ifstream in(stats);
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j.at("embree_loaded").get<bool>(), j.at("plan").at("embree_device_created").get<bool>()) << args;
    return j.at("embree_loaded").get<bool>();
  };
  const std::string shadowMapped = std::string(GLINT_SOURCE_DIR) + "/scenes/shadows-shadowmap.json";
  EXPECT_FALSE(loaded(scenePath));
  EXPECT_FALSE(loaded(shadowMapped));
  EXPECT_TRUE(loaded(shadowMapped + " --reference"));
  EXPECT_TRUE(loaded(std::string(GLINT_SOURCE_DIR) + "/scenes/shadows-raytraced.json"));
}

// --threads N is the whole command's: loading, the render and the writers (EXR zip chunks and the
// preview's strips are compressed in parallel) together never run more than N threads.
TEST(Outputs, ThreadsHoldForTheWholeCommand) {
  const std::string scenePath = outputPath("threads-sphere.json"), stats = outputPath("threads-stats.json");
  { std::ofstream(scenePath) << kSphere; }
  auto threads = [&](int n) {
    EXPECT_EQ(runGlint("render " + scenePath + " -q -o " + outputPath("threads.exr") + " --preview " + outputPath("threads.png") + " --threads " +
                       std::to_string(n) + " -D film.width=1024 -D film.height=1024 --stats " + stats), 0);
    std::ifstream in(stats);
    return nlohmann::json::parse(in).at("process_threads").get<int>();
  };
  EXPECT_EQ(threads(1), 1);
  EXPECT_LE(threads(2), 2);
  EXPECT_GE(threads(2), 1);
}

// F16C's conversion and Imath's give the same half bits for every float: sampled across all bit
// patterns (a stride prime to 2^32), and around every half value and every midpoint between two.
TEST(Outputs, HalfConversionMatchesImath) {
  std::vector<float> in;
  for (uint64_t b = 0; b < (uint64_t(1) << 32); b += 65521) in.push_back(std::bit_cast<float>(uint32_t(b)));
  for (uint32_t h = 0; h < 0x7C00; ++h) {  // finite positive halves; their negatives by symmetry below
    const float v = Imath::half(std::bit_cast<Imath::half>(uint16_t(h)));
    const float next = Imath::half(std::bit_cast<Imath::half>(uint16_t(h + 1)));
    const float mid = 0.5f * (v + next);  // exact in float: a half has 11 significant bits
    for (float x : {v, mid, std::nextafter(mid, 0.0f), std::nextafter(mid, 1e30f)}) {
      in.push_back(x);
      in.push_back(-x);
    }
  }
  std::vector<uint16_t> fast(in.size()), exact(in.size());
  floatsToHalf(in.data(), fast.data(), in.size(), true);
  floatsToHalf(in.data(), exact.data(), in.size(), false);
  for (size_t i = 0; i < in.size(); ++i)
    if (!std::isnan(in[i])) {
      ASSERT_EQ(fast[i], exact[i]) << std::hexfloat << in[i];
    }
  // The stored samples (film/half_samples.h), as a half film keeps them: halfSamples eight at a
  // time (F16C) gives halfSample's bits, NaN and ±Inf as +0, beyond ±65504 clamped to it.
  for (float x : {std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN(),
                  -std::numeric_limits<float>::quiet_NaN(), 65504.0f, 65519.0f, 65520.0f, 1e30f, -1e30f, -0.0f, FLT_MAX, -FLT_MAX, FLT_TRUE_MIN})
    in.push_back(x);
  std::vector<uint16_t> stored(in.size());
  halfSamples(in.data(), stored.data(), in.size());
  for (size_t i = 0; i < in.size(); ++i) ASSERT_EQ(stored[i], halfSample(in[i])) << std::hexfloat << in[i];
  EXPECT_EQ(halfSample(std::numeric_limits<float>::quiet_NaN()), 0u);
  EXPECT_EQ(halfSample(std::numeric_limits<float>::infinity()), 0u);
  EXPECT_EQ(halfSample(1e30f), 0x7BFFu);    // 65504, half's largest finite value
  EXPECT_EQ(halfSample(-1e30f), 0xFBFFu);
  EXPECT_EQ(halfSample(-0.0f), 0x8000u);
}

// A half film (film/film_precision.h: what `glint render -o X.exr` uses without a preview) writes
// the EXR a float film writes, every channel, for every shipped scene (small, so the loop is
// quick): its colour and coverage are the writer's own half samples, stored earlier. Also a
// crop and an uncompressed file; and --stats says which film a command used.
TEST(Outputs, HalfFilmWritesTheExrAFloatFilmWrites) {
  auto readAll = [](const std::string& path, std::vector<std::string>& names) {
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << path;
    if (!in) return std::vector<float>{};
    const OIIO::ImageSpec& spec = in->spec();
    names = spec.channelnames;
    std::vector<float> px(size_t(spec.width) * spec.height * spec.nchannels);
    EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data())) << path;
    return px;
  };
  const std::string dir = outputPath("half-film");
  std::filesystem::create_directories(dir);
  int scenes = 0;
  for (const std::string& path : sceneFiles()) {
    ParseOptions o;
    o.overrides = {parseOverride("film.width=40"), parseOverride("film.height=30")};
    const Scene scene = loadScene(path, o);
    if (scene.film.pixelType != PixelType::Half) continue;  // a float EXR is written from a float film
    RenderOptions ro;
    ro.lightmapCache.clear();
    const Film a = renderScene(scene, ro).film;
    ro.filmPrecision = FilmPrecision::Half;
    const Film b = renderScene(scene, ro).film;
    ASSERT_EQ(b.precision(), FilmPrecision::Half);
    EXPECT_TRUE(b.color.empty() && b.alpha.empty());
    EXPECT_EQ(b.colorHalf.size(), 3 * a.color.size());
    const std::string stem = dir + "/" + std::filesystem::path(path).stem().string();
    for (const auto& [compression, crop] : {std::pair{scene.film.compression, PixelWindow{}}, std::pair{ExrCompression::None, PixelWindow{3, 37, 2, 29}}}) {
      writeExr(a, scene.film.pixelType, stem + ".float.exr", {}, compression, crop, scene.film.zipLevel);
      writeExr(b, scene.film.pixelType, stem + ".half.exr", {}, compression, crop, scene.film.zipLevel);
      std::vector<std::string> na, nb;
      const std::vector<float> pa = readAll(stem + ".float.exr", na), pb = readAll(stem + ".half.exr", nb);
      EXPECT_EQ(na, nb) << path;
      ASSERT_EQ(pa.size(), pb.size()) << path;
      size_t differ = 0;
      for (size_t i = 0; i < pa.size(); ++i) differ += std::bit_cast<uint32_t>(pa[i]) != std::bit_cast<uint32_t>(pb[i]);
      EXPECT_EQ(differ, 0u) << path << ": samples that differ between the half film's EXR and the float film's";
    }
    ++scenes;
  }
  EXPECT_GE(scenes, 40);

  const std::string stats = dir + "/stats.json", scenePath = std::string(GLINT_SOURCE_DIR) + "/scenes/minimal.json";
  auto precision = [&](const std::string& args) {
    EXPECT_EQ(runGlint("render " + scenePath + " -q --stats " + stats + " -D film.width=16 -D film.height=12 " + args), 0) << args;
    std::ifstream in(stats);
    return nlohmann::json::parse(in).at("film_precision").get<std::string>();
  };
  EXPECT_EQ(precision("-o " + dir + "/m.exr"), "half");
  EXPECT_EQ(precision("-o " + dir + "/m.exr --preview " + dir + "/m.png"), "float");
  EXPECT_EQ(precision("-o " + dir + "/m.tif"), "float");
  EXPECT_EQ(precision("-o " + dir + "/m.exr -D film.pixel_type=float"), "float");
}

// Zip chunks packed and compressed by Glint (film/exr_chunk_writer) hold the same channels, types,
// windows and bytes as OpenEXR's own writer (PIZ, lossless) writes for the same film: half, float
// and uint32 channels, in a crop window whose rows are not a multiple of a chunk's 16.
TEST(Outputs, ZipChunksHoldWhatOpenExrsOwnWriterHolds) {
  const Film f = renderScene(sceneFromText(kAovScene)).film;
  const PixelWindow crop{3, f.width - 2, 5, f.height - 4};
  auto native = [](const std::string& path, OIIO::ImageSpec& spec) {
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << path;
    if (!in) return std::vector<unsigned char>();
    spec = in->spec();
    std::vector<unsigned char> bytes(spec.image_bytes(true));
    EXPECT_TRUE(in->read_image(0, 0, 0, -1, OIIO::TypeDesc::UNKNOWN, bytes.data()));
    return bytes;
  };
  for (PixelType type : {PixelType::Half, PixelType::Float}) {
    const std::string zip = outputPath("chunks-zip.exr"), piz = outputPath("chunks-piz.exr");
    writeExr(f, type, zip, {}, ExrCompression::Zip, crop);
    writeExr(f, type, piz, {}, ExrCompression::Piz, crop);
    OIIO::ImageSpec a, b;
    const std::vector<unsigned char> za = native(zip, a), pb = native(piz, b);
    EXPECT_EQ(a.channelnames, b.channelnames);
    EXPECT_EQ(a.channelformats, b.channelformats);
    EXPECT_EQ(a.nchannels, 15);
    EXPECT_EQ(std::vector<int>({a.x, a.y, a.width, a.height, a.full_width, a.full_height}), std::vector<int>({b.x, b.y, b.width, b.height, b.full_width, b.full_height}));
    EXPECT_EQ(std::vector<int>({a.x, a.y, a.width, a.height}), std::vector<int>({3, 5, f.width - 5, f.height - 9}));
    EXPECT_EQ(a.get_string_attribute("compression"), "zip");
    ASSERT_FALSE(za.empty());
    EXPECT_TRUE(za == pb) << "the zip file's samples differ from OpenEXR's own writer's";
  }
}

// What a sample becomes in the file, in every writer (zip and uncompressed chunks, OpenEXR's PIZ):
// NaN and ±Inf are written as 0, finite values beyond a half's range as ±65504 (never Inf), -0
// keeps its sign, a float channel keeps 1e6, and an id keeps its bits even when they spell a NaN.
TEST(Outputs, SamplesAreStoredFiniteAndIdsAsTheirBits) {
  Film f = renderScene(sceneFromText(kAovScene)).film;
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> given = {nan, inf, -inf, 1e6f, -1e6f, 65519.0f, -0.0f, 1e-6f, 0.25f};
  const std::vector<float> asHalf = {0, 0, 0, 65504, -65504, 65504, -0.0f, float(Imath::half(1e-6f)), 0.25f};
  const std::vector<float> asFloat = {0, 0, 0, 1e6f, -1e6f, 65519.0f, -0.0f, 1e-6f, 0.25f};
  for (size_t k = 0; k < given.size(); ++k) {
    f.color[k] = Rgb(given[k]);
    f.position[k] = Vec3(given[k]);
    f.instanceId[k] = 0x7FC00001u + uint32_t(k);  // a NaN's bits, with a payload
  }
  for (PixelType type : {PixelType::Half, PixelType::Float})
    for (ExrCompression c : {ExrCompression::Zip, ExrCompression::None, ExrCompression::Piz}) {
      const std::string path = outputPath("stored-samples.exr");
      writeExr(f, type, path, {}, c);
      auto in = OIIO::ImageInput::open(path);
      ASSERT_TRUE(in) << path;
      const OIIO::ImageSpec& spec = in->spec();
      const int r = spec.channelindex("R"), px = spec.channelindex("P.X"), id = spec.channelindex("id.instance");
      ASSERT_TRUE(r >= 0 && px >= 0 && id >= 0);
      std::vector<float> red(given.size()), pos(given.size());
      std::vector<uint32_t> ids(given.size());
      std::vector<float> row(size_t(spec.width));
      std::vector<uint32_t> idRow(size_t(spec.width));
      ASSERT_TRUE(in->read_scanlines(0, 0, 0, 1, 0, r, r + 1, OIIO::TypeDesc::FLOAT, row.data()));
      for (size_t k = 0; k < given.size(); ++k) red[k] = row[k];
      ASSERT_TRUE(in->read_scanlines(0, 0, 0, 1, 0, px, px + 1, OIIO::TypeDesc::FLOAT, row.data()));
      for (size_t k = 0; k < given.size(); ++k) pos[k] = row[k];
      ASSERT_TRUE(in->read_scanlines(0, 0, 0, 1, 0, id, id + 1, OIIO::TypeDesc::UINT32, idRow.data()));
      const std::vector<float>& want = type == PixelType::Half ? asHalf : asFloat;
      for (size_t k = 0; k < given.size(); ++k) {
        const std::string what = std::string(type == PixelType::Half ? "half" : "float") + " compression " + std::to_string(int(c)) + " sample " + std::to_string(k);
        EXPECT_EQ(std::bit_cast<uint32_t>(red[k]), std::bit_cast<uint32_t>(want[k])) << what << ": R " << red[k] << " for " << given[k];
        EXPECT_EQ(std::bit_cast<uint32_t>(pos[k]), std::bit_cast<uint32_t>(asFloat[k])) << what << ": P.X " << pos[k];  // always float
        EXPECT_EQ(idRow[k], 0x7FC00001u + uint32_t(k)) << what;
      }
    }
}

// applyToBytes reads the Standard view's codes from a table of its steps. Its bytes must be
// The Standard view's steps are baked into the build (film/standard_view_steps.inc) instead of
// found through OpenColorIO at every preview: the table must be what OpenColorIO's values give now
// (a changed film/glint.ocio or another OpenColorIO fails here). scripts/bake-view-steps sets
// GLINT_BAKE_VIEW_STEPS to the table's path to write it instead.
TEST(Outputs, BakedStandardViewStepsAreOpenColorIos) {
  const std::array<uint32_t, 255> steps = standardViewStepsFromOpenColorIO();
  if (const char* path = std::getenv("GLINT_BAKE_VIEW_STEPS")) {
    std::ofstream out(path);
    out << "// The Standard view's steps (film/view_transform.h), from OpenColorIO " << openColorIoVersion()
        << " and film/glint.ocio:\n// written by scripts/bake-view-steps, not by hand.\n";
    for (size_t c = 0; c < steps.size(); ++c) out << fmt::format("{:#010x}u,", steps[c]) << (c % 8 == 7 || c + 1 == steps.size() ? "\n" : " ");
    ASSERT_TRUE(out.good()) << path;
    GTEST_SKIP() << "wrote " << path;
  }
  const std::span<const uint32_t, 255> baked = bakedStandardViewSteps();
  size_t wrong = 0;
  for (size_t c = 0; c < steps.size(); ++c)
    if (baked[c] != steps[c] && ++wrong <= 5)
      ADD_FAILURE() << "code " << c + 1 << ": baked step " << fmt::format("{:#x}", baked[c]) << ", OpenColorIO's " << fmt::format("{:#x}", steps[c]);
  EXPECT_EQ(wrong, 0u) << "run scripts/bake-view-steps";
  EXPECT_TRUE(ViewTransform(DisplayView::Standard, 0.0f).codesFromSteps());
}

// OpenColorIO's values (apply()) rounded by OpenImageIO's own float → uint8 conversion, for every
// input: a sweep of every 613th float from 0 to 2, every float between two of the sweep's
// neighbours whose codes differ (so every value around every step of the curve), bit patterns at
// random (NaN, ±Inf, negatives, denormals, huge values), and colours at random, under exposures
// that put the steps anywhere and make v × 2^30 overflow to +Inf.
TEST(Outputs, ViewBytesAreOpenColorIosValuesRounded) {
  std::vector<float> sweep;
  for (uint32_t b = 0; b <= std::bit_cast<uint32_t>(2.0f); b += 613) sweep.push_back(std::bit_cast<float>(b));
  std::vector<float> scratch;
  std::vector<unsigned char> codes(sweep.size());
  auto check = [&](const ViewTransform& t, const std::vector<float>& in, const std::string& what) {
    std::vector<float> expected = in;
    const size_t pixels = in.size() / 3;
    t.apply(expected.data(), pixels);
    std::vector<unsigned char> ours(in.size());
    t.applyToBytes(in.data(), pixels, scratch, ours.data());
    size_t wrong = 0;
    for (size_t i = 0; i < in.size(); ++i) {
      const unsigned char want = OIIO::convert_type<float, unsigned char>(expected[i]);
      if (ours[i] != want && ++wrong <= 5)
        ADD_FAILURE() << what << ": input " << fmt::format("{:a}", in[i]) << " gives " << int(ours[i]) << ", OpenColorIO + OpenImageIO " << int(want);
    }
    EXPECT_EQ(wrong, 0u) << what;
  };
  std::vector<float> sweepRgb;
  for (float v : sweep) sweepRgb.insert(sweepRgb.end(), {v, v, v});
  for (DisplayView view : {DisplayView::Standard, DisplayView::Filmic}) {
    const ViewTransform t(view, 0.0f);
    check(t, sweepRgb, "sweep");
    std::vector<float> steps, grey = sweepRgb;
    t.apply(grey.data(), sweep.size());
    size_t changes = 0;
    for (size_t i = 1; i < sweep.size(); ++i) {
      if (OIIO::convert_type<float, unsigned char>(grey[3 * i]) == OIIO::convert_type<float, unsigned char>(grey[3 * i - 3])) continue;
      ++changes;
      for (uint32_t b = std::bit_cast<uint32_t>(sweep[i - 1]); b <= std::bit_cast<uint32_t>(sweep[i]); ++b)
        steps.insert(steps.end(), 3, std::bit_cast<float>(b));
    }
    if (view == DisplayView::Standard) {
      EXPECT_GE(changes, 255u);  // every code is reached (Filmic's reach 255 past 2)
      EXPECT_TRUE(t.codesFromSteps()) << "the Standard view's steps no longer fit the table: its codes go through OpenColorIO";
    }
    check(t, steps, "around the steps");
  }
  std::mt19937 rng(7);
  std::vector<float> bits(3 * 100000), colours(3 * 100000);
  for (float& v : bits) v = std::bit_cast<float>(uint32_t(rng()));
  for (float& v : colours) v = std::uniform_real_distribution<float>(-0.1f, 1.3f)(rng);
  bits[0] = INFINITY, bits[1] = -INFINITY, bits[2] = NAN, bits[3] = 0.0f, bits[4] = -0.0f, bits[5] = FLT_MAX, bits[6] = 1e-45f;
  for (DisplayView view : {DisplayView::Standard, DisplayView::Filmic})
    for (float stops : {-30.0f, -3.7f, 0.0f, 0.5f, 13.0f, 30.0f}) {
      const ViewTransform t(view, stops);
      check(t, bits, fmt::format("random bits, view {}, {} stops", int(view), stops));
      check(t, colours, fmt::format("random colours, view {}, {} stops", int(view), stops));
    }
  // The brightest radiances stay bright in both views at any exposure that does not darken them:
  // greys white, saturated colours with their largest channel at 255. (They were black: an
  // exposed value over FLT_MAX was +Inf, whose Standard value became 0, and ACES gave NaN for
  // saturated colours from about 2^68.)
  const std::vector<float> bright = {FLT_MAX, FLT_MAX, FLT_MAX, 1e38f, 1e38f, 1e38f, 1e30f, 1e30f, 1e30f, 1e20f, 1e20f, 1e20f,
                                     FLT_MAX, 0, 0, 0, 1e30f, 0, 0, 0, 1e21f, 1e25f, 3e24f, 0};
  for (DisplayView view : {DisplayView::Standard, DisplayView::Filmic})
    for (float stops : {0.0f, 13.0f, 30.0f}) {
      const ViewTransform t(view, stops);
      std::vector<unsigned char> out(bright.size());
      t.applyToBytes(bright.data(), bright.size() / 3, scratch, out.data());
      for (size_t i = 0; i < out.size(); i += 3) {
        const std::string what = fmt::format("view {}, {} stops, ({:g}, {:g}, {:g})", int(view), stops, bright[i], bright[i + 1], bright[i + 2]);
        EXPECT_EQ(int(std::max({out[i], out[i + 1], out[i + 2]})), 255) << what;
        if (i < 12) {
          EXPECT_TRUE(out[i] == 255 && out[i + 1] == 255 && out[i + 2] == 255) << what;  // the greys
        }
      }
    }
}

// The preview PNG, written by Glint (film/png_writer: filtered, deflated in parallel strips),
// decodes to the bytes OpenImageIO's own PNG writer writes for the same rows: a 700-row frame (11
// strips, two IDAT batches) and an odd-width crop, both views. Every chunk's CRC is checked.
// One IgzipLevel1 per thread serves every chunk and strip: each call must be a stream of its
// own, whatever came before it, and zlib must read it back.
TEST(Outputs, IgzipStreamsDoNotDependOnTheCallsBefore) {
  std::mt19937 rng(7);
  auto data = [&](size_t n, int alphabet) {
    std::vector<uint8_t> v(n);
    for (uint8_t& b : v) b = uint8_t(rng() % unsigned(alphabet));
    return v;
  };
  const std::vector<uint8_t> a = data(300000, 7), b = data(5000, 250), c = data(70000, 3);
  std::vector<uint8_t> out(400000), again(400000);
  IgzipLevel1 used;
  for (const auto* in : {&a, &b, &c}) {
    for (bool last : {false, true}) {
      IgzipLevel1 fresh;
      const size_t n = used.rawStream(in->data(), in->size(), last, out.data(), out.size());
      ASSERT_GT(n, 0u);
      ASSERT_EQ(fresh.rawStream(in->data(), in->size(), last, again.data(), again.size()), n);
      EXPECT_EQ(0, std::memcmp(out.data(), again.data(), n)) << "a reused stream's bytes differ from a fresh one's";
    }
    const size_t z = used.zlibStream(in->data(), in->size(), out.data(), out.size());
    ASSERT_GT(z, 0u);
    IgzipLevel1 fresh;
    ASSERT_EQ(fresh.zlibStream(in->data(), in->size(), again.data(), again.size()), z);
    EXPECT_EQ(0, std::memcmp(out.data(), again.data(), z));
    std::vector<uint8_t> back(in->size());
    uLongf backSize = back.size();
    ASSERT_EQ(uncompress(back.data(), &backSize, out.data(), z), Z_OK);
    EXPECT_EQ(backSize, in->size());
    EXPECT_TRUE(back == *in);
  }
  // Two raw streams, the first sync-flushed, joined behind a zlib header inflate to both inputs.
  std::vector<uint8_t> joined = {0x78, 0x01};
  for (const auto* in : {&a, &c}) {
    const size_t n = used.rawStream(in->data(), in->size(), in == &c, out.data(), out.size());
    ASSERT_GT(n, 0u);
    joined.insert(joined.end(), out.begin(), out.begin() + long(n));
  }
  uLong adler = adler32_combine(adler32_z(1, a.data(), a.size()), adler32_z(1, c.data(), c.size()), z_off_t(c.size()));
  for (int s = 24; s >= 0; s -= 8) joined.push_back(uint8_t(adler >> s));
  std::vector<uint8_t> back(a.size() + c.size());
  uLongf backSize = back.size();
  ASSERT_EQ(uncompress(back.data(), &backSize, joined.data(), joined.size()), Z_OK);
  EXPECT_TRUE(std::equal(a.begin(), a.end(), back.begin()) && std::equal(c.begin(), c.end(), back.begin() + long(a.size())));
  // No room: 0, not a truncated stream.
  EXPECT_EQ(used.zlibStream(b.data(), b.size(), out.data(), 100), 0u);
  EXPECT_EQ(used.rawStream(b.data(), b.size(), true, out.data(), 100), 0u);
}

// Each PNG row takes libpng's filter, written out here the plain way: the five filters applied
// one by one in int (Paeth as the PNG specification writes it), their bytes read as signed and
// summed in magnitude in 64 bits, the first smallest sum chosen. The sums must be those, and the
// row's bytes the chosen filter's. Rows of noise, ramps, flat
// colours, saturated values (filtered bytes of magnitude 128, the largest the 16-bit partial sums
// hold) and widths of 1 to 7 bytes (rows shorter than a pixel's three). Every filter must be
// chosen somewhere, or the test would not test the choice.
TEST(Outputs, PngRowsTakeLibpngsFilterChoice) {
  std::array<int64_t, 5> sums{};
  auto reference = [&](const std::vector<uint8_t>& cur, const std::vector<uint8_t>& prev) {
    const size_t n = cur.size();
    std::vector<uint8_t> best;
    int64_t bestSum = INT64_MAX;
    for (int f = 0; f < 5; ++f) {
      std::vector<uint8_t> t = {uint8_t(f)};
      int64_t sum = 0;
      for (size_t i = 0; i < n; ++i) {
        const int x = cur[i], a = i >= 3 ? cur[i - 3] : 0, b = prev[i], c = i >= 3 ? prev[i - 3] : 0;
        const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
        const int paeth = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
        const int predicted[5] = {0, a, b, (a + b) / 2, paeth};
        t.push_back(uint8_t(x - predicted[f]));
        sum += std::abs(int(int8_t(t.back())));
      }
      sums[size_t(f)] = sum;
      if (sum < bestSum) bestSum = sum, best = t;
    }
    return best;
  };
  std::mt19937 rng(11);
  std::vector<std::vector<uint8_t>> rows;
  for (size_t n : {1, 2, 3, 4, 5, 6, 7, 300, 3 * 1001}) {
    for (int kind = 0; kind < 6; ++kind) {
      std::vector<uint8_t> r(n);
      for (size_t i = 0; i < n; ++i) {
        const uint32_t noise = rng();
        r[i] = kind == 0   ? uint8_t(noise)                                             // noise
               : kind == 1 ? uint8_t(i / 3 * 7 + rows.size() * 3)                        // ramp across, moving down
               : kind == 2 ? uint8_t(40 + i % 3 * 50)                                     // a flat colour
               : kind == 3 ? uint8_t(i % 6 < 3 ? 128 : 0)                                 // ±128 everywhere
               : kind == 4 ? uint8_t(rows.size() * 37 + (noise % 5))                      // flat rows that change
                           : uint8_t(std::sin(double(i) / 9.0 + double(rows.size())) * 120 + 128 + noise % 3);  // smooth
      }
      rows.push_back(std::move(r));
    }
  }
  // Noise of small amplitude around ramps: rows whose five sums lie closer together.
  for (int k = 0; k < 200; ++k) {
    std::vector<uint8_t> r(3 * 1001);
    for (size_t i = 0; i < r.size(); ++i) r[i] = uint8_t(i / 3 * (k % 7) + k * 5 + rng() % 24);
    rows.push_back(std::move(r));
  }
  std::set<int> chosen;
  size_t wrong = 0;
  for (size_t k = 0; k < rows.size(); ++k) {
    const std::vector<uint8_t>& cur = rows[k];
    std::vector<uint8_t> prev(cur.size(), 0);
    for (size_t j = k; j-- > 0;)  // the nearest earlier row of the same width; zeros if none
      if (rows[j].size() == cur.size()) {
        prev = rows[j];
        break;
      }
    std::vector<uint8_t> ours(cur.size() + 1);
    filterPngRow(cur.data(), prev.data(), cur.size(), ours.data());
    const std::vector<uint8_t> want = reference(cur, prev);
    chosen.insert(want[0]);
    uint32_t ourSums[5];
    pngFilterSums(cur.data(), prev.data(), cur.size(), ourSums);
    if ((ours != want || !std::equal(sums.begin(), sums.end(), ourSums)) && ++wrong <= 5)
      ADD_FAILURE() << "row " << k << " (" << cur.size() << " bytes): filter " << int(ours[0]) << ", sums " << fmt::format("{}", ourSums)
                    << "; libpng's heuristic " << int(want[0]) << ", sums " << fmt::format("{}", sums);
  }
  EXPECT_EQ(wrong, 0u);
  EXPECT_EQ(chosen.size(), 5u) << "not every filter was chosen: " << fmt::format("{}", chosen);
}

TEST(Outputs, PreviewPngHoldsOpenImageIosBytes) {
  Scene scene = sceneFromText(kSphere, {"film.width=333", "film.height=700"});
  const Film f = renderScene(scene).film;
  auto decoded = [](const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << path;
    std::vector<unsigned char> px(in ? in->spec().image_bytes() : 0);
    if (in) {
      EXPECT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
    }
    return px;
  };
  auto crcsHold = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    const std::string d((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    size_t i = 8, chunks = 0;
    auto be32 = [&](size_t at) { return uint32_t(uint8_t(d[at])) << 24 | uint32_t(uint8_t(d[at + 1])) << 16 | uint32_t(uint8_t(d[at + 2])) << 8 | uint8_t(d[at + 3]); };
    for (; i + 12 <= d.size(); ++chunks) {
      const uint32_t n = be32(i);
      if (be32(i + 8 + n) != uint32_t(crc32(0, reinterpret_cast<const Bytef*>(d.data() + i + 4), n + 4))) return false;
      i += 12 + n;
    }
    return i == d.size() && chunks > 5;
  };
  for (DisplayView view : {DisplayView::Standard, DisplayView::Filmic}) {
    for (const PixelWindow crop : {PixelWindow{}, PixelWindow{7, 7 + 201, 33, 33 + 650}}) {
      const std::string ours = outputPath("preview-ours.png"), theirs = outputPath("preview-oiio.png");
      writePreviewPng(f, ours, crop, view, 0.5f);
      const PixelWindow w = crop.within(f.width, f.height);
      ImageFileSpec spec;
      spec.width = w.width();
      spec.height = w.height();
      spec.channels = {"R", "G", "B"};
      spec.types.assign(3, SampleType::Uint8);
      const ViewTransform t(view, 0.5f);
      writeImageFile(theirs, spec, [&](int y, float* row) {
        for (int x = 0; x < w.width(); ++x)
          for (int c = 0; c < 3; ++c) row[x * 3 + c] = f.color[f.index(w.x0 + x, w.y0 + y)][c];
        t.apply(row, size_t(w.width()));
      });
      const std::vector<unsigned char> a = decoded(ours), b = decoded(theirs);
      ASSERT_EQ(a.size(), size_t(w.width()) * size_t(w.height()) * 3);
      EXPECT_TRUE(a == b) << "view " << int(view) << ", crop " << crop.x0;
      EXPECT_TRUE(crcsHold(ours));
    }
  }
}
