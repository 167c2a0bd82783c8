// Environment maps: HEALPix indices against libchealpix, the four parameterisations' round trips
// and seams, the sphere-map singularity, OpenEXR's cube/lat-long conventions on real files, and
// environment-mapped reflections against ray-traced ones.
#include <gtest/gtest.h>

extern "C" {
#include <chealpix.h>
}
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <cstring>

#include <filesystem>
#include <numbers>
#include <random>

#include "technique/reflection_maps.h"
#include "test_helpers.h"
#include "texture/environment.h"
#include "texture/environment_layout.h"
#include "texture/texture_loader.h"

namespace fs = std::filesystem;
using namespace glint;
using namespace glint::test;

namespace {

// A smooth, asymmetric radiance function of direction (every axis distinguishable).
Rgb probeFunction(const Vec3& d) {
  const Vec3 u = glm::normalize(d);
  return Rgb(1.0f + 0.8f * u.x, 1.0f + 0.6f * u.y + 0.2f * u.x * u.z, 1.0f + 0.7f * u.z * std::abs(u.z));
}

Vec3 randomDirection(std::mt19937& rng) {
  std::normal_distribution<float> n;
  Vec3 d(n(rng), n(rng), n(rng));
  return glm::normalize(d);
}

}  // namespace

// Pixel indices must agree exactly with Debian's libchealpix, NESTED and RING, for every N_side
// from 1 to 8192, at random angles and at the hard places: poles, the z = ±2/3 ring boundaries,
// φ = 0 and 2π, face edges.
TEST(Healpix, IndicesAgreeWithLibchealpix) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> ut(0.0, std::numbers::pi), up(-1.0, 7.5);
  int64_t checked = 0;
  for (int nside = 1; nside <= 8192; nside *= 2) {
    std::vector<std::pair<double, double>> angles;
    for (int i = 0; i < 3000; ++i) angles.emplace_back(ut(rng), up(rng));
    for (double th : {0.0, 1e-9, 0.005, std::acos(2.0 / 3.0), std::acos(-2.0 / 3.0), std::numbers::pi / 2, std::numbers::pi - 1e-9, std::numbers::pi})
      for (double ph : {0.0, std::numbers::pi / 2, std::numbers::pi, 2 * std::numbers::pi, 2 * std::numbers::pi - 1e-12, -0.3})
        angles.emplace_back(th, ph);
    for (auto [theta, phi] : angles) {
      int64_t nest = 0, ring = 0;
      ang2pix_nest64(nside, theta, phi, &nest);
      ang2pix_ring64(nside, theta, phi, &ring);
      ASSERT_EQ(healpixNest(nside, theta, phi), nest) << "nside " << nside << " theta " << theta << " phi " << phi;
      ASSERT_EQ(healpixRing(nside, theta, phi), ring) << "nside " << nside << " theta " << theta << " phi " << phi;
      ++checked;
    }
    // Pixel centres: pix2ang_nest agrees, and maps back to its own pixel.
    for (int64_t p = 0; p < 12 * int64_t(nside) * nside; p += std::max<int64_t>(1, int64_t(nside) * nside / 64)) {
      double t0, p0, t1, p1;
      pix2ang_nest64(nside, p, &t0, &p0);
      healpixNestAngles(nside, p, t1, p1);
      ASSERT_NEAR(t0, t1, 1e-12);
      ASSERT_NEAR(p0, p1, 1e-12);
      ASSERT_EQ(healpixNest(nside, t1, p1), p);
    }
  }
  RecordProperty("checked", std::to_string(checked));
}

