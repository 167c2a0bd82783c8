// glTF materials as their authors made them (R8), checked analytically on models the tests write:
// metallic-roughness read per texel (base colour, metallic in B, roughness in G, occlusion in R,
// each times its factor), COLOR_0, and the triangle strip and fan modes.
#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "scene/gltf_import.h"
#include "scene/json_source.h"
#include "scene/pbr_mapping.h"
#include "scene/scene_parser.h"
#include "shading/material_eval.h"
#include "test_helpers.h"
#include "texture/texture_image.h"

namespace fs = std::filesystem;
using namespace glint;
using namespace glint::test;

namespace {

std::string base64(const std::string& bytes) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t n = uint32_t(uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) n |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    if (i + 2 < bytes.size()) n |= uint8_t(bytes[i + 2]);
    out += t[n >> 18 & 63];
    out += t[n >> 12 & 63];
    out += i + 1 < bytes.size() ? t[n >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? t[n & 63] : '=';
  }
  return out;
}
template <class T>
std::string bytesOf(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}
// A 4×4 8-bit RGB PNG of one colour, written beside the model.
void constantPng(const fs::path& path, int r, int g, int b) {
  auto out = OIIO::ImageOutput::create(path.string());
  OIIO::ImageSpec spec(4, 4, 3, OIIO::TypeDesc::UINT8);
  std::vector<unsigned char> px(48);
  for (int i = 0; i < 16; ++i) px[size_t(3 * i)] = uint8_t(r), px[size_t(3 * i + 1)] = uint8_t(g), px[size_t(3 * i + 2)] = uint8_t(b);
  ASSERT_TRUE(out->open(path.string(), spec) && out->write_image(OIIO::TypeDesc::UINT8, px.data()) && out->close());
}

// A unit quad in z = 0 facing +Z (positions, normals, UVs, optional COLOR_0) drawn as `mode` with
// `indices`, and `material` (a JSON object) as its only material.
std::string quadGltf(const std::string& material, const std::vector<float>& colors = {}, int mode = 4,
                     const std::vector<uint16_t>& indices = {0, 1, 2, 0, 2, 3}) {
  const std::vector<float> pos{-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0}, nrm{0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1}, uv{0, 1, 1, 1, 1, 0, 0, 0};
  std::vector<uint16_t> idx = indices;
  if (idx.size() % 2) idx.push_back(0);  // keep the next view 4-byte aligned
  const std::string data = bytesOf(pos) + bytesOf(nrm) + bytesOf(uv) + bytesOf(colors) + bytesOf(idx);
  const size_t cOff = 96 + 32, iOff = cOff + colors.size() * 4;
  std::string views = R"([{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 48},
    {"buffer": 0, "byteOffset": 96, "byteLength": 32}, {"buffer": 0, "byteOffset": )" + std::to_string(iOff) + R"(, "byteLength": )" +
                      std::to_string(indices.size() * 2) + "}";
  std::string accessors = R"([{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]},
    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}, {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
    {"bufferView": 3, "componentType": 5123, "count": )" + std::to_string(indices.size()) + R"(, "type": "SCALAR"})";
  std::string attributes = R"({"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2)";
  if (!colors.empty()) {
    views += R"(, {"buffer": 0, "byteOffset": )" + std::to_string(cOff) + R"(, "byteLength": )" + std::to_string(colors.size() * 4) + "}";
    accessors += R"(, {"bufferView": 4, "componentType": 5126, "count": 4, "type": ")" + std::string(colors.size() == 12 ? "VEC3" : "VEC4") + "\"}";
    attributes += R"(, "COLOR_0": 4)";
  }
  return R"({"asset": {"version": "2.0"}, "buffers": [{"byteLength": )" + std::to_string(data.size()) +
         R"(, "uri": "data:application/octet-stream;base64,)" + base64(data) + R"("}], "bufferViews": )" + views + "], \"accessors\": " + accessors +
         R"(], "materials": [)" + material + R"(], "meshes": [{"primitives": [{"attributes": )" + attributes + R"(}, "indices": 3, "material": 0, "mode": )" +
         std::to_string(mode) + R"(}]}], "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "textures": [{"source": 0}, {"source": 1}, {"source": 2}],
    "images": [{"uri": "base.png"}, {"uri": "mr.png"}, {"uri": "occlusion.png"}]})";
}

