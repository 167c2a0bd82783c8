#include "scene/gltf_import.h"

#include <fmt/format.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <filesystem>
#include <cstdint>
#include <map>
#include <numeric>
#include <glm/gtc/quaternion.hpp>

#include "core/checked_math.h"
#include "scene/gltf_accessors.h"
#include "texture/image_checks.h"
#include "scene/gltf_files.h"
#include "scene/mesh_repair.h"
#include "scene/pbr_mapping.h"
#include "texture/texture_loader.h"

namespace glint {

Material materialFromPbr(const std::string& name, Rgb baseColor, float metallic, float roughness, Rgb emissive, bool doubleSided) {
  Material m;
  m.name = name;
  // The one mapping (scene/pbr_mapping.h), here on the constants; textured materials apply it per point.
  const BlinnPhongTerms t = blinnPhongFromPbr(baseColor, metallic, roughness);
  m.diffuse = t.diffuse;
  m.specular = t.specular;
  m.shininess = t.shininess;
  m.ambient = t.ambient;
  m.emission = emissive;
  m.twoSided = doubleSided;
  return m;
}

namespace {

// glTF textures → Scene::textures and bindings: sampler wrap and filter, KHR_texture_transform.
// An image that cannot be decoded leaves the term untextured, with a warning.
struct GltfTextures {
  const tinygltf::Model& model;
  const std::string& path;
  const std::string& prefix;
  const SourceLocation& where;
  Scene& scene;
  const std::map<int, std::vector<unsigned char>>& encoded;
  const LoadContext& context;
  std::map<std::pair<int, bool>, int> loaded;  // (image, as colour) → Scene::textures, −1 failed
  std::map<std::pair<int, bool>, TextureDecodeResult> decoded;  // decoded ahead by predecode()

  static WrapMode wrap(int gl) {
    return gl == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE ? WrapMode::Clamp : gl == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT ? WrapMode::Mirror : WrapMode::Repeat;
  }
  static FilterMode filter(int minFilter) {
    switch (minFilter) {
      case TINYGLTF_TEXTURE_FILTER_NEAREST: return FilterMode::Nearest;
      case TINYGLTF_TEXTURE_FILTER_LINEAR: return FilterMode::Bilinear;
      case TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_NEAREST:
      case TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_NEAREST: return FilterMode::NearestMip;
      default: return FilterMode::Trilinear;  // LINEAR_MIPMAP_LINEAR, NEAREST_MIPMAP_LINEAR, or unset
    }
  }

  std::string label(int index) const { return fmt::format("{} image {}", path, index); }
  // The decoder is chosen by the bytes' signature; glTF allows PNG and JPEG.
  static std::string extension(const std::vector<unsigned char>& b) { return isJpeg(b) ? ".jpg" : ".png"; }

  // Every image the materials will bind (importMaterial's bind calls, in their order), decoded at
  // once before they bind (decodeTextureImages: sizes charged in this order, then the decodes in
  // parallel); image() then takes the results, and its warnings stay where they were.
  void predecode() {
    std::vector<std::pair<int, bool>> keys;
    const auto want = [&](int textureIndex, bool asColor) {
      if (textureIndex < 0 || textureIndex >= static_cast<int>(model.textures.size())) return;
      const int source = model.textures[size_t(textureIndex)].source;
      if (source < 0 || source >= static_cast<int>(model.images.size()) || !encoded.count(source)) return;
      if (std::find(keys.begin(), keys.end(), std::make_pair(source, asColor)) == keys.end()) keys.emplace_back(source, asColor);
    };
    for (const auto& gm : model.materials) {
      want(gm.pbrMetallicRoughness.baseColorTexture.index, true);
      want(gm.pbrMetallicRoughness.metallicRoughnessTexture.index, false);
      want(gm.occlusionTexture.index, false);
      want(gm.normalTexture.index, false);
      want(gm.emissiveTexture.index, true);
    }
    std::vector<TextureDecodeRequest> requests;
    for (const auto& [index, asColor] : keys) {
      const auto& b = encoded.at(index);
      requests.push_back({&b, extension(b), label(index), asColor});
    }
    std::vector<TextureDecodeResult> results = decodeTextureImages(requests, ColorSpaceRequest::Auto, where, context);
    for (size_t i = 0; i < keys.size(); ++i) decoded[keys[i]] = std::move(results[i]);
  }