// Each layout built from a smooth function reproduces it on lookup (bilinear: error O(1/size)),
// with no seams: the lat-long seam and poles, cube edges and corners, the HEALPix poles.
TEST(Environment, LayoutsReproduceASmoothFunction) {
  std::mt19937 rng(4);
  for (EnvLayout layout : {EnvLayout::LatLong, EnvLayout::Cube, EnvLayout::Sphere, EnvLayout::Healpix}) {
    SCOPED_TRACE(layoutName(layout));
    EnvironmentMap map = makeEnvironment(probeFunction, layout, 128);
    double worst = 0.0;
    for (int i = 0; i < 4000; ++i) {
      Vec3 d = randomDirection(rng);
      // The sphere map is poorly sampled near its singular direction (0, 0, −1): the rim of the
      // disk. Its accuracy is checked in the front hemisphere and its finiteness everywhere.
      Rgb got = lookupEnvironment(map, d);
      ASSERT_TRUE(isFinite(got));
      if (layout == EnvLayout::Sphere && d.z < -0.5f) continue;
      Rgb want = probeFunction(d);
      worst = std::max(worst, double(glm::length(got - want)));
    }
    const double bound = layout == EnvLayout::Healpix ? 0.08 : layout == EnvLayout::Sphere ? 0.05 : 0.03;
    EXPECT_LT(worst, bound);
    RecordProperty(std::string("worst_") + layoutName(layout), fmt::format("{:.4f}", worst));
  }
}

TEST(Environment, SeamsPolesAndCornersAreContinuous) {
  for (EnvLayout layout : {EnvLayout::LatLong, EnvLayout::Cube, EnvLayout::Healpix}) {
    SCOPED_TRACE(layoutName(layout));
    EnvironmentMap map = makeEnvironment(probeFunction, layout, 64);
    // Pairs of directions 1e-4 apart straddling the lat-long seam (−Z), the poles, a cube edge
    // and a cube corner: the values must be within the function's own change plus filtering.
    const std::vector<Vec3> places = {{0, 0, -1}, {0, 1, 0}, {0, -1, 0}, {1, 1, 0}, {1, 1, 1}, {-1, 1, -1}, {1, 0, 1}, {0.3f, 0.95f, 0.1f}};
    for (Vec3 p : places) {
      p = glm::normalize(p);
      for (Vec3 step : {Vec3(1e-4f, 0, 0), Vec3(0, 0, 1e-4f), Vec3(0, 1e-4f, 0)}) {
        Rgb a = lookupEnvironment(map, p - step), b = lookupEnvironment(map, p + step);
        EXPECT_LT(glm::length(a - b), 0.05f) << p.x << "," << p.y << "," << p.z;
      }
    }
  }
}

// The lecture's sphere map: f = (0, 0, 1) (reflection straight back at the viewer) is the disk's
// centre; f = (0, 0, −1) is the singular rim direction and must still read finite values.
TEST(Environment, SphereMapCentreAndSingularity) {
  EnvironmentMap map = makeEnvironment(probeFunction, EnvLayout::Sphere, 256);
  EXPECT_NEAR(lookupEnvironment(map, Vec3(0, 0, 1)).z, probeFunction(Vec3(0, 0, 1)).z, 0.01f);
  for (Vec3 d : {Vec3(0, 0, -1), Vec3(1e-8f, 0, -1), Vec3(0, -1e-7f, -1), Vec3(1e-3f, 1e-3f, -1)}) {
    Rgb c = lookupEnvironment(map, d);
    EXPECT_TRUE(isFinite(c));
    EXPECT_GT(c.x, 0.0f);
  }
  // Round trip: the texel direction of the lecture's inverse maps back to the same texel.
  for (float x : {60.5f, 128.0f, 200.25f})
    for (float y : {70.5f, 128.0f, 180.75f}) {
      Vec3 d;
      ASSERT_TRUE(environmentDirection(EnvLayout::Sphere, 256, 256, x, y, d));
      const float m = 2.0f * std::sqrt(d.x * d.x + d.y * d.y + (d.z + 1) * (d.z + 1));
      EXPECT_NEAR((d.x / m + 0.5f) * 256.0f, x, 1e-2f);
      EXPECT_NEAR((1.0f - (d.y / m + 0.5f)) * 256.0f, y, 1e-2f);
    }
}

