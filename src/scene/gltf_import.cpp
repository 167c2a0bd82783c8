#include "scene/gltf_import.h"

#include <fmt/format.h>
#include <tiny_gltf.h>

#include <filesystem>
#include <functional>
#include <cstdint>
#include <map>
#include <numeric>
#include <glm/gtc/quaternion.hpp>

#include "scene/mesh_repair.h"
#include "scene/sandbox.h"
#include "texture/texture_loader.h"

namespace glint {

Material materialFromPbr(const std::string& name, Rgb baseColor, float metallic, float roughness, Rgb emissive, bool doubleSided) {
  Material m;
  m.name = name;
  metallic = std::clamp(metallic, 0.0f, 1.0f);
  roughness = std::clamp(roughness, 0.0f, 1.0f);
  // Metals have no diffuse term and tinted specular; dielectrics reflect ~4 % at normal incidence.
  m.diffuse = baseColor * (1.0f - metallic);
  m.specular = glm::mix(Rgb(0.04f), baseColor, metallic);
  m.ambient = m.diffuse;
  // Blinn-Phong exponent matching a Beckmann lobe of width α = roughness² (Walter et al. 2007):
  // s = 2/α² − 2. Singular at roughness 0 (a perfect mirror); capped at 10⁴.
  float alpha = roughness * roughness;
  m.shininess = alpha > 0.0f ? std::clamp(2.0f / (alpha * alpha) - 2.0f, 1.0f, 1.0e4f) : 1.0e4f;
  m.emission = emissive;
  m.twoSided = doubleSided;
  return m;
}

namespace {

struct Reader {
  const tinygltf::Model& model;
  const std::string& path;
  const SourceLocation& where;

  [[noreturn]] void fail(const std::string& msg) const { throw InputError(where, path + ": " + msg); }

  // Reads accessor `index` as `comps` floats per element (normalized integers scaled to [0,1]
  // or [−1,1] as the glTF spec says). Every byte read is bounds-checked.
  std::vector<float> floats(int index, int comps, const char* what) const {
    if (index < 0 || index >= static_cast<int>(model.accessors.size())) fail(fmt::format("{} accessor {} does not exist", what, index));
    const auto& acc = model.accessors[index];
    int nc = tinygltf::GetNumComponentsInType(acc.type);
    if (nc != comps) fail(fmt::format("{} accessor {} has {} components, expected {}", what, index, nc, comps));
    if (acc.sparse.isSparse) fail(fmt::format("{} accessor {} is sparse, which Glint does not read", what, index));
    std::vector<float> out(acc.count * comps, 0.0f);
    if (acc.bufferView < 0) return out;  // all zeros per the spec
    auto [base, stride, size] = view(acc, comps, what, index);
    for (size_t i = 0; i < acc.count; ++i) {
      const unsigned char* e = base + i * stride;
      for (int c = 0; c < comps; ++c) out[i * comps + c] = component(e, c, acc.componentType, acc.normalized, what, index);
    }
    (void)size;
    return out;
  }

  std::vector<uint32_t> indices(int index) const {
    if (index < 0 || index >= static_cast<int>(model.accessors.size())) fail(fmt::format("index accessor {} does not exist", index));
    const auto& acc = model.accessors[index];
    if (acc.type != TINYGLTF_TYPE_SCALAR) fail(fmt::format("index accessor {} is not SCALAR", index));
    if (acc.sparse.isSparse) fail(fmt::format("index accessor {} is sparse, which Glint does not read", index));
    std::vector<uint32_t> out(acc.count, 0);
    if (acc.bufferView < 0) return out;
    auto [base, stride, size] = view(acc, 1, "index", index);
    (void)size;
    for (size_t i = 0; i < acc.count; ++i) {
      const unsigned char* e = base + i * stride;
      switch (acc.componentType) {
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out[i] = *e; break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t v; std::memcpy(&v, e, 2); out[i] = v; break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t v; std::memcpy(&v, e, 4); out[i] = v; break; }
        default: fail(fmt::format("index accessor {} has component type {}, expected an unsigned integer", index, acc.componentType));
      }
    }
    return out;
  }