  int image(int index, bool asColor) {
    auto key = std::make_pair(index, asColor);
    if (auto it = loaded.find(key); it != loaded.end()) return it->second;
    int& slot = loaded[key] = -1;
    auto bytes = encoded.find(index);
    if (bytes == encoded.end()) {
      scene.warnings.add(label(index) + ": no image data (missing file?); the term is not textured");
      return slot;
    }
    TextureDecodeResult r;
    if (auto d = decoded.find(key); d != decoded.end()) {
      r = std::move(d->second);
    } else {
      try {
        r.image = decodeTextureImage(bytes->second, extension(bytes->second), label(index), ColorSpaceRequest::Auto, asColor, where, context);
      } catch (const InputError& e) {
        r.error = e.what();
      }
    }
    if (!r.image) {
      scene.warnings.add(r.error + "; the term is not textured");
      return slot;
    }
    Texture t;
    t.name = fmt::format("{}/image{}", prefix, index);
    t.image = std::move(r.image);
    scene.textures.push_back(std::move(t));
    slot = static_cast<int>(scene.textures.size() - 1);
    return slot;
  }

  TextureBinding bind(int textureIndex, int texCoord, const tinygltf::ExtensionMap& ext, bool asColor, const std::string& material) {
    TextureBinding b;
    if (textureIndex < 0 || textureIndex >= static_cast<int>(model.textures.size())) {
      scene.warnings.add(fmt::format("{}: material {} names texture {}, which does not exist", path, material, textureIndex));
      return b;
    }
    const auto& tex = model.textures[textureIndex];
    if (tex.source < 0 || tex.source >= static_cast<int>(model.images.size())) {
      scene.warnings.add(fmt::format("{}: texture {} has no image Glint can read", path, textureIndex));
      return b;
    }
    if (tex.sampler >= 0 && tex.sampler < static_cast<int>(model.samplers.size())) {
      const auto& smp = model.samplers[tex.sampler];
      b.sampler.wrapU = wrap(smp.wrapS);
      b.sampler.wrapV = wrap(smp.wrapT);
      b.sampler.filter = filter(smp.minFilter);
    }
    if (auto it = ext.find("KHR_texture_transform"); it != ext.end()) {
      const tinygltf::Value& v = it->second;
      auto pair = [&](const char* key, Vec2 fallback) {
        if (!v.Has(key) || !v.Get(key).IsArray() || v.Get(key).ArrayLen() != 2) return fallback;
        Vec2 r(static_cast<float>(v.Get(key).Get(0).GetNumberAsDouble()), static_cast<float>(v.Get(key).Get(1).GetNumberAsDouble()));
        return isFinite(r) ? r : fallback;
      };
      b.transform.offset = pair("offset", Vec2(0.0f));
      b.transform.scale = pair("scale", Vec2(1.0f));
      if (v.Has("rotation")) {
        double r = v.Get("rotation").GetNumberAsDouble();
        b.transform.rotationRadians = std::isfinite(r) ? static_cast<float>(r) : 0.0f;
      }
      if (v.Has("texCoord")) texCoord = v.Get("texCoord").GetNumberAsInt();
    }
    if (texCoord == 1) b.coordinates = TexCoordSource::Uv1;
    else if (texCoord != 0)
      scene.warnings.add(fmt::format("{}: material {} reads TEXCOORD_{}; Glint reads TEXCOORD_0 and TEXCOORD_1 only (TEXCOORD_0 is used)", path, material, texCoord));
    b.texture = image(tex.source, asColor);
    return b;
  }
};

DMat4 nodeTransform(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    DMat4 m;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m[c][r] = n.matrix[c * 4 + r];  // column-major
    return m;
  }
  DMat4 t(1.0), r(1.0), s(1.0);
  if (n.translation.size() == 3) t = glm::translate(DMat4(1.0), DVec3(n.translation[0], n.translation[1], n.translation[2]));
  if (n.rotation.size() == 4) {
    glm::dquat q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
    double len = glm::length(q);
    if (len > 0.0 && std::isfinite(len)) r = glm::mat4_cast(q / len);
  }
  if (n.scale.size() == 3) s = glm::scale(DMat4(1.0), DVec3(n.scale[0], n.scale[1], n.scale[2]));
  return t * r * s;
}

Rgb rgbOf(const std::vector<double>& v, Rgb fallback) {
  if (v.size() < 3) return fallback;
  Rgb c(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
  return isFinite(c) ? glm::max(c, Rgb(0.0f)) : fallback;
}

}  // namespace


namespace {

// Encoded images as tinygltf hands them over (from a file, a data URI or a buffer view): kept as
// they are and decoded by OpenImageIO only for textures a material samples, so a model with an
// unreadable image still loads its geometry. For an image in a buffer view, tinygltf 2.7 passes
// &buffer.data[byteOffset] and byteLength unchecked (a wild pointer for a hostile offset): the
// view is checked here, in 64-bit arithmetic, and the bytes taken from the buffer by that check.
struct ImageSink {
  std::map<int, std::vector<unsigned char>> images;
  const tinygltf::Model* model = nullptr;

