#include "scene/gltf_files.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>

#include <nlohmann/json.hpp>

#include "core/checked_math.h"
#include "core/json_nesting.h"

namespace glint {
namespace fs = std::filesystem;

namespace {

uint32_t le32(const unsigned char* p) { return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24; }

// The GLB container (glTF 2.0 §4.4): a 12-byte header, a JSON chunk, an optional BIN chunk. Every
// length is checked against the file in 64-bit arithmetic; returns the JSON chunk.
std::string_view glbJsonChunk(const std::vector<unsigned char>& b, const std::string& path, const SourceLocation& where) {
  auto bad = [&](const std::string& why) { return InputError(where, fmt::format("{}: not a valid .glb file: {}", path, why)); };
  if (b.size() >= (uint64_t(1) << 32)) throw bad("larger than the 4 GiB a .glb header can describe");
  if (b.size() < 20) throw bad(fmt::format("{} bytes, shorter than a header and a chunk header (20)", b.size()));
  const uint64_t version = le32(&b[4]), length = le32(&b[8]), jsonLength = le32(&b[12]), jsonType = le32(&b[16]);
  if (version != 2) throw bad(fmt::format("container version {}, expected 2", version));
  if (length > b.size()) throw bad(fmt::format("its header declares {} bytes, the file has {}", length, b.size()));
  if (jsonType != 0x4E4F534Au) throw bad("the first chunk is not JSON");
  const uint64_t jsonEnd = 20 + jsonLength;
  if (jsonLength == 0 || jsonEnd > length) throw bad(fmt::format("the JSON chunk of {} bytes runs past the declared length {}", jsonLength, length));
  if (jsonEnd < length) {  // a BIN chunk: its 8-byte header and its data must both fit
    if (jsonEnd + 8 > length) throw bad("a chunk header is cut off at the end of the file");
    const uint64_t binLength = le32(&b[jsonEnd]), binType = le32(&b[jsonEnd + 4]);
    if (binType != 0x004E4942u) throw bad("the second chunk is not BIN");
    if (jsonEnd + 8 + binLength > length)
      throw bad(fmt::format("the BIN chunk of {} bytes runs past the declared length {}", binLength, length));
    if (binLength < 4 || binLength % 4 != 0) throw bad(fmt::format("the BIN chunk's length {} is not a positive multiple of 4", binLength));
  }
  return std::string_view(reinterpret_cast<const char*>(&b[20]), size_t(jsonLength));
}

// Counts, with nlohmann's SAX parser (no document is built), the elements of the glTF's top-level
// arrays and of the arrays inside their elements (a mesh's primitives, an animation's channels),
// and what tinygltf will allocate for them.
struct ElementCounter {
  struct Frame { bool array; std::string key; uint64_t count = 0; };
  std::vector<Frame> stack;
  std::string pendingKey, overLimit;
  uint64_t structBytes = 0;