// The quad filling a 32×32 orthographic view, lit by an ambient light of intensity `ambient`
// only (plus `lights`), rendered with the rasterizer or with camera rays.
Film renderQuad(const fs::path& model, float ambient, bool rays = false, const std::string& lights = "") {
  const std::string scene = R"({"glint": 1, "film": {"width": 32, "height": 32, "pixel_type": "float"},
    "camera": {"type": "orthographic", "height": 2, "look_at": {"eye": [0, 0, 3], "target": [0, 0, 0]}},
    "render": {"primary": ")" + std::string(rays ? "raytraced" : "raster") + R"("},
    "objects": [{"shape": {"type": "gltf", "file": ")" + model.string() + R"("}}],
    "lights": [{"type": "ambient", "intensity": )" + std::to_string(ambient) + "}" + lights + "]}";
  Scene s = sceneFromText(scene);
  return renderScene(s).film;
}

fs::path writeModel(const std::string& dir, const std::string& gltf) {
  const fs::path d = outputPath(dir);
  fs::create_directories(d);
  std::ofstream(d / "quad.gltf") << gltf;
  return d / "quad.gltf";
}

}  // namespace

// Constant textures: an ambient-only render is I_A · M_A = I_A · (base · (1 − metallic) + F0) ·
// occlusion at every pixel, F0 = mix(0.04, base, metallic), with base = baseColorFactor × the
// sRGB-decoded texel, metallic = metallicFactor × B, occlusion = 1 + strength·(R − 1): each read
// from its texture, not from the factors alone (metallicFactor 1 without its texture: the helmet
// that rendered white).
TEST(GltfMaterials, MetallicRoughnessIsReadPerTexel) {
  const fs::path model = writeModel("gltf-pbr", quadGltf(R"({"pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0.25, 1],
      "baseColorTexture": {"index": 0}, "metallicFactor": 1, "roughnessFactor": 1, "metallicRoughnessTexture": {"index": 1}},
      "occlusionTexture": {"index": 2, "strength": 0.5}})"));
  constantPng(model.parent_path() / "base.png", 200, 100, 50);
  constantPng(model.parent_path() / "mr.png", 0, 128, 51);  // G roughness 0.502, B metallic 0.2
  constantPng(model.parent_path() / "occlusion.png", 64, 0, 0);  // R 0.251
  const float ambient = 0.75f;
  Film f = renderQuad(model, ambient);
  const Rgb base = Rgb(1.0f, 0.5f, 0.25f) * Rgb(srgbToLinear(200 / 255.0f), srgbToLinear(100 / 255.0f), srgbToLinear(50 / 255.0f));
  const float metallic = 51 / 255.0f, occlusion = 1.0f + 0.5f * (64 / 255.0f - 1.0f);
  const Rgb want = ambient * (base * (1.0f - metallic) + glm::mix(Rgb(0.04f), base, metallic)) * occlusion;
  size_t checked = 0;
  for (const Rgb& c : f.color) {
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(c[k], want[k], 1e-5f * std::max(1.0f, want[k]));
    ++checked;
  }
  EXPECT_EQ(checked, 32u * 32u);
  // The camera-ray path reads the same terms (a hit's finest level: the same constant texel).
  Film rays = renderQuad(model, ambient, true);
  for (size_t i = 0; i < f.color.size(); ++i)
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(rays.color[i][k], f.color[i][k], 1e-5f);
}

// A metal (metallic = 1) has no diffuse term and a specular colour of its base colour (times the
// lobe's normalisation), the exponent from its roughness texel: the terms at a point, and an
// ambient-only render that reflects its base colour (M_A = M_D + F0 = base).
TEST(GltfMaterials, MetalHasNoDiffuseAndReflectsItsBaseColour) {
  const fs::path model = writeModel("gltf-metal", quadGltf(R"({"pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.6, 0.3, 1],
      "baseColorTexture": {"index": 0}, "metallicRoughnessTexture": {"index": 1}}})"));
  constantPng(model.parent_path() / "base.png", 255, 255, 255);
  constantPng(model.parent_path() / "mr.png", 0, 153, 255);  // roughness 0.6, metallic 1
  constantPng(model.parent_path() / "occlusion.png", 255, 255, 255);
  Scene s = sceneFromText(R"({"glint": 1, "objects": [{"shape": {"type": "gltf", "file": ")" + model.string() + R"("}}]})");
  const Material& m = s.materials[0];
  ASSERT_TRUE(m.pbr.enabled);
  TexturePoint tp;
  tp.uv = Vec2(0.5f);
  const ShadedMaterial terms = evaluateMaterial(s, m, tp);
  EXPECT_EQ(terms.diffuse, Rgb(0.0f));
  const BlinnPhongTerms want = blinnPhongFromPbr(Rgb(0.9f, 0.6f, 0.3f), 1.0f, 0.6f);
  EXPECT_NEAR(terms.shininess, want.shininess, 1e-4f);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(terms.specular[k], Rgb(0.9f, 0.6f, 0.3f)[k] * (want.shininess + 8.0f) / 8.0f, 1e-5f);
  EXPECT_EQ(terms.ambient, Rgb(0.9f, 0.6f, 0.3f));
  for (const Rgb& c : renderQuad(model, 1.0f).color)
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(c[k], Rgb(0.9f, 0.6f, 0.3f)[k], 1e-6f);
}