  std::tuple<const unsigned char*, size_t, size_t> view(const tinygltf::Accessor& acc, int comps, const char* what, int index) const {
    if (acc.bufferView >= static_cast<int>(model.bufferViews.size())) fail(fmt::format("{} accessor {} names bufferView {} which does not exist", what, index, acc.bufferView));
    const auto& bv = model.bufferViews[acc.bufferView];
    if (bv.buffer < 0 || bv.buffer >= static_cast<int>(model.buffers.size())) fail(fmt::format("bufferView {} names buffer {} which does not exist", acc.bufferView, bv.buffer));
    const auto& buf = model.buffers[bv.buffer];
    int compSize = tinygltf::GetComponentSizeInBytes(acc.componentType);
    if (compSize <= 0) fail(fmt::format("{} accessor {} has an invalid component type {}", what, index, acc.componentType));
    size_t elem = static_cast<size_t>(compSize) * comps;
    size_t stride = bv.byteStride ? bv.byteStride : elem;
    if (stride < elem) fail(fmt::format("bufferView {} has byteStride {} smaller than an element ({} bytes)", acc.bufferView, bv.byteStride, elem));
    size_t viewEnd = bv.byteOffset + bv.byteLength;
    size_t need = acc.count == 0 ? 0 : bv.byteOffset + acc.byteOffset + (acc.count - 1) * stride + elem;
    if (viewEnd > buf.data.size() || need > viewEnd)
      fail(fmt::format("{} accessor {} reads past the end of its buffer (needs {} bytes, buffer has {}{})", what, index,
                       std::max(need, viewEnd), buf.data.size(), buf.data.empty() ? "; is the .bin file missing?" : ""));
    return {buf.data.data() + bv.byteOffset + acc.byteOffset, stride, bv.byteLength};
  }

  float component(const unsigned char* e, int c, int type, bool normalized, const char* what, int index) const {
    switch (type) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: { float v; std::memcpy(&v, e + 4 * c, 4); return v; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: { float v = e[c]; return normalized ? v / 255.0f : v; }
      case TINYGLTF_COMPONENT_TYPE_BYTE: { float v = static_cast<int8_t>(e[c]); return normalized ? std::max(v / 127.0f, -1.0f) : v; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t u; std::memcpy(&u, e + 2 * c, 2); return normalized ? u / 65535.0f : u; }
      case TINYGLTF_COMPONENT_TYPE_SHORT: { int16_t s; std::memcpy(&s, e + 2 * c, 2); return normalized ? std::max(s / 32767.0f, -1.0f) : s; }
      default: fail(fmt::format("{} accessor {} has component type {}, which is not allowed for vertex attributes", what, index, type));
    }
  }
};

// glTF textures → Scene::textures and bindings: sampler wrap and filter, KHR_texture_transform.
// An image that cannot be decoded leaves the term untextured, with a warning.
struct GltfTextures {
  const tinygltf::Model& model;
  const std::string& path;
  const std::string& prefix;
  const SourceLocation& where;
  Scene& scene;
  const std::map<int, std::vector<unsigned char>>& encoded;
  std::map<std::pair<int, bool>, int> loaded;  // (image, as colour) → Scene::textures, −1 failed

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