  static bool receive(tinygltf::Image* image, const int index, std::string*, std::string*, int, int, const unsigned char* bytes, int size,
                      void* user) {
    auto& sink = *static_cast<ImageSink*>(user);
    if (image && image->bufferView >= 0) {
      const auto& m = *sink.model;
      if (size_t(image->bufferView) >= m.bufferViews.size()) return true;
      const auto& bv = m.bufferViews[size_t(image->bufferView)];
      if (bv.buffer < 0 || size_t(bv.buffer) >= m.buffers.size()) return true;
      const auto& data = m.buffers[size_t(bv.buffer)].data;
      const std::optional<uint64_t> end = checkedAdd(bv.byteOffset, bv.byteLength);
      if (!end || *end > data.size() || bv.byteLength == 0) return true;  // left out: a warning names the image later
      sink.images[index].assign(data.begin() + ptrdiff_t(bv.byteOffset), data.begin() + ptrdiff_t(*end));
      return true;
    }
    if (bytes && size > 0) sink.images[index].assign(bytes, bytes + size);
    return true;
  }
};

// The file → tinygltf::Model, every file it names read through `access`.
// Returns what was charged for the parsed model (released once the model is freed).
uint64_t parseModel(const std::string& path, const LoadContext& context, const SourceLocation& where, tinygltf::Model& model, ImageSink& images,
                    Scene& scene, GltfFileAccess& access) {
  const GltfSource source = readGltfSource(path, context, where);
  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks(access.callbacks());
  images.model = &model;
  loader.SetImageLoader(ImageSink::receive, &images);
  std::string err, warn;
  const bool ok = source.binary
                      ? loader.LoadBinaryFromMemory(&model, &err, &warn, source.bytes.data(), unsigned(source.bytes.size()), source.baseDir)
                      : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(source.bytes.data()),
                                                   unsigned(source.bytes.size()), source.baseDir);
  if (!ok) {
    if (!access.refusals.empty()) checkGltfReferences(model, access, path, context.sandbox != nullptr);  // says which file was refused
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    throw InputError(where, "cannot load glTF " + path + ": " + (err.empty() ? "unknown error" : err));
  }
  checkGltfReferences(model, access, path, context.sandbox != nullptr);
  while (!warn.empty() && (warn.back() == '\n' || warn.back() == ' ')) warn.pop_back();
  if (!warn.empty()) scene.warnings.add(path + ": " + warn);
  return source.modelBytes;
}

// One glTF material → a Glint material (named "<prefix>/<glTF name or index>"). Untextured
// metallic-roughness is folded into constant Blinn-Phong terms (materialFromPbr); with a
// baseColor, metallicRoughness or occlusion texture, or vertex colours on a primitive that uses
// it, the terms are evaluated per shaded point (Material::pbr, scene/pbr_mapping.h).
Material importMaterial(const tinygltf::Material& gm, size_t i, const std::string& prefix, bool vertexColors, GltfTextures& textures) {
  const auto& pbr = gm.pbrMetallicRoughness;
  Rgb emissive = rgbOf(gm.emissiveFactor, Rgb(0.0f));
  if (auto it = gm.extensions.find("KHR_materials_emissive_strength"); it != gm.extensions.end() && it->second.Has("emissiveStrength")) {
    const double strength = it->second.Get("emissiveStrength").GetNumberAsDouble();
    emissive *= std::isfinite(strength) && strength >= 0.0 ? static_cast<float>(strength) : 1.0f;
  }
  const std::string name = prefix + "/" + (gm.name.empty() ? std::to_string(i) : gm.name);
  const Rgb base = rgbOf(pbr.baseColorFactor, Rgb(1.0f));
  auto finiteOr = [](double v, double fallback) { return std::isfinite(v) ? static_cast<float>(v) : static_cast<float>(fallback); };
  const float metallic = finiteOr(pbr.metallicFactor, 1.0), roughness = finiteOr(pbr.roughnessFactor, 1.0);
  Material m = materialFromPbr(name, base, metallic, roughness, emissive, gm.doubleSided);
  PbrTerms& p = m.pbr;
  p.baseColorFactor = base;
  p.metallicFactor = std::clamp(metallic, 0.0f, 1.0f);
  p.roughnessFactor = std::clamp(roughness, 0.0f, 1.0f);
  if (pbr.baseColorTexture.index >= 0)
    p.baseColor = textures.bind(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord, pbr.baseColorTexture.extensions, true, name);
  if (pbr.metallicRoughnessTexture.index >= 0)
    p.metallicRoughness = textures.bind(pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord,
                                        pbr.metallicRoughnessTexture.extensions, false, name);
  if (gm.occlusionTexture.index >= 0) {
    p.occlusion = textures.bind(gm.occlusionTexture.index, gm.occlusionTexture.texCoord, gm.occlusionTexture.extensions, false, name);
    p.occlusionStrength = std::clamp(finiteOr(gm.occlusionTexture.strength, 1.0), 0.0f, 1.0f);
  }
  p.enabled = p.baseColor.bound() || p.metallicRoughness.bound() || p.occlusion.bound() || vertexColors;
  if (gm.normalTexture.index >= 0) {
    m.normalMap = textures.bind(gm.normalTexture.index, gm.normalTexture.texCoord, gm.normalTexture.extensions, false, name);
    m.normalScale = finiteOr(gm.normalTexture.scale, 1.0);
  }
  if (gm.emissiveTexture.index >= 0)
    m.maps[kMapEmission] = textures.bind(gm.emissiveTexture.index, gm.emissiveTexture.texCoord, gm.emissiveTexture.extensions, true, name);
  // Alpha: baseColorFactor.a × baseColorTexture.a × COLOR_0.a, tested against alphaCutoff. BLEND
  // is drawn as MASK at 0.5 (warnUnsupported says so): no pass blends.
  if (gm.alphaMode == "MASK" || gm.alphaMode == "BLEND") {
    m.alphaMode = AlphaMode::Mask;
    m.alpha = pbr.baseColorFactor.size() >= 4 ? std::clamp(finiteOr(pbr.baseColorFactor[3], 1.0), 0.0f, 1.0f) : 1.0f;
    m.alphaCutoff = gm.alphaMode == "MASK" ? std::clamp(finiteOr(gm.alphaCutoff, 0.5), 0.0f, 1.0f) : 0.5f;
    m.alphaMap = p.baseColor;
  }
  return m;
}

// The materials that some primitive with COLOR_0 uses (their base colour then varies per vertex).
std::vector<char> materialsWithVertexColors(const tinygltf::Model& model) {
  std::vector<char> used(model.materials.size(), 0);
  for (const auto& mesh : model.meshes)
    for (const auto& prim : mesh.primitives)
      if (prim.attributes.count("COLOR_0") && prim.material >= 0 && size_t(prim.material) < used.size()) used[size_t(prim.material)] = 1;
  return used;
}

void importMaterials(const tinygltf::Model& model, const std::string& prefix, Scene& scene, GltfTextures& textures) {
  const std::vector<char> vertexColors = materialsWithVertexColors(model);
  for (size_t i = 0; i < model.materials.size(); ++i)
    scene.materials.push_back(importMaterial(model.materials[i], i, prefix, vertexColors[i] != 0, textures));
}

// An attribute copied into `out` when it has one element per vertex (otherwise it is left out).
template <class V, int N>
void readAttribute(const GltfAccessors& rd, const tinygltf::Primitive& prim, const char* name, size_t vertices, FrameVector<V>& out) {
  auto a = prim.attributes.find(name);
  if (a == prim.attributes.end() || rd.count(a->second) != vertices) return;
  std::vector<float> f = rd.floats(a->second, N, name);
  out.resize(vertices);
  for (size_t v = 0; v < vertices; ++v)
    for (int c = 0; c < N; ++c) out[v][c] = f[v * N + size_t(c)];
}

// Triangle strips and fans → triangle lists (glTF 2.0 §3.7.2.1: strip triangle k is
// (k, k+1, k+2) with every other one's first two swapped to keep the winding; fan triangle k is
// (0, k+1, k+2)).
FrameVector<uint32_t> triangleList(FrameVector<uint32_t>&& idx, int mode, const LoadContext& context, const SourceLocation& where) {
  if (mode == TINYGLTF_MODE_TRIANGLES) return std::move(idx);
  FrameVector<uint32_t> out;
  if (idx.size() < 3) return out;
  context.charge(saturatingMul(idx.size() - 2, 3 * sizeof(uint32_t)), "triangles of a strip or fan", where);
  out.reserve((idx.size() - 2) * 3);
  for (size_t k = 2; k < idx.size(); ++k) {
    if (mode == TINYGLTF_MODE_TRIANGLE_FAN) out.insert(out.end(), {idx[0], idx[k - 1], idx[k]});
    else if (k % 2 == 0) out.insert(out.end(), {idx[k - 2], idx[k - 1], idx[k]});
    else out.insert(out.end(), {idx[k - 1], idx[k - 2], idx[k]});
  }
  return out;
}

// One primitive → one Glint mesh (or nothing, for points, lines and primitives without POSITION).
std::optional<Mesh> importPrimitive(const GltfAccessors& rd, const tinygltf::Primitive& prim, const std::string& name, const LoadContext& context,
                                    const SourceLocation& where, RepairReport& total) {
  const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
  if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) return std::nullopt;
  auto pos = prim.attributes.find("POSITION");
  if (pos == prim.attributes.end()) return std::nullopt;
  Mesh mesh;
  mesh.name = name;
  std::vector<float> p = rd.floats(pos->second, 3, "POSITION");
  const size_t vertices = p.size() / 3;
  mesh.positions.resize(vertices);
  for (size_t v = 0; v < vertices; ++v) mesh.positions[v] = Vec3(p[3 * v], p[3 * v + 1], p[3 * v + 2]);
  p = {};
  readAttribute<Vec3, 3>(rd, prim, "NORMAL", vertices, mesh.normals);
  readAttribute<Vec2, 2>(rd, prim, "TEXCOORD_0", vertices, mesh.uvs);
  readAttribute<Vec2, 2>(rd, prim, "TEXCOORD_1", vertices, mesh.lightmapUvs);
  readAttribute<Vec4, 4>(rd, prim, "TANGENT", vertices, mesh.tangents);
  // COLOR_0: VEC3 or VEC4, float or normalized unsigned byte/short, linear; multiplies the base colour.
  if (auto c = prim.attributes.find("COLOR_0"); c != prim.attributes.end() && rd.count(c->second) == vertices) {
    const int comps = rd.components(c->second);
    if (comps == 3 || comps == 4) {
      std::vector<float> f = rd.floats(c->second, comps, "COLOR_0");
      mesh.colors.resize(vertices);
      for (size_t v = 0; v < vertices; ++v)
        mesh.colors[v] = Vec4(f[v * size_t(comps)], f[v * size_t(comps) + 1], f[v * size_t(comps) + 2], comps == 4 ? f[v * 4 + 3] : 1.0f);
    }
  }
  FrameVector<uint32_t> idx;
  if (prim.indices >= 0) idx = rd.indices(prim.indices);
  else {
    context.charge(saturatingMul(vertices, sizeof(uint32_t)), name + ": implicit indices", where);
    idx.resize(vertices);
    std::iota(idx.begin(), idx.end(), 0u);
  }
  mesh.indices = triangleList(std::move(idx), mode, context, where);
  total.add(repairMesh(mesh));
  return mesh;
}