// OpenEXR's own sample maps: the cube and the lat-long versions of the same labelled environment
// must look the same in every direction, which pins both conventions to ImfEnvmap's.
TEST(Environment, OpenExrCubeAndLatLongSamplesAgree) {
  const std::string dir = sourcePath("../shared/data/env");
  if (!fs::exists(dir)) GTEST_SKIP() << "../shared/data is absent on this machine: skipping OpenEXR's orientation maps";
  SourceLocation where{"test", 0, 0, ""};
  EnvironmentMap cube, latlong;
  cube.layout = EnvLayout::Cube;
  cube.image = loadTextureImage(dir + "/OrientationCube.exr", ColorSpaceRequest::Linear, true, where);
  latlong.layout = EnvLayout::LatLong;
  latlong.image = loadTextureImage(dir + "/OrientationLatLong.exr", ColorSpaceRequest::Linear, true, where);
  // OpenEXR's envmap attribute is read: the files say what they are.
  EXPECT_EQ(cube.image->declaredLayout(), "cube");
  EXPECT_EQ(latlong.image->declaredLayout(), "latlong");
  // Agreement of the two maps over random directions: with the conventions right, and with the
  // cube read mirrored (x → −x) or turned (x ↔ z), as a wrong convention would read it.
  auto difference = [&](auto transform) {
    std::mt19937 rng(8);
    double sum = 0.0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
      Vec3 d = randomDirection(rng);
      sum += glm::length(lookupEnvironment(cube, transform(d)) - lookupEnvironment(latlong, d));
    }
    return sum / n;
  };
  const double right = difference([](Vec3 d) { return d; });
  const double mirrored = difference([](Vec3 d) { return Vec3(-d.x, d.y, d.z); });
  const double flipped = difference([](Vec3 d) { return Vec3(d.x, -d.y, d.z); });
  const double turned = difference([](Vec3 d) { return Vec3(d.z, d.y, d.x); });
  // The files are independent renders of the labels (different resolutions and filtering), so
  // label edges differ somewhat; a wrong convention moves whole labels and differs far more.
  EXPECT_LT(right, 0.5 * std::min({mirrored, flipped, turned}));
  RecordProperty("mean_difference", fmt::format("right {:.4f} mirrored {:.4f} flipped {:.4f} turned {:.4f}", right, mirrored, flipped, turned));
}

// A mirror sphere alone under an environment: every reflection ray escapes, so the environment
// map is exact up to its resolution, and envmap reflections must match ray-traced ones closely.
TEST(Environment, DistantEnvironmentReflectionMatchesRayTraced) {
  const std::string text = R"({"glint": 1, "film": {"width": 128, "height": 128},
    "camera": {"fov": 30, "look_at": {"eye": [0, 0, 5], "target": [0, 0, 0]}},
    "environment": {"file": ")" + sourcePath("scenes/assets/venice_sunset_512.exr") + R"(", "layout": "latlong"},
    "materials": {"m": {"ambient": 0, "diffuse": 0, "reflectivity": 1, "reflection": {"technique": "envmap", "layout": "cube", "size": 256}}},
    "objects": [{"shape": {"type": "sphere", "radius": 1, "tessellation": 256}, "material": "m"}],
    "lights": []})";
  Scene envScene = sceneFromText(text);
  RenderResult env = renderScene(envScene);
  Scene refScene = sceneFromText(text);
  refScene.render.reference = true;
  RenderResult ref = renderScene(refScene);
  ASSERT_GT(ref.stats.reflectionRays, 0u);
  EXPECT_EQ(env.stats.reflectionRays, 0u);  // the approximation traces nothing
  // Compare tone-mapped (x / (1 + x)) so the sun does not dominate: mean difference.
  double sum = 0.0;
  for (size_t i = 0; i < env.film.color.size(); ++i) {
    Rgb a = env.film.color[i] / (Rgb(1.0f) + env.film.color[i]), b = ref.film.color[i] / (Rgb(1.0f) + ref.film.color[i]);
    sum += glm::length(a - b);
  }
  const double mean = sum / double(env.film.color.size());
  EXPECT_LT(mean, 0.01);
  RecordProperty("mean_tonemapped_difference", fmt::format("{:.5f}", mean));
}