  static uint64_t structSize(const std::string& top, const std::string& inner) {
    if (inner == "primitives") return sizeof(tinygltf::Primitive);
    if (inner == "channels") return sizeof(tinygltf::AnimationChannel);
    if (inner == "samplers" && top == "animations") return sizeof(tinygltf::AnimationSampler);
    if (!inner.empty()) return 16;  // numbers and small values in a vector
    static const std::map<std::string, uint64_t> sizes{
        {"accessors", sizeof(tinygltf::Accessor)}, {"animations", sizeof(tinygltf::Animation)}, {"buffers", sizeof(tinygltf::Buffer)},
        {"bufferViews", sizeof(tinygltf::BufferView)}, {"cameras", sizeof(tinygltf::Camera)}, {"images", sizeof(tinygltf::Image)},
        {"materials", sizeof(tinygltf::Material)}, {"meshes", sizeof(tinygltf::Mesh)}, {"nodes", sizeof(tinygltf::Node)},
        {"samplers", sizeof(tinygltf::Sampler)}, {"scenes", sizeof(tinygltf::Scene)}, {"skins", sizeof(tinygltf::Skin)},
        {"textures", sizeof(tinygltf::Texture)}};
    auto it = sizes.find(top);
    return it == sizes.end() ? 16 : it->second;
  }
  // A value starts: it is an element of the innermost array, if that is one.
  void element() {
    if (stack.empty() || !stack.back().array) return;
    Frame& a = stack.back();
    if (++a.count > kMaxGltfArrayElements && overLimit.empty()) overLimit = a.key;
    if (stack.size() == 2) structBytes += 2 * structSize(a.key, "");  // × 2: the old and the new buffer while a vector grows
    else if (stack.size() == 4) structBytes += 2 * structSize(stack[1].key, a.key);
  }
  bool open(bool array) {
    element();
    stack.push_back({array, stack.empty() || stack.back().array ? (stack.empty() ? std::string() : stack.back().key) : pendingKey});
    return overLimit.empty();
  }
  bool scalar() { element(); return overLimit.empty(); }
  bool null() { return scalar(); }
  bool boolean(bool) { return scalar(); }
  bool number_integer(nlohmann::json::number_integer_t) { return scalar(); }
  bool number_unsigned(nlohmann::json::number_unsigned_t) { return scalar(); }
  bool number_float(nlohmann::json::number_float_t, const std::string&) { return scalar(); }
  bool string(std::string&) { return scalar(); }
  bool binary(nlohmann::json::binary_t&) { return scalar(); }
  bool start_object(std::size_t) { return open(false); }
  bool start_array(std::size_t) { return open(true); }
  bool end_object() { stack.pop_back(); return true; }
  bool end_array() { stack.pop_back(); return true; }
  bool key(std::string& k) { pendingKey = k; return true; }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) { return false; }  // tinygltf reports it
};

GltfFileAccess& accessOf(void* user) { return *static_cast<GltfFileAccess*>(user); }

// tinygltf looks for a URI beneath the base folder (absolute: we pass it so) and then beneath the
// working directory ("./uri"): the second lookup would make a model's files depend on where
// Glint runs, so relative names do not exist here.
bool fileExists(const std::string& path, void* user) {
  if (path.empty() || path[0] != '/') return false;
  OpenFailure failure;
  std::string message;
  const InputFile f = InputFile::tryOpen(path, accessOf(user).context.sandbox, failure, message);
  return failure != OpenFailure::NotFound;  // anything else is reported by readWholeFile
}

std::string expandFilePath(const std::string& path, void*) { return path; }  // no ~ or $VAR expansion

bool readWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  GltfFileAccess& a = accessOf(user);
  auto refuse = [&](const std::string& why, bool fatal) {
    if (fatal) a.refusals.push_back(why);
    if (err) *err += why;
    return false;
  };
  OpenFailure failure;
  std::string message;
  const InputFile f = InputFile::tryOpen(path, a.context.sandbox, failure, message);
  if (failure != OpenFailure::None) return refuse(message, failure != OpenFailure::NotFound);
  try {
    a.context.checkTransient(saturatingAdd(a.bytesRead, f.size()), fmt::format("the files the glTF names (now {})", path), a.where);
    *out = f.readAll(a.context.readLimit(), a.where);
  } catch (const InputError& e) {
    return refuse(e.what(), true);
  }
  a.context.record(f.identity());
  a.bytesRead += out->size();
  return true;
}

bool refuseWrite(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "glint never writes glTF files\n";
  return false;
}

bool isDataUri(const std::string& uri) { return uri.rfind("data:", 0) == 0; }

// Under --sandbox a URI must be a plain relative path that stays beneath the model's folder
// (tinygltf would join "/etc/passwd" to the model's folder and merely miss it; Glint says why).
std::string sandboxViolation(const std::string& uri) {
  if (uri.empty() || isDataUri(uri)) return {};
  if (uri[0] == '/' || uri[0] == '\\') return "is an absolute path";
  const auto colon = uri.find(':'), slash = uri.find('/');
  if (colon != std::string::npos && (slash == std::string::npos || colon < slash)) return "names a scheme or a drive";
  int depth = 0;
  for (const auto& part : fs::path(uri)) {
    if (part == "..") --depth;
    else if (part != "." && !part.empty()) ++depth;
    if (depth < 0) return "climbs out of the model's folder with \"..\"";
  }
  return {};
}

}  // namespace