// Meshes: one Glint mesh per primitive, shared by every node that uses it. Returns, per glTF
// mesh, its (Scene::meshes index, Scene::materials index or −1) pairs.
std::vector<std::vector<std::pair<uint32_t, int>>> importMeshes(const tinygltf::Model& model, const GltfAccessors& rd, const std::string& path,
                                                                const std::string& prefix, uint32_t materialBase, Scene& scene,
                                                                const LoadContext& context, const SourceLocation& where) {
  std::vector<std::vector<std::pair<uint32_t, int>>> meshPrims(model.meshes.size());
  RepairReport total;
  size_t skipped = 0;
  for (size_t mi = 0; mi < model.meshes.size(); ++mi) {
    const auto& gmesh = model.meshes[mi];
    for (size_t pi = 0; pi < gmesh.primitives.size(); ++pi) {
      const auto& prim = gmesh.primitives[pi];
      const std::string name = fmt::format("{}/{}#{}", prefix, gmesh.name.empty() ? std::to_string(mi) : gmesh.name, pi);
      std::optional<Mesh> mesh = importPrimitive(rd, prim, name, context, where, total);
      if (!mesh) {
        // Points and lines are not surfaces: named, up to a few, so the user knows what is missing.
        static const char* modes[] = {"POINTS", "LINES", "LINE_LOOP", "LINE_STRIP"};
        const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
        if (++skipped <= 8)
          scene.warnings.add(fmt::format("{}: meshes[{}] (\"{}\").primitives[{}] skipped: {}", path, mi, gmesh.name, pi,
                                         mode >= 0 && mode <= 3 ? fmt::format("mode {}, which is not a surface", modes[mode]) : std::string("it has no POSITION")));
        continue;
      }
      const bool knownMaterial = prim.material >= 0 && prim.material < static_cast<int>(model.materials.size());
      if (prim.material >= static_cast<int>(model.materials.size()))
        scene.warnings.add(fmt::format("{}: primitive names material {} which does not exist; using the default", path, prim.material));
      scene.meshes.push_back(std::make_shared<const Mesh>(std::move(*mesh)));
      meshPrims[mi].push_back({static_cast<uint32_t>(scene.meshes.size() - 1), knownMaterial ? static_cast<int>(materialBase) + prim.material : -1});
    }
  }
  if (skipped > 8) scene.warnings.add(fmt::format("{}: {} more primitives skipped (points, lines or no POSITION)", path, skipped - 8));
  if (total.anything()) scene.warnings.add(path + ": repaired: " + total.describe());
  return meshPrims;
}