// COLOR_0 multiplies the base colour: an ambient-only render of a quad whose corners are red,
// green, blue and white shows the bilinear blend of those colours (perspective-correct
// barycentrics; an orthographic view makes them affine) on both the raster and the ray path.
TEST(GltfMaterials, VertexColoursMultiplyTheBaseColour) {
  const std::vector<float> colors{1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1, 1, 1, 1, 1};  // VEC4: red, green, blue, white
  const fs::path model = writeModel("gltf-colors", quadGltf(R"({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0}})", colors));
  for (const char* png : {"base.png", "mr.png", "occlusion.png"}) constantPng(model.parent_path() / png, 255, 255, 255);
  for (bool rays : {false, true}) {
    SCOPED_TRACE(rays ? "rays" : "raster");
    Film f = renderQuad(model, 1.0f, rays);
    // Pixel (x, y) centre in the quad: the two triangles (0, 1, 2) and (0, 2, 3) interpolate the
    // corners (−1,−1) red, (1,−1) green, (1,1) blue, (−1,1) white linearly.
    for (int py = 0; py < 32; ++py)
      for (int px = 0; px < 32; ++px) {
        const float x = (px + 0.5f) / 16.0f - 1.0f, y = 1.0f - (py + 0.5f) / 16.0f;
        const Vec4 c0(1, 0, 0, 1), c1(0, 1, 0, 1), c2(0, 0, 1, 1), c3(1, 1, 1, 1);
        Vec4 c;
        if (x >= y) {  // triangle (0, 1, 2): barycentrics from the corners (−1,−1), (1,−1), (1,1)
          const float b2 = (y + 1) / 2, b1 = (x + 1) / 2 - b2, b0 = 1 - b1 - b2;
          c = b0 * c0 + b1 * c1 + b2 * c2;
        } else {  // triangle (0, 2, 3): corners (−1,−1), (1,1), (−1,1)
          const float b2 = (1 - x) / 2 - (1 - y) / 2, b1 = (x + 1) / 2, b0 = 1 - b1 - b2;
          c = b0 * c0 + b1 * c2 + b2 * c3;
        }
        if (std::abs(x - y) < 0.1f) continue;  // the diagonal: either triangle
        const Rgb want = 0.5f * Rgb(c) + Rgb(0.04f);  // M_A = base·(1 − 0) + F0, base = 0.5 × the vertex colour, F0 = 0.04
        for (int k = 0; k < 3; ++k) ASSERT_NEAR(f.color[f.index(px, py)][k], want[k], 2e-4f) << px << "," << py;
      }
  }
}

// An inline mesh's "colors" multiply Glint's own material's diffuse and ambient terms.
TEST(GltfMaterials, InlineMeshColoursMultiplyDiffuseAndAmbient) {
  Scene s = sceneFromText(R"({"glint": 1, "film": {"width": 8, "height": 8, "pixel_type": "float"},
    "camera": {"type": "orthographic", "height": 2, "look_at": {"eye": [0, 0, 3], "target": [0, 0, 0]}},
    "materials": {"m": {"ambient": [0.5, 0.5, 0.5], "diffuse": 0.2}},
    "objects": [{"shape": {"type": "mesh", "positions": [-2, -2, 0, 2, -2, 0, 0, 3, 0], "colors": [0.2, 0.4, 0.8, 0.2, 0.4, 0.8, 0.2, 0.4, 0.8]}, "material": "m"}],
    "lights": [{"type": "ambient", "intensity": 1}]})");
  Film f = renderScene(s).film;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.color[f.index(4, 4)][k], 0.5f * Rgb(0.2f, 0.4f, 0.8f)[k], 1e-6f);
}