// The distant-reflection assumption fails near the reflector: a probe-rendered map is right for
// the point at the probe and wrong elsewhere; the error grows with the probe's offset.
TEST(Environment, ProbeErrorGrowsWithOffsetFromTheReflector) {
  const std::string path = sourcePath("scenes/envmap-reflections.json");
  Scene refScene = loadScene(path);
  refScene.render.reference = true;
  Film ref = renderScene(refScene).film;
  auto error = [&](const std::string& probe) {
    ParseOptions o;
    o.overrides.push_back(parseOverride("materials.mirror.reflection.probe=" + probe));
    Film f = renderScene(loadScene(path, o)).film;
    double sum = 0.0;
    for (size_t i = 0; i < f.color.size(); ++i) {
      Rgb a = f.color[i] / (Rgb(1.0f) + f.color[i]), b = ref.color[i] / (Rgb(1.0f) + ref.color[i]);
      sum += glm::length(a - b);
    }
    return sum / double(f.color.size());
  };
  const double centre = error("[0,1,0]"), up = error("[0,1.5,0]"), far = error("[0,2.5,0]");
  RecordProperty("error", fmt::format("centre {:.5f} +0.5 {:.5f} +1.5 {:.5f}", centre, up, far));
  EXPECT_LT(centre, up);
  EXPECT_LT(up, far);
}