// The roots: the default scene's nodes, else the first scene's, else every node that is nobody's
// child. Cycles are errors (glTF requires a forest).
std::vector<int> rootNodes(const tinygltf::Model& model, const GltfAccessors& rd) {
  const int sceneIndex = model.defaultScene >= 0 ? model.defaultScene : (model.scenes.empty() ? -1 : 0);
  if (sceneIndex >= 0 && sceneIndex < static_cast<int>(model.scenes.size())) return model.scenes[size_t(sceneIndex)].nodes;
  std::vector<int> roots;
  std::vector<char> isChild(model.nodes.size(), 0);
  for (const auto& n : model.nodes)
    for (int c : n.children)
      if (c >= 0 && c < static_cast<int>(isChild.size())) isChild[size_t(c)] = 1;
  for (size_t i = 0; i < model.nodes.size(); ++i)
    if (!isChild[i]) roots.push_back(static_cast<int>(i));
  if (roots.empty() && !model.nodes.empty()) rd.fail("the node graph has no root (every node is a child: a cycle)");
  return roots;
}

constexpr int kMaxNodeDepth = 1000;
// A node listed as the child of several nodes is instanced once per path to it, so a DAG of 40
// levels in 1 KB describes 2⁴⁰ instances: they are counted (per node, memoised, saturating)
// before any is made, and refused above this many or above the memory budget.
constexpr uint64_t kMaxModelInstances = uint64_t(1) << 24;