// TRIANGLE_STRIP and TRIANGLE_FAN become the triangle lists glTF defines (strip triangle k is
// (k, k+1, k+2) with every other one's first two swapped; fan triangle k is (0, k+1, k+2)): the
// same mesh, index for index, as the list written out, and so the same pixels.
TEST(GltfMaterials, StripsAndFansEqualTheirTriangleLists) {
  const std::string material = R"({"pbrMetallicRoughness": {"metallicFactor": 0}})";
  struct Case { int mode; std::vector<uint16_t> indices, list; };
  for (const Case& c : std::vector<Case>{{5, {0, 1, 3, 2}, {0, 1, 3, 3, 1, 2}}, {6, {0, 1, 2, 3}, {0, 1, 2, 0, 2, 3}}}) {
    SCOPED_TRACE(c.mode);
    const fs::path strip = writeModel("gltf-mode-" + std::to_string(c.mode), quadGltf(material, {}, c.mode, c.indices));
    const fs::path list = writeModel("gltf-mode-" + std::to_string(c.mode) + "-list", quadGltf(material, {}, 4, c.list));
    for (const fs::path& dir : {strip.parent_path(), list.parent_path()})
      for (const char* png : {"base.png", "mr.png", "occlusion.png"}) constantPng(dir / png, 255, 255, 255);
    Scene a = sceneFromText(R"({"glint": 1, "objects": [{"shape": {"type": "gltf", "file": ")" + strip.string() + R"("}}]})");
    Scene b = sceneFromText(R"({"glint": 1, "objects": [{"shape": {"type": "gltf", "file": ")" + list.string() + R"("}}]})");
    ASSERT_EQ(a.meshes.size(), 1u);
    EXPECT_EQ(a.meshes[0]->indices, b.meshes[0]->indices);
    EXPECT_EQ(renderQuad(strip, 1.0f, false, R"(, {"type": "directional", "direction": [0.3, -0.2, -1]})").color,
              renderQuad(list, 1.0f, false, R"(, {"type": "directional", "direction": [0.3, -0.2, -1]})").color);
  }
}

// A texture with `texCoord: 1` reads TEXCOORD_1 (MultiUVTest's emission map): bound to the second
// UV set, interpolated per pixel with its own derivatives, and different from the same texture
// read through TEXCOORD_0 (which it once was, with a warning). Without lights the image is the
// emission alone, so what it reads shows directly.
TEST(GltfMaterials, SecondUvSetIsRead) {
  const std::string scene = R"({"glint": 1, "film": {"width": 64, "height": 64, "pixel_type": "float"},
    "camera": {"look_at": {"eye": [0, 0, 3], "target": [0, 0, 0]}},
    "objects": [{"shape": {"type": "gltf", "file": "assets/multiuv/MultiUVTest.gltf"}}]})";
  Scene s = sceneFromText(scene);
  ASSERT_EQ(s.materials.size(), 1u);
  const TextureBinding& emission = s.materials[0].maps[kMapEmission];
  ASSERT_TRUE(emission.bound());
  EXPECT_EQ(emission.coordinates, TexCoordSource::Uv1);
  EXPECT_TRUE(s.materials[0].readsUv1());
  for (const auto& w : s.warnings.messages) EXPECT_EQ(w.find("TEXCOORD_1"), std::string::npos) << w;
  const Film second = renderScene(s).film;
  Scene first = sceneFromText(scene);
  first.materials[0].maps[kMapEmission].coordinates = TexCoordSource::Uv;
  const Film onUv0 = renderScene(first).film;
  size_t differ = 0, lit = 0;
  for (size_t i = 0; i < second.color.size(); ++i) {
    differ += second.color[i] != onUv0.color[i];
    lit += second.color[i] != Rgb(0.0f);
  }
  EXPECT_GT(lit, 500u);
  EXPECT_GT(differ, lit / 4);
  // The ray-traced primaries read the same set (at the finest level): close to the raster image.
  Scene rays = sceneFromText(scene);
  rays.render.rayTracedPrimary = true;
  const Film traced = renderScene(rays).film;
  double diff = 0.0;
  for (size_t i = 0; i < traced.color.size(); ++i) diff += glm::length(traced.color[i] - second.color[i]);
  EXPECT_LT(diff / double(traced.color.size()), 0.05);
}