  int image(int index, bool asColor) {
    auto key = std::make_pair(index, asColor);
    if (auto it = loaded.find(key); it != loaded.end()) return it->second;
    int& slot = loaded[key] = -1;
    const std::string label = fmt::format("{} image {}", path, index);
    auto bytes = encoded.find(index);
    if (bytes == encoded.end()) {
      scene.warnings.add(label + ": no image data (missing file?); the term is not textured");
      return slot;
    }
    const auto& b = bytes->second;
    // The decoder is chosen by the bytes' signature; glTF allows PNG and JPEG.
    std::string ext = b.size() >= 4 && b[0] == 0x89 && b[1] == 'P' ? ".png" : b.size() >= 2 && b[0] == 0xFF && b[1] == 0xD8 ? ".jpg" : ".png";
    try {
      Texture t;
      t.name = fmt::format("{}/image{}", prefix, index);
      t.image = decodeTextureImage(b, ext, label, ColorSpaceRequest::Auto, asColor, where);
      scene.textures.push_back(std::move(t));
      slot = static_cast<int>(scene.textures.size() - 1);
    } catch (const InputError& e) {
      scene.warnings.add(std::string(e.what()) + "; the term is not textured");
    }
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
    if (texCoord != 0) scene.warnings.add(fmt::format("{}: material {} reads TEXCOORD_{}; Glint reads TEXCOORD_0 only", path, material, texCoord));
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
// tinygltf's own file access, refused outside the sandbox root; what was refused is remembered
// so the error can say why the file "does not exist".
struct SandboxState {
  std::string root;
  std::string refused;
};
bool sandboxedExists(const std::string& file, void* user) {
  auto* s = static_cast<SandboxState*>(user);
  if (!tinygltf::FileExists(file, nullptr)) return false;
  if (insideSandbox(s->root, file)) return true;
  s->refused = file;
  return false;
}
bool sandboxedRead(std::vector<unsigned char>* out, std::string* err, const std::string& file, void* user) {
  auto* s = static_cast<SandboxState*>(user);
  if (!insideSandbox(s->root, file)) {
    s->refused = file;
    if (err) *err += "--sandbox: " + file + " is outside the scene's folder\n";
    return false;
  }
  return tinygltf::ReadWholeFile(out, err, file, nullptr);
}
bool refuseWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "glint never writes glTF files\n";
  return false;
}
}  // namespace

LoadedModel loadGltf(const std::string& path, const std::string& prefix, Scene& scene, const SourceLocation& where, const std::string& sandboxRoot) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  SandboxState sandbox{sandboxRoot, {}};
  if (!sandboxRoot.empty()) loader.SetFsCallbacks({sandboxedExists, tinygltf::ExpandFilePath, sandboxedRead, refuseWrite, &sandbox});
  // tinygltf hands over each image's encoded bytes (from a file, a data URI or a buffer view);
  // they are kept as they are and decoded by OpenImageIO only for textures a material samples,
  // so a model with an unreadable image still loads its geometry.
  std::map<int, std::vector<unsigned char>> encodedImages;
  struct ImageSink {
    std::map<int, std::vector<unsigned char>>* images;
    const tinygltf::Model* model;
  } sink{&encodedImages, &model};
  loader.SetImageLoader(
      [](tinygltf::Image*, const int index, std::string*, std::string*, int, int, const unsigned char* bytes, int size, void* user) {
        const auto& sink = *static_cast<const ImageSink*>(user);
        if (!bytes || size <= 0) return true;
        // For an image in a buffer view, Debian's tinygltf 2.7 hands over buffer + byteOffset with
        // byteLength without checking them against the buffer (found by fuzzing: a heap overflow
        // when copying). Bytes that start inside one of the model's buffers must end inside it;
        // otherwise the image is left out (a warning names it later) and the geometry still loads.
        const auto at = reinterpret_cast<std::uintptr_t>(bytes);
        for (const tinygltf::Buffer& b : sink.model->buffers) {
          const auto begin = reinterpret_cast<std::uintptr_t>(b.data.data()), end = begin + b.data.size();
          if (at >= begin && at <= end) {
            if (std::uintptr_t(size) > end - at) return true;
            break;
          }
        }
        (*sink.images)[index].assign(bytes, bytes + size);
        return true;
      },
      &sink);
  std::string err, warn;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(where, "glTF file not found: " + path);
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  bool ok = ext == ".glb" ? loader.LoadBinaryFromFile(&model, &err, &warn, path) : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  if (!ok && !sandbox.refused.empty())
    throw InputError(where, "cannot load glTF " + path + ": --sandbox: it names " + sandbox.refused + ", which is outside the scene's folder");
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    throw InputError(where, "cannot load glTF " + path + ": " + (err.empty() ? "unknown error" : err));
  }
  if (!warn.empty()) scene.warnings.add(path + ": " + warn);

  Reader rd{model, path, where};
  LoadedModel out;
  GltfTextures textures{model, path, prefix, where, scene, encodedImages, {}};

  // Materials.
  uint32_t materialBase = static_cast<uint32_t>(scene.materials.size());
  for (size_t i = 0; i < model.materials.size(); ++i) {
    const auto& gm = model.materials[i];
    const auto& pbr = gm.pbrMetallicRoughness;
    std::vector<double> base = pbr.baseColorFactor;
    Rgb emissive = rgbOf(gm.emissiveFactor, Rgb(0.0f));
    if (auto it = gm.extensions.find("KHR_materials_emissive_strength"); it != gm.extensions.end() && it->second.Has("emissiveStrength"))
      emissive *= static_cast<float>(it->second.Get("emissiveStrength").GetNumberAsDouble());
    std::string name = prefix + "/" + (gm.name.empty() ? std::to_string(i) : gm.name);
    Material m = materialFromPbr(name, rgbOf(base, Rgb(1.0f)), static_cast<float>(pbr.metallicFactor),
                                 static_cast<float>(pbr.roughnessFactor), emissive, gm.doubleSided);
    // Base colour multiplies the diffuse and ambient terms (both are the base colour there);
    // the normal map and emission map onto their Glint counterparts.
    if (pbr.baseColorTexture.index >= 0) {
      m.maps[kMapDiffuse] = textures.bind(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord, pbr.baseColorTexture.extensions, true, name);
      m.maps[kMapAmbient] = m.maps[kMapDiffuse];
    }
    if (gm.normalTexture.index >= 0) {
      m.normalMap = textures.bind(gm.normalTexture.index, gm.normalTexture.texCoord, gm.normalTexture.extensions, false, name);
      m.normalScale = static_cast<float>(std::isfinite(gm.normalTexture.scale) ? gm.normalTexture.scale : 1.0);
    }
    if (gm.emissiveTexture.index >= 0)
      m.maps[kMapEmission] = textures.bind(gm.emissiveTexture.index, gm.emissiveTexture.texCoord, gm.emissiveTexture.extensions, true, name);
    scene.materials.push_back(std::move(m));
  }

  // Meshes: one Glint mesh per primitive, shared by every node that uses it.
  std::vector<std::vector<std::pair<uint32_t, int>>> meshPrims(model.meshes.size());
  RepairReport total;
  size_t skippedPrims = 0;
  for (size_t mi = 0; mi < model.meshes.size(); ++mi) {
    const auto& gmesh = model.meshes[mi];
    for (size_t pi = 0; pi < gmesh.primitives.size(); ++pi) {
      const auto& prim = gmesh.primitives[pi];
      int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
      if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) { ++skippedPrims; continue; }
      auto pos = prim.attributes.find("POSITION");
      if (pos == prim.attributes.end()) { ++skippedPrims; continue; }
      Mesh mesh;
      mesh.name = fmt::format("{}/{}#{}", prefix, gmesh.name.empty() ? std::to_string(mi) : gmesh.name, pi);
      std::vector<float> p = rd.floats(pos->second, 3, "POSITION");
      mesh.positions.resize(p.size() / 3);
      for (size_t v = 0; v < mesh.positions.size(); ++v) mesh.positions[v] = Vec3(p[3 * v], p[3 * v + 1], p[3 * v + 2]);
      if (auto nrm = prim.attributes.find("NORMAL"); nrm != prim.attributes.end()) {
        std::vector<float> n = rd.floats(nrm->second, 3, "NORMAL");
        if (n.size() == p.size()) {
          mesh.normals.resize(mesh.positions.size());
          for (size_t v = 0; v < mesh.normals.size(); ++v) mesh.normals[v] = Vec3(n[3 * v], n[3 * v + 1], n[3 * v + 2]);
        }
      }
      if (auto uv = prim.attributes.find("TEXCOORD_0"); uv != prim.attributes.end()) {
        std::vector<float> t = rd.floats(uv->second, 2, "TEXCOORD_0");
        if (t.size() / 2 == mesh.positions.size()) {
          mesh.uvs.resize(mesh.positions.size());
          for (size_t v = 0; v < mesh.uvs.size(); ++v) mesh.uvs[v] = Vec2(t[2 * v], t[2 * v + 1]);
        }
      }
      if (auto uv = prim.attributes.find("TEXCOORD_1"); uv != prim.attributes.end()) {
        std::vector<float> t = rd.floats(uv->second, 2, "TEXCOORD_1");
        if (t.size() / 2 == mesh.positions.size()) {
          mesh.lightmapUvs.resize(mesh.positions.size());
          for (size_t v = 0; v < mesh.lightmapUvs.size(); ++v) mesh.lightmapUvs[v] = Vec2(t[2 * v], t[2 * v + 1]);
        }
      }
      if (auto tan = prim.attributes.find("TANGENT"); tan != prim.attributes.end()) {
        std::vector<float> t = rd.floats(tan->second, 4, "TANGENT");
        if (t.size() / 4 == mesh.positions.size()) {
          mesh.tangents.resize(mesh.positions.size());
          for (size_t v = 0; v < mesh.tangents.size(); ++v) mesh.tangents[v] = Vec4(t[4 * v], t[4 * v + 1], t[4 * v + 2], t[4 * v + 3]);
        }
      }
      std::vector<uint32_t> idx;
      if (prim.indices >= 0) idx = rd.indices(prim.indices);
      else { idx.resize(mesh.positions.size()); std::iota(idx.begin(), idx.end(), 0u); }
      if (mode == TINYGLTF_MODE_TRIANGLES) mesh.indices = std::move(idx);
      else
        for (size_t k = 2; k < idx.size(); ++k) {
          if (mode == TINYGLTF_MODE_TRIANGLE_FAN) mesh.indices.insert(mesh.indices.end(), {idx[0], idx[k - 1], idx[k]});
          else if (k % 2 == 0) mesh.indices.insert(mesh.indices.end(), {idx[k - 2], idx[k - 1], idx[k]});
          else mesh.indices.insert(mesh.indices.end(), {idx[k - 1], idx[k - 2], idx[k]});
        }
      RepairReport r = repairMesh(mesh);
      total.badIndex += r.badIndex; total.repeatedIndex += r.repeatedIndex; total.nonFiniteVertex += r.nonFiniteVertex;
      total.zeroArea += r.zeroArea; total.normalsRepaired += r.normalsRepaired; total.uvsRepaired += r.uvsRepaired;
      int material = (prim.material >= 0 && prim.material < static_cast<int>(model.materials.size())) ? static_cast<int>(materialBase) + prim.material : -1;
      if (prim.material >= static_cast<int>(model.materials.size())) scene.warnings.add(fmt::format("{}: primitive names material {} which does not exist; using the default", path, prim.material));
      scene.meshes.push_back(std::make_shared<const Mesh>(std::move(mesh)));
      meshPrims[mi].push_back({static_cast<uint32_t>(scene.meshes.size() - 1), material});
    }
  }
  if (skippedPrims) scene.warnings.add(fmt::format("{}: {} primitives skipped (points, lines or no POSITION)", path, skippedPrims));
  if (total.anything()) scene.warnings.add(path + ": repaired: " + total.describe());

  // Node hierarchy. Roots: the default scene's nodes, else the first scene's, else every node
  // that is nobody's child. Cycles are errors (glTF requires a forest).
  std::vector<int> roots;
  int sceneIndex = model.defaultScene >= 0 ? model.defaultScene : (model.scenes.empty() ? -1 : 0);
  if (sceneIndex >= 0 && sceneIndex < static_cast<int>(model.scenes.size())) roots = model.scenes[sceneIndex].nodes;
  else {
    std::vector<char> isChild(model.nodes.size(), 0);
    for (const auto& n : model.nodes)
      for (int c : n.children)
        if (c >= 0 && c < static_cast<int>(isChild.size())) isChild[c] = 1;
    for (size_t i = 0; i < model.nodes.size(); ++i)
      if (!isChild[i]) roots.push_back(static_cast<int>(i));
    if (roots.empty() && !model.nodes.empty()) rd.fail("the node graph has no root (every node is a child: a cycle)");
  }
  std::vector<char> onPath(model.nodes.size(), 0), visited(model.nodes.size(), 0);
  std::function<void(int, const DMat4&, int)> visit = [&](int ni, const DMat4& parent, int depth) {
    if (ni < 0 || ni >= static_cast<int>(model.nodes.size())) rd.fail(fmt::format("node {} does not exist", ni));
    if (onPath[ni]) rd.fail(fmt::format("node {} is its own ancestor (the node graph has a cycle)", ni));
    if (depth > 1000) rd.fail("node hierarchy deeper than 1000 levels");
    const auto& node = model.nodes[ni];
    onPath[ni] = 1;
    visited[ni] = 1;
    DMat4 m = parent * nodeTransform(node);
    if (!isFinite(Mat4(m))) rd.fail(fmt::format("node {} has a non-finite transform", ni));
    if (node.mesh >= 0) {
      if (node.mesh >= static_cast<int>(model.meshes.size())) rd.fail(fmt::format("node {} names mesh {} which does not exist", ni, node.mesh));
      for (auto [meshIndex, material] : meshPrims[node.mesh]) {
        out.parts.push_back({meshIndex, material, m, node.name.empty() ? fmt::format("node{}", ni) : node.name});
        out.bounds.extend(transformBounds(Mat4(m), scene.meshes[meshIndex]->bounds));
        out.triangles += scene.meshes[meshIndex]->triangleCount();
      }
    }
    if (auto ext = node.extensions.find("KHR_lights_punctual"); ext != node.extensions.end() && ext->second.Has("light")) {
      int li = ext->second.Get("light").GetNumberAsInt();
      if (li >= 0 && li < static_cast<int>(model.lights.size())) {
        const auto& gl = model.lights[li];
        Light l;
        l.name = prefix + "/" + (gl.name.empty() ? fmt::format("light{}", li) : gl.name);
        Rgb c = rgbOf(gl.color, Rgb(1.0f)) * static_cast<float>(std::isfinite(gl.intensity) ? std::max(gl.intensity, 0.0) : 1.0);
        l.diffuse = l.specular = c;
        l.position = DVec3(m * DVec4(0, 0, 0, 1));
        Vec3 dir = Vec3(m * DVec4(0, 0, -1, 0));  // glTF lights shine along the node's −Z
        float dl = glm::length(dir);
        l.direction = dl > 0.0f ? dir / dl : Vec3(0, 0, -1);
        // glTF point and spot lights fall off with the inverse square law.
        l.attenuation = gl.type == "directional" ? Attenuation{1, 0, 0} : Attenuation{0, 0, 1};
        if (gl.type == "directional") l.type = LightType::Directional;
        else if (gl.type == "spot") {
          l.type = LightType::Spot;
          // glTF blends smoothly between the inner and outer cone; Glint's spot model has a hard
          // cutoff and an exponent, so the cutoff is the outer cone and the exponent 0.
          l.cutoffDegrees = static_cast<float>(glm::degrees(std::clamp(gl.spot.outerConeAngle, 0.0, 1.5707963)));
        } else l.type = LightType::Point;
        out.lights.push_back(l);
      }
    }
    for (int c : node.children) visit(c, m, depth + 1);
    onPath[ni] = 0;
  };
  for (int r : roots) visit(r, DMat4(1.0), 0);
  return out;
}

}  // namespace glint