struct NodeCounter {
  const tinygltf::Model& model;
  const std::vector<std::vector<std::pair<uint32_t, int>>>& meshPrims;
  const GltfAccessors& rd;
  std::vector<uint64_t> memo;
  std::vector<char> state;  // 0 unseen, 1 on the current path, 2 counted

  uint64_t count(int ni, int depth) {
    if (ni < 0 || ni >= static_cast<int>(model.nodes.size())) rd.fail(fmt::format("node {} does not exist", ni));
    if (state[size_t(ni)] == 1) rd.fail(fmt::format("node {} is its own ancestor (the node graph has a cycle)", ni));
    if (depth > kMaxNodeDepth) rd.fail(fmt::format("node hierarchy deeper than {} levels", kMaxNodeDepth));
    if (state[size_t(ni)] == 2) return memo[size_t(ni)];
    state[size_t(ni)] = 1;
    const auto& node = model.nodes[size_t(ni)];
    uint64_t n = node.extensions.count("KHR_lights_punctual") || node.camera >= 0 ? 1 : 0;
    if (node.mesh >= 0) {
      if (node.mesh >= static_cast<int>(model.meshes.size())) rd.fail(fmt::format("node {} names mesh {} which does not exist", ni, node.mesh));
      n += meshPrims[size_t(node.mesh)].size();
    }
    for (int c : node.children) n = saturatingAdd(n, count(c, depth + 1));
    state[size_t(ni)] = 2;
    return memo[size_t(ni)] = n;
  }
};