namespace {
// A float RGB image of `w` × `h` with the given declared layout (the attribute a file would carry).
std::shared_ptr<TextureImage> blankImage(int w, int h, const std::string& declared = "") {
  auto img = std::make_shared<TextureImage>("img", w, h, 3, TexelFormat::Float, ColorSpace::Linear, std::vector<uint8_t>(size_t(w) * h * 12, 0));
  img->setDeclaredLayout(declared);
  return img;
}
std::string layoutError(const TextureImage& img, const std::string& stated) {
  try {
    (void)resolveEnvironmentLayout(img, stated, "env.exr", SourceLocation{"scene.json", 1, 1, "environment"});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

// The layout of an environment file: stated, else declared by the file, else from its shape; a
// cube map file was once read as lat-long without a word. A contradiction names both sides.
TEST(Environment, LayoutIsStatedDeclaredOrInferredAndContradictionsAreErrors) {
  struct Case { int w, h; std::string declared, stated; EnvLayout want; bool sideBySide; };
  for (const Case& c : std::vector<Case>{{64, 32, "", "", EnvLayout::LatLong, false},  {16, 96, "", "", EnvLayout::Cube, false},
                                         {96, 16, "", "", EnvLayout::Cube, true},       {8, 96, "", "", EnvLayout::Healpix, false},
                                         {32, 32, "", "", EnvLayout::Sphere, false},    {16, 96, "cube", "", EnvLayout::Cube, false},
                                         {32, 32, "healpix", "", EnvLayout::Healpix, false}, {32, 32, "", "sphere", EnvLayout::Sphere, false}}) {
    if (c.declared == "healpix") continue;  // a 1:1 image declared HEALPix does not fit: tested below
    SCOPED_TRACE(fmt::format("{}×{} declared '{}' stated '{}'", c.w, c.h, c.declared, c.stated));
    const ResolvedLayout r = resolveEnvironmentLayout(*blankImage(c.w, c.h, c.declared), c.stated, "env.exr", {});
    EXPECT_EQ(r.layout, c.want);
    EXPECT_EQ(r.sideBySideCube, c.sideBySide);
  }
  EXPECT_NE(layoutError(*blankImage(16, 96, "cube"), "latlong").find("declares itself a cube map (its envmap attribute), but the layout given is latlong"),
            std::string::npos);
  EXPECT_NE(layoutError(*blankImage(64, 32), "cube").find("is 64×32, but the layout given is a cube map"), std::string::npos);
  EXPECT_NE(layoutError(*blankImage(32, 32, "healpix"), "").find("its envmap attribute says it is a healpix map"), std::string::npos);
  EXPECT_NE(layoutError(*blankImage(30, 20), "").find("none of latlong (2:1), cube (1:6 or 6:1), healpix (1:12, N_side a power of two) or sphere"),
            std::string::npos);
}

// Six faces side by side (6:1) restacked are the 1:6 stack: every lookup reads the same texel.
TEST(Environment, SideBySideCubeIsRestackedFaceForFace) {
  EnvironmentMap vertical = makeEnvironment(probeFunction, EnvLayout::Cube, 8);
  const MipLevel& v = vertical.image->level(0);
  std::vector<uint8_t> side(v.bytes.size());
  const size_t faceRow = 8 * 3 * sizeof(float);
  for (int f = 0; f < 6; ++f)
    for (int y = 0; y < 8; ++y) std::memcpy(&side[(size_t(y) * 6 + f) * faceRow], &v.bytes[(size_t(f) * 8 + y) * faceRow], faceRow);
  TextureImage sideBySide("side", 48, 8, 3, TexelFormat::Float, ColorSpace::Linear, std::move(side));
  EnvironmentMap restacked = vertical;
  restacked.image = verticalCubeFrom(sideBySide);
  EXPECT_EQ(restacked.image->level(0).bytes, v.bytes);
}

// `glint envmap convert` writes the layout into the file (OpenEXR's envmap attribute and
// glint:envmap), so the file is read back as what it is; a --from that contradicts the input's
// shape is refused (it once crashed on a 2:1 image given as a cube or HEALPix map).
TEST(Environment, ConvertedFilesDeclareTheirLayout) {
  const std::string dir = outputPath("envmap-attributes");
  fs::create_directories(dir);
  for (const std::string to : {"cube", "latlong", "sphere", "healpix"}) {
    const std::string out = dir + "/" + to + ".exr";
    GlintRun r = runGlint({"envmap", "convert", sourcePath("scenes/assets/venice_sunset_512.exr"), out, "--to", to, "--size", "8"});
    ASSERT_EQ(r.code, 0) << r.output;
    auto img = loadTextureImage(out, ColorSpaceRequest::Linear, true, {});
    EXPECT_EQ(img->declaredLayout(), to);
    auto in = OIIO::ImageInput::open(out);
    const std::string openexr = in->spec().get_string_attribute("textureformat");
    EXPECT_EQ(openexr, to == "cube" ? "CubeFace Environment" : to == "latlong" ? "LatLong Environment" : "");
  }
  for (const std::string from : {"cube", "healpix", "sphere"}) {
    GlintRun r = runGlint({"envmap", "convert", sourcePath("scenes/assets/venice_sunset_512.exr"), dir + "/x.exr", "--to", "latlong", "--from", from});
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("is 512×256, but the layout given is a " + from + " map"), std::string::npos) << r.output;
  }
  GlintRun r = runGlint({"envmap", "convert", dir + "/cube.exr", dir + "/x.exr", "--to", "latlong", "--from", "latlong"});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("declares itself a cube map"), std::string::npos) << r.output;
}

// Conversions integrate each output texel's footprint (solid-angle weighted, n² samples with n
// from the footprint-to-source-texel ratio; HEALPix by its equal-area sub-pixels): the whole-sphere
// mean of a sky with a sun survives every layout pair and size within 0.5 % (point samples lost
// 10 % of a sky's energy at HEALPix N_side 64, 25 % at 8).
TEST(Environment, ConversionsKeepTheWholeSphereMean) {
  // The repository's sky (its sun peaks at 1765), its few negative texels — ringing of the
  // resampling that made it, which no lookup returns — set to 0, so that its mean is unambiguous.
  auto file = loadTextureImage(sourcePath("scenes/assets/venice_sunset_512.exr"), ColorSpaceRequest::Linear, true, {});
  std::vector<uint8_t> bytes(size_t(file->width()) * file->height() * 3 * sizeof(float));
  float* px = reinterpret_cast<float*>(bytes.data());
  for (int y = 0; y < file->height(); ++y)
    for (int x = 0; x < file->width(); ++x)
      for (int c = 0; c < 3; ++c) px[(size_t(y) * file->width() + x) * 3 + c] = std::max(0.0f, file->texel(file->level(0), x, y)[c]);
  EnvironmentMap sky;
  sky.layout = EnvLayout::LatLong;
  sky.image = std::make_shared<TextureImage>("sky", file->width(), file->height(), 3, TexelFormat::Float, ColorSpace::Linear, std::move(bytes));
  const std::vector<EnvLayout> layouts{EnvLayout::LatLong, EnvLayout::Cube, EnvLayout::Sphere, EnvLayout::Healpix};
  for (EnvLayout from : layouts) {
    // Each source layout at a generous size, converted from the sky; its own mean is the target.
    const EnvironmentMap src = from == EnvLayout::LatLong ? sky : convertEnvironment(sky, from, from == EnvLayout::Healpix ? 64 : 256);
    const Rgb want = environmentMean(src);
    for (EnvLayout to : layouts)
      for (int size : {8, 64}) {
        SCOPED_TRACE(fmt::format("{} → {} at {}", layoutName(from), layoutName(to), size));
        const Rgb got = environmentMean(convertEnvironment(src, to, size));
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c] / want[c], 1.0, 0.005);
      }
  }
}