const std::vector<std::string>& supportedGltfExtensions() {
  static const std::vector<std::string> names{"KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_mesh_quantization",
                                              "KHR_texture_transform"};
  return names;
}

GltfSource readGltfSource(const std::string& path, const LoadContext& context, const SourceLocation& where) {
  const InputFile file = context.open(path, where);
  context.checkTransient(file.size(), fmt::format("glTF file {}", path), where);
  GltfSource s;
  s.bytes = file.readAll(context.readLimit(), where);
  s.binary = s.bytes.size() >= 4 && std::memcmp(s.bytes.data(), "glTF", 4) == 0;
  std::error_code ec;
  s.baseDir = fs::absolute(fs::path(path).parent_path(), ec).lexically_normal().string();
  const std::string_view json = s.binary ? glbJsonChunk(s.bytes, path, where)
                                         : std::string_view(reinterpret_cast<const char*>(s.bytes.data()), s.bytes.size());
  if (const size_t at = findExcessiveNesting(json); at != std::string_view::npos) {
    const auto [line, column] = lineColumnOf(json, at);
    throw InputError(where, fmt::format("{}:{}:{}{}: the JSON is nested more than {} levels deep; Glint refuses it (tinygltf reads JSON recursively)",
                                        path, line, column, s.binary ? " (in its JSON chunk)" : "", kMaxJsonDepth));
  }
  ElementCounter counter;
  (void)nlohmann::json::sax_parse(json.begin(), json.end(), &counter);
  if (!counter.overLimit.empty())
    throw InputError(where, fmt::format("{}: its \"{}\" array has more than {} elements; Glint reads at most that many (tinygltf parses such "
                                        "arrays in time that grows faster than their size)", path, counter.overLimit, kMaxGltfArrayElements));
  // tinygltf's own JSON document: at most 32 bytes per byte of text (the scene reader's bound).
  s.modelBytes = saturatingAdd(saturatingMul(json.size(), 32), counter.structBytes);
  context.charge(s.modelBytes, fmt::format("glTF {}: the parsed model ({} bytes of JSON)", path, json.size()), where);
  return s;
}

tinygltf::FsCallbacks GltfFileAccess::callbacks() { return {fileExists, expandFilePath, readWholeFile, refuseWrite, this}; }

void checkGltfReferences(const tinygltf::Model& model, const GltfFileAccess& access, const std::string& path, bool sandboxed) {
  if (!access.refusals.empty()) {
    std::string why = access.refusals.front();
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    throw InputError(access.where, fmt::format("cannot load glTF {}: {}", path, why));
  }
  if (sandboxed) {
    auto check = [&](const std::string& uri, const std::string& what) {
      if (const std::string v = sandboxViolation(uri); !v.empty())
        throw InputError(access.where, fmt::format("cannot load glTF {}: --sandbox: {} \"{}\" {}, which is outside the scene's folder", path, what, uri, v));
    };
    for (size_t i = 0; i < model.buffers.size(); ++i) check(model.buffers[i].uri, fmt::format("buffers[{}].uri", i));
    for (size_t i = 0; i < model.images.size(); ++i) check(model.images[i].uri, fmt::format("images[{}].uri", i));
  }
  const auto& known = supportedGltfExtensions();
  for (size_t i = 0; i < model.extensionsRequired.size(); ++i) {
    const std::string& e = model.extensionsRequired[i];
    if (std::find(known.begin(), known.end(), e) != known.end()) continue;
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    throw InputError(access.where, fmt::format("cannot load glTF {}: extensionsRequired[{}] is \"{}\", which Glint does not implement "
                                               "(a model that requires it cannot be drawn correctly without it; Glint implements: {})",
                                               path, i, e, list));
  }
}

}  // namespace glint