// A KHR_lights_punctual light placed by a node's world transform `m`.
std::optional<Light> nodeLight(const tinygltf::Model& model, const tinygltf::Node& node, const DMat4& m, const std::string& prefix) {
  auto ext = node.extensions.find("KHR_lights_punctual");
  if (ext == node.extensions.end() || !ext->second.Has("light")) return std::nullopt;
  const int li = ext->second.Get("light").GetNumberAsInt();
  if (li < 0 || li >= static_cast<int>(model.lights.size())) return std::nullopt;
  const auto& gl = model.lights[size_t(li)];
  Light l;
  l.name = prefix + "/" + (gl.name.empty() ? fmt::format("light{}", li) : gl.name);
  Rgb c = rgbOf(gl.color, Rgb(1.0f)) * static_cast<float>(std::isfinite(gl.intensity) ? std::max(gl.intensity, 0.0) : 1.0);
  l.diffuse = l.specular = c;
  l.position = DVec3(m * DVec4(0, 0, 0, 1));
  Vec3 dir = Vec3(m * DVec4(0, 0, -1, 0));  // glTF lights shine along the node's −Z
  float dl = glm::length(dir);
  l.direction = dl > 0.0f && std::isfinite(dl) ? dir / dl : Vec3(0, 0, -1);
  // glTF point and spot lights fall off with the inverse square law.
  l.attenuation = gl.type == "directional" ? Attenuation{1, 0, 0} : Attenuation{0, 0, 1};
  if (gl.type == "directional") l.type = LightType::Directional;
  else if (gl.type == "spot") {
    l.type = LightType::Spot;
    // The extension's cones: the cutoff is the outer cone, the smooth falloff starts at the inner
    // one (spotFactor in shading/blinn_phong.h), no exponent. Defaults 0 and π/4 as the spec says.
    const double outer = std::isfinite(gl.spot.outerConeAngle) ? std::clamp(gl.spot.outerConeAngle, 0.0, 1.5707963) : 0.785398;
    const double inner = std::isfinite(gl.spot.innerConeAngle) ? std::clamp(gl.spot.innerConeAngle, 0.0, outer) : 0.0;
    l.cutoffDegrees = static_cast<float>(glm::degrees(outer));
    l.innerCutoffDegrees = static_cast<float>(glm::degrees(inner));
  } else l.type = LightType::Point;
  if (l.type != LightType::Directional && std::isfinite(gl.range) && gl.range > 0.0) l.range = static_cast<float>(gl.range);
  return l;
}

ModelCamera nodeCamera(const tinygltf::Camera& c, const DMat4& m) {
  ModelCamera out;
  out.name = c.name;
  out.orthographic = c.type == "orthographic";
  auto finite = [](double v) { return std::isfinite(v) ? v : 0.0; };
  if (out.orthographic) {
    out.xmag = std::abs(finite(c.orthographic.xmag));
    out.ymag = std::abs(finite(c.orthographic.ymag));
    out.znear = finite(c.orthographic.znear);
    out.zfar = finite(c.orthographic.zfar);
  } else {
    out.yfovRadians = finite(c.perspective.yfov);
    out.aspectRatio = finite(c.perspective.aspectRatio);
    out.znear = finite(c.perspective.znear);
    out.zfar = finite(c.perspective.zfar);
  }
  out.modelFromCamera = m;
  return out;
}

struct NodeExpander {
  const tinygltf::Model& model;
  const std::vector<uint64_t>& placed;  // NodeCounter's count per node: subtrees that place nothing are not walked
  const std::vector<std::vector<std::pair<uint32_t, int>>>& meshPrims;
  const GltfAccessors& rd;
  const std::string& prefix;
  const Scene& scene;
  LoadedModel& out;

  void visit(int ni, const DMat4& parent) {
    const auto& node = model.nodes[size_t(ni)];
    const DMat4 m = parent * nodeTransform(node);
    if (!isFinite(Mat4(m))) rd.fail(fmt::format("node {} has a non-finite transform", ni));
    if (node.mesh >= 0)
      for (auto [meshIndex, material] : meshPrims[size_t(node.mesh)]) {
        out.parts.push_back({meshIndex, material, m, node.name.empty() ? fmt::format("node{}", ni) : node.name});
        out.bounds.extend(transformBounds(Mat4(m), scene.meshes[meshIndex]->bounds));
        out.triangles += scene.meshes[meshIndex]->triangleCount();
      }
    if (std::optional<Light> l = nodeLight(model, node, m, prefix)) out.lights.push_back(*l);
    if (node.camera >= 0 && node.camera < static_cast<int>(model.cameras.size())) out.cameras.push_back(nodeCamera(model.cameras[size_t(node.camera)], m));
    // A DAG of shared children that place nothing still has 2^depth paths (found by fuzzing: 2²⁵
    // walks of empty nodes); only subtrees that place something are walked.
    for (int c : node.children)
      if (placed[size_t(c)] > 0) visit(c, m);
  }
};