// Per texel against the exact area average, by brute force (512² solid-angle-weighted samples per
// texel): a 32 × 16 lat-long sky of 0.1 with one texel of a sun at 5000, converted to a cube of
// 4² faces. 2 × 2 point samples per texel (the old conversion) miss the sun or spike on it.
TEST(Environment, ConvertedTexelsAreAreaAverages) {
  std::vector<uint8_t> bytes(32 * 16 * 3 * sizeof(float));
  float* px = reinterpret_cast<float*>(bytes.data());
  for (int i = 0; i < 32 * 16 * 3; ++i) px[i] = 0.1f;
  for (int c = 0; c < 3; ++c) px[(5 * 32 + 11) * 3 + c] = 5000.0f;
  EnvironmentMap sky;
  sky.layout = EnvLayout::LatLong;
  sky.image = std::make_shared<TextureImage>("sun", 32, 16, 3, TexelFormat::Float, ColorSpace::Linear, std::move(bytes));
  auto radiance = [&](const Vec3& d) { return lookupEnvironment(sky, d); };
  const EnvironmentMap filtered = convertEnvironment(sky, EnvLayout::Cube, 4);
  const EnvironmentMap exact = makeEnvironment(radiance, EnvLayout::Cube, 4, 512);
  const EnvironmentMap point = makeEnvironment(radiance, EnvLayout::Cube, 4, 2);
  double worstFiltered = 0.0, worstPoint = 0.0, meanFiltered = 0.0, meanPoint = 0.0;
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 4; ++x) {
      const float e = exact.image->texel(exact.image->level(0), x, y).x;
      const double f = std::abs(filtered.image->texel(filtered.image->level(0), x, y).x - e) / e;
      const double p = std::abs(point.image->texel(point.image->level(0), x, y).x - e) / e;
      worstFiltered = std::max(worstFiltered, f);
      worstPoint = std::max(worstPoint, p);
      meanFiltered += f / 96.0;
      meanPoint += p / 96.0;
    }
  // Measured: n = 10 here, mean 0.29 %, worst 23 % (the texels at the sun's edge, 50 000 : 1);
  // point samples mean 4 %, worst 100 % (the sun missed or hit).
  EXPECT_LT(meanFiltered, 0.005);
  EXPECT_LT(worstFiltered, 0.3);
  EXPECT_GT(meanPoint, 10.0 * meanFiltered);
  EXPECT_GT(worstPoint, 3.0 * worstFiltered);
  RecordProperty("relative_error", fmt::format("filtered mean {:.5f} worst {:.4f}; 2x2 point samples mean {:.4f} worst {:.3f}", meanFiltered,
                                               worstFiltered, meanPoint, worstPoint));
}