// Everything in the file that Glint does not draw, named once with its glTF path: nothing is
// dropped silently (extensions, alpha modes, animations, skins, morph targets). Cameras are read
// (LoadedModel::cameras: `glint scene-from` starts from one); a scene's camera is its own.
void warnUnsupported(const tinygltf::Model& model, const std::string& path, Scene& scene) {
  const auto& known = supportedGltfExtensions();
  auto isKnown = [&](const std::string& e) { return std::find(known.begin(), known.end(), e) != known.end(); };
  for (const std::string& e : model.extensionsUsed)
    if (!isKnown(e)) scene.warnings.add(fmt::format("{}: extensionsUsed: {} is not implemented by Glint and is ignored", path, e));
  for (size_t i = 0; i < model.materials.size(); ++i) {
    const auto& m = model.materials[i];
    for (const auto& [name, value] : m.extensions)
      if (!isKnown(name)) scene.warnings.add(fmt::format("{}: materials[{}].extensions.{} is ignored (not implemented)", path, i, name));
    if (m.alphaMode == "BLEND")
      scene.warnings.add(fmt::format("{}: materials[{}].alphaMode \"BLEND\" is drawn as MASK with alphaCutoff 0.5: Glint does not blend", path, i));
  }
  for (size_t i = 0; i < model.meshes.size(); ++i)
    for (size_t j = 0; j < model.meshes[i].primitives.size(); ++j)
      if (!model.meshes[i].primitives[j].targets.empty())
        scene.warnings.add(fmt::format("{}: meshes[{}].primitives[{}].targets: morph targets are ignored (the base shape is drawn)", path, i, j));
  if (!model.animations.empty())
    scene.warnings.add(fmt::format("{}: animations: {} animation(s) ignored (the rest pose is drawn)", path, model.animations.size()));
  if (!model.skins.empty()) scene.warnings.add(fmt::format("{}: skins: {} skin(s) ignored (meshes are drawn unskinned)", path, model.skins.size()));
}

}  // namespace

LoadedModel loadGltf(const std::string& path, const std::string& prefix, Scene& scene, const SourceLocation& where, const LoadContext& context) {
  tinygltf::Model model;
  ImageSink images;
  GltfFileAccess access{context, where, {}, 0};
  const uint64_t modelBytes = parseModel(path, context, where, model, images, scene, access);
  // The buffers tinygltf holds count against the budget while meshes are built from them.
  context.charge(access.bytesRead, fmt::format("glTF {}: its buffers and images", path), where);
  warnUnsupported(model, path, scene);
  const GltfAccessors rd(model, path, where, context);
  GltfTextures textures{model, path, prefix, where, scene, images.images, context, {}};
  const uint32_t materialBase = static_cast<uint32_t>(scene.materials.size());
  textures.predecode();
  importMaterials(model, prefix, scene, textures);
  const auto meshPrims = importMeshes(model, rd, path, prefix, materialBase, scene, context, where);

  const std::vector<int> roots = rootNodes(model, rd);
  NodeCounter counter{model, meshPrims, rd, std::vector<uint64_t>(model.nodes.size(), 0), std::vector<char>(model.nodes.size(), 0)};
  uint64_t instances = 0;
  for (int r : roots) instances = saturatingAdd(instances, counter.count(r, 0));
  if (instances > kMaxModelInstances)
    rd.fail(fmt::format("its node graph places {} instances (nodes shared by several parents are instanced once per path); Glint "
                        "accepts at most {}", instances == UINT64_MAX ? std::string("more than 2^64") : std::to_string(instances), kMaxModelInstances));
  context.charge(saturatingMul(instances, sizeof(ModelPart) + sizeof(Instance) + 64), fmt::format("glTF {}: {} instances", path, instances), where);
  LoadedModel out;
  NodeExpander expand{model, counter.memo, meshPrims, rd, prefix, scene, out};
  for (int r : roots)
    if (counter.memo[size_t(r)] > 0) expand.visit(r, DMat4(1.0));
  if (context.budget) context.budget->release(access.bytesRead + modelBytes);  // the model and its buffers are freed on return
  return out;
}

}  // namespace glint
