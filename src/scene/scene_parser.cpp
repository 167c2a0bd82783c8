#include "scene/scene_parser.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <map>

#include "core/file_extension.h"
#include "core/checked_math.h"
#include "scene/builtin_shapes.h"
#include "scene/gltf_cache.h"
#include "scene/gltf_import.h"
#include "scene/json_reader.h"
#include "scene/mesh_repair.h"
#include "scene/scene_from_model.h"
#include "scene/transform_parser.h"
#include "texture/environment_layout.h"
#include "texture/image_cache.h"
#include "texture/texture_loader.h"

namespace glint {
namespace fs = std::filesystem;

namespace {

// {"key.path": value, ...} → -D overrides (strings as they are, other values as JSON text).
std::vector<std::pair<std::string, std::string>> overridesOf(const JsonNode& n) {
  ObjectReader r(n);
  std::vector<std::pair<std::string, std::string>> out;
  for (auto it = n.value->begin(); it != n.value->end(); ++it) {
    JsonNode v = *r.get(it.key());
    if (std::string bad = pathSyntaxProblem(it.key()); !bad.empty()) v.failKey("\"" + it.key() + "\": " + bad);
    out.emplace_back(it.key(), v.value->is_string() ? v.value->get<std::string>() : v.value->dump());
  }
  return out;
}

// {"key.path": [values], ...} → the lists of a product, counted against kMaxSweepVariants.
std::vector<std::pair<std::string, std::vector<std::string>>> varyOf(const JsonNode& n, uint64_t& variants) {
  ObjectReader vr(n);
  std::vector<std::pair<std::string, std::vector<std::string>>> out;
  uint64_t product = 1;
  for (auto it = n.value->begin(); it != n.value->end(); ++it) {
    JsonNode values = *vr.get(it.key());
    if (std::string bad = pathSyntaxProblem(it.key()); !bad.empty()) values.failKey("\"" + it.key() + "\": " + bad);
    size_t count = values.size();
    if (count == 0) values.fail("a sweep needs at least one value");
    product = saturatingMul(product, count);
    if (saturatingAdd(variants, product) > kMaxSweepVariants)
      values.fail(fmt::format("the sweep is more than {} variants here (the product of the lists so far); Glint runs at most {} in one "
                              "compare: split it", kMaxSweepVariants, kMaxSweepVariants));
    std::vector<std::string> texts;
    for (size_t i = 0; i < count; ++i) texts.push_back(values[i].value->is_string() ? values[i].value->get<std::string>() : values[i].value->dump());
    out.emplace_back(it.key(), texts);
  }
  variants = saturatingAdd(variants, product);
  return out;
}

}  // namespace

std::vector<SweepGroup> parseSweepGroups(ObjectReader& r) {
  std::vector<SweepGroup> groups;
  uint64_t variants = 0;
  if (auto v = r.get("vary")) groups.push_back({"", {}, varyOf(*v, variants)});
  if (auto list = r.get("variants")) {
    for (size_t i = 0; i < list->size(); ++i) {
      JsonNode item = (*list)[i];
      ObjectReader o(item);
      SweepGroup g;
      g.name = o.require("name", "the variant's name (its label)").string();
      g.set = overridesOf(o.require("set", "the variant's overrides, {\"key.path\": value, ...}"));
      o.finish("a variant (name, set)");
      if (++variants > kMaxSweepVariants) item.fail(fmt::format("more than {} variants: Glint runs at most {} in one compare", kMaxSweepVariants, kMaxSweepVariants));
      groups.push_back(std::move(g));
    }
  }
  if (auto list = r.get("groups")) {
    for (size_t i = 0; i < list->size(); ++i) {
      JsonNode item = (*list)[i];
      ObjectReader o(item);
      SweepGroup g;
      g.name = o.require("name", "the group's name (its variants' labels begin with it)").string();
      if (auto set = o.get("set")) g.set = overridesOf(*set);
      if (auto vary = o.get("vary")) g.vary = varyOf(*vary, variants);
      else ++variants;
      o.finish("a group (name, set, vary)");
      groups.push_back(std::move(g));
    }
  }
  return groups;
}

std::vector<SweepGroup> loadSweepFile(const std::string& path) {
  JsonSource doc = JsonSource::load(path);
  JsonNode root{&doc, &doc.root(), ""};
  ObjectReader r(root);
  std::vector<SweepGroup> groups = parseSweepGroups(r);
  r.finish("a sweep file (vary, variants, groups)");
  if (groups.empty()) root.fail("the sweep file names no variant: give \"variants\": [{\"name\": …, \"set\": {…}}], \"groups\" or \"vary\"");
  return groups;
}

namespace {

// A shape once loaded: the meshes it adds (each with the model's own material or −1) and lights.
struct ShapeDef {
  LoadedModel model;
  bool loaded = false;
  JsonNode node;
};

class SceneParser {
 public:
  SceneParser(JsonSource& doc, std::string baseDir, const ParseOptions& options, MemoryBudget& budget)
      : doc_(doc), baseDir_(std::move(baseDir)), images_(options.images), models_(options.models), budget_(budget) {
    if (options.sandbox) sandbox_ = std::make_unique<Sandbox>(baseDir_);
    context_ = LoadContext{sandbox_.get(), &budget_, &scene_.inputFiles};
  }

  Scene parse() {
    scene_.sourceFile = doc_.origin();
    JsonNode root{&doc_, &doc_.root(), ""};
    ObjectReader top(root);
    if (auto schema = top.get("$schema")) (void)schema->string();
    if (auto description = top.get("description")) (void)description->string();
    auto version = top.get("glint");
    if (!version) {
      // A glTF model's JSON under another name (a .json, or no extension): say what to do with it.
      const Json& r = doc_.root();
      if (r.is_object() && r.contains("asset") && r["asset"].is_object() && r["asset"].contains("version"))
        root.fail("this is a glTF model, not a Glint scene (it has \"asset\" and no \"glint\"): give it a .gltf name to render it as it is, "
                  "or write a scene around it with glint scene-from MODEL.gltf -o SCENE.json");
      root.fail("missing required key \"glint\": the scene format version (write \"glint\": 1)");
    }
    int64_t v = version->integer(0, 1 << 30);
    if (v != kSceneFormatVersion)
      version->fail(fmt::format("unsupported scene format version {}; this Glint reads version {}", v, kSceneFormatVersion));

    if (auto n = top.get("film")) parseFilm(*n);
    if (auto n = top.get("camera")) parseCamera(*n);
    else scene_.camera.worldFromCamera = lookAtTransform(root, DVec3(0, 0, 5), DVec3(0, 0, 0), DVec3(0, 1, 0));
    if (auto n = top.get("textures")) collectTextures(*n);
    if (auto n = top.get("materials")) parseMaterials(*n);
    if (auto n = top.get("shapes")) collectShapes(*n);
    if (auto n = top.get("objects")) parseObjects(*n);
    if (auto n = top.get("lights")) parseLights(*n);
    if (auto n = top.get("fog")) parseFog(*n);
    if (auto n = top.get("environment")) parseEnvironment(*n);
    if (auto n = top.get("render")) parseRender(*n);
    if (auto n = top.get("compare")) parseCompare(*n);
    top.finish("the scene");
    for (auto& [name, def] : textureDefs_) {
      bool used = textureIndex_.count({name, true}) || textureIndex_.count({name, false});
      if (!used) scene_.warnings.add(def.source->locate(def.path, true).format() + " texture \"" + name + "\" is never used (not loaded)");
    }
    if (auto shapes = top.get("shapes"))
      for (auto& [name, def] : shapes_)
        if (!def.loaded) scene_.warnings.add(def.node.source->locate(def.node.path, true).format() + " shape \"" + name + "\" is never used (not loaded)");
    return std::move(scene_);
  }

 private:
  JsonSource& doc_;
  std::string baseDir_;
  ImageCache* images_;             // null: no sharing
  GltfCache* models_;              // null: no sharing
  MemoryBudget& budget_;
  std::unique_ptr<Sandbox> sandbox_;  // null: no sandbox
  Scene scene_;
  LoadContext context_;  // every file is opened, charged and recorded through this
  std::map<std::string, uint32_t> materialIndex_;
  std::map<std::string, ShapeDef> shapes_;
  std::map<std::string, JsonNode> textureDefs_;
  std::map<std::pair<std::string, bool>, int> textureIndex_;  // (name, sampled as colour) → Scene::textures
  int defaultMaterial_ = -1;

  std::string resolvePath(const JsonNode& n) {
    const std::string& p = n.string();
    if (p.empty()) n.fail("expected a file path, found an empty string");
    fs::path fp(p);
    // The clear message for what can be seen in the text; the open (core/input_file) enforces
    // the sandbox on what the path resolves to, symbolic links included.
    if (sandbox_) {
      bool dotdot = std::any_of(fp.begin(), fp.end(), [](const fs::path& part) { return part == ".."; });
      if (fp.is_absolute() || dotdot) n.fail("--sandbox: \"" + p + "\" leaves the scene's folder (absolute paths and \"..\" are refused)");
    }
    return (fp.is_absolute() ? fp : fs::path(baseDir_) / fp).lexically_normal().string();
  }

  void parseFilm(const JsonNode& n) {
    ObjectReader r(n);
    FilmSettings& f = scene_.film;
    f.width = static_cast<int>(r.integer("width", f.width, 1, kMaxFilmSide));
    f.height = static_cast<int>(r.integer("height", f.height, 1, kMaxFilmSide));
    f.pixelType = r.choice("pixel_type", {"half", "float"}, "half") == "float" ? PixelType::Float : PixelType::Half;
    f.background = r.rgb("background", f.background);
    f.alpha = r.boolean("alpha", f.alpha);
    const std::string compression = r.choice("compression", {"zip", "piz", "dwaa", "none"}, "zip");
    f.compression = compression == "piz" ? ExrCompression::Piz : compression == "dwaa" ? ExrCompression::Dwaa : compression == "none" ? ExrCompression::None : ExrCompression::Zip;
    if (auto level = r.get("zip_level"); level && f.compression != ExrCompression::Zip)
      level->fail("zip_level is zip's encoder effort, but compression is \"" + compression + "\": remove zip_level, or write \"compression\": \"zip\"");
    f.zipLevel = static_cast<int>(r.integer("zip_level", f.zipLevel, 1, 9));
    f.exposure = static_cast<float>(r.number("exposure", f.exposure, -30.0, 30.0));
    f.view = r.choice("view", {"standard", "filmic"}, "standard") == "filmic" ? DisplayView::Filmic : DisplayView::Standard;
    if (auto a = r.get("aovs")) {
      for (size_t i = 0; i < a->size(); ++i) {
        const std::string s = (*a)[i].choice({"depth", "normal", "position", "uv", "albedo", "instance_id", "material_id", "visibility"});
        bool& on = s == "depth" ? f.depthAov : s == "normal" ? f.normalAov : s == "position" ? f.positionAov : s == "uv" ? f.uvAov
                 : s == "albedo" ? f.albedoAov : s == "instance_id" ? f.instanceIdAov : s == "material_id" ? f.materialIdAov : f.visibilityAov;
        on = true;
      }
    }
    r.finish("film");
  }

  void parseCamera(const JsonNode& n) {
    ObjectReader r(n);
    Camera& c = scene_.camera;
    c.projection = r.choice("type", {"perspective", "orthographic"}, "perspective") == "orthographic" ? Projection::Orthographic : Projection::Perspective;
    if (c.projection == Projection::Perspective) c.fovYDegrees = static_cast<float>(r.number("fov", 45.0, 1e-3, 179.0));
    else c.orthoHeight = static_cast<float>(r.number("height", 2.0, 1e-30, 1e30));
    c.near = static_cast<float>(r.number("near", 0.1, c.projection == Projection::Perspective ? 1e-30 : -1e30, 1e30));
    c.far = static_cast<float>(r.number("far", 1000.0, -1e30, 1e30));
    auto la = r.get("look_at");
    auto tr = r.get("transform");
    if (la && tr) n.fail("a camera has either \"look_at\" or \"transform\", not both");
    if (la) {
      ObjectReader l(*la);
      DVec3 eye = l.dvec3("eye", DVec3(0, 0, 5)), target = l.dvec3("target", DVec3(0)), up = l.dvec3("up", DVec3(0, 1, 0));
      l.finish("look_at (eye, target, up)");
      c.worldFromCamera = lookAtTransform(*la, eye, target, up);
    } else if (tr) {
      c.worldFromCamera = parseTransform(*tr);
      if (std::abs(glm::determinant(DMat3(c.worldFromCamera))) < 1e-30) tr->fail("the camera transform is singular");
    } else {
      c.worldFromCamera = lookAtTransform(n, DVec3(0, 0, 5), DVec3(0), DVec3(0, 1, 0));
    }
    r.finish(c.projection == Projection::Perspective ? "a perspective camera" : "an orthographic camera");
    if (c.near >= c.far) {
      auto where = r.get("near") ? *r.get("near") : r.get("far") ? *r.get("far") : n;
      where.fail(fmt::format("camera.near ({:g}) must be smaller than camera.far ({:g})", c.near, c.far));
    }
  }

  // A technique key: "name", or {"technique": "name", its parameters}. `parameters` reads the
  // object form's other keys for the chosen technique and returns what to call the object in
  // messages about unknown keys.
  template <class Parameters>
  static std::string techniqueChoice(const JsonNode& n, const std::vector<std::string>& choices, Parameters&& parameters) {
    if (!n.isObject()) return n.choice(choices);
    ObjectReader o(n);
    std::string expected;
    for (const auto& c : choices) expected += (expected.empty() ? "" : ", ") + c;
    const std::string t = o.require("technique", "one of " + expected).choice(choices);
    o.finish(parameters(o, t));
    return t;
  }

  // "reflection": "none" | "raytraced" | "envmap", or {"technique": "envmap", "layout", "size", "probe"}.
  void parseReflection(ObjectReader& r, Material& m) {
    auto n = r.get("reflection");
    if (!n) return;
    const std::string t = techniqueChoice(*n, {"none", "raytraced", "envmap"}, [&](ObjectReader& o, const std::string& t) -> std::string {
      if (t != "envmap") return "a reflection (technique)";
      if (auto l = o.get("layout")) {
        m.envmap.convert = true;
        m.envmap.layout = layoutFromName(l->choice(layoutNames()));
      }
      if (auto sz = o.get("size")) {
        m.envmap.convert = true;
        m.envmap.size = static_cast<int>(sz->integer(1, 8192));
      }
      if (auto p = o.get("probe")) {
        m.envmap.probe = true;
        m.envmap.probePosition = p->dvec3();
      }
      if (m.envmap.layout == EnvLayout::Healpix && (m.envmap.size & (m.envmap.size - 1)) != 0)
        (o.get("size") ? *o.get("size") : o.node()).fail(fmt::format("a HEALPix map needs N_side (size) a power of two, found {}", m.envmap.size));
      return "an envmap reflection (technique, layout, size, probe)";
    });
    m.reflection = t == "raytraced" ? ReflectionTechnique::RayTraced : t == "envmap" ? ReflectionTechnique::EnvMap : ReflectionTechnique::None;
  }

  void parseEnvironment(const JsonNode& n) {
    ObjectReader r(n);
    EnvironmentMap& e = scene_.environment;
    JsonNode file = r.require("file", "path of an environment image, relative to the scene");
    const auto layoutNode = r.get("layout");
    const std::string stated = layoutNode ? layoutNode->choice(layoutNames()) : std::string();
    e.intensity = static_cast<float>(r.number("intensity", 1.0, 0.0, 1e30));
    const double rotation = r.number("rotation", 0.0, -1e6, 1e6);
    // Rotating the map by +r about +Y turns world directions by −r into map directions.
    e.mapFromWorld = Mat3(glm::rotate(DMat4(1.0), glm::radians(-rotation), DVec3(0, 1, 0)));
    std::string path = resolvePath(file);
    e.image = loadImage(path, ColorSpaceRequest::Auto, true, file.source->locate(file.path));
    // The layout: stated, else declared by the file, else from its shape (texture/environment_layout).
    const ResolvedLayout layout = resolveEnvironmentLayout(*e.image, stated, path, doc_.locate(layoutNode ? layoutNode->path : file.path));
    e.layout = layout.layout;
    if (layout.sideBySideCube) e.image = verticalCubeFrom(*e.image);
    r.finish("an environment (file, layout, intensity, rotation)");
  }

  std::shared_ptr<const TextureImage> loadImage(const std::string& path, ColorSpaceRequest space, bool asColor, const SourceLocation& where) {
    return images_ ? images_->load(path, space, asColor, where, context_) : loadTextureImage(path, space, asColor, where, context_);
  }

  void collectTextures(const JsonNode& n) {
    ObjectReader r(n);
    for (auto it = n.value->begin(); it != n.value->end(); ++it) textureDefs_.emplace(it.key(), *r.get(it.key()));
  }

  // A texture is loaded when a material first binds it; an 8-bit image with "color_space":
  // "auto" decodes as sRGB when bound to a colour term and as linear data otherwise, so the
  // same name may load twice (once per use).
  int textureByName(const JsonNode& ref, bool asColor) {
    const std::string& name = ref.string();
    auto def = textureDefs_.find(name);
    if (def == textureDefs_.end()) {
      std::vector<std::string> names;
      for (auto& [k, v] : textureDefs_) names.push_back(k);
      ref.fail("unknown texture \"" + name + "\"" + suggestChoices(name, names));
    }
    auto key = std::make_pair(name, asColor);
    if (auto it = textureIndex_.find(key); it != textureIndex_.end()) return it->second;
    Texture t = loadTexture(def->second, name, asColor);
    scene_.textures.push_back(std::move(t));
    return textureIndex_[key] = static_cast<int>(scene_.textures.size() - 1);
  }

  Texture loadTexture(const JsonNode& n, const std::string& name, bool asColor) {
    ObjectReader r(n);
    Texture t;
    t.name = name;
    std::string type = r.require("type", "one of image, checker, noise, table").choice({"image", "checker", "noise", "table"});
    if (type == "image") {
      JsonNode file = r.require("file", "path of an image file, relative to the scene");
      std::string space = r.choice("color_space", {"auto", "srgb", "linear"}, "auto");
      ColorSpaceRequest req = space == "srgb" ? ColorSpaceRequest::Srgb : space == "linear" ? ColorSpaceRequest::Linear : ColorSpaceRequest::Auto;
      std::string path = resolvePath(file);
      t.image = loadImage(path, req, asColor, file.source->locate(file.path));
    } else if (type == "checker") {
      auto pair = [&](const char* key, int fallback, int lo, int hi) {
        auto v = r.get(key);
        if (!v) return std::pair<int, int>(fallback, fallback);
        if (v->isNumber()) { int k = int(v->integer(lo, hi)); return std::pair<int, int>(k, k); }
        if (v->size() != 2) v->fail(fmt::format("{}: expected a number or [x, y]", key));
        return std::pair<int, int>(int((*v)[0].integer(lo, hi)), int((*v)[1].integer(lo, hi)));
      };
      auto [w, h] = pair("resolution", 256, 1, 16384);
      auto [sx, sy] = pair("squares", 8, 1, 16384);
      Rgb a(1.0f), b(0.0f);
      if (auto c = r.get("colors")) {
        if (c->size() != 2) c->fail("colors: expected two colours [a, b]");
        a = (*c)[0].rgb();
        b = (*c)[1].rgb();
      }
      if (sx > w || sy > h) n.fail(fmt::format("checker: {}×{} squares do not fit in {}×{} texels", sx, sy, w, h));
      context_.charge(textureBytesWithMips(w, h, 3, TexelFormat::Float), fmt::format("checker texture \"{}\" ({}×{} float RGB, with its mip levels)", name, w, h),
                      doc_.locate(n.path));
      t.image = makeCheckerboard(name, w, h, sx, sy, a, b);
    } else if (type == "table") {
      t.kind = TextureKind::Table;
      LookupTable& lut = t.table;
      JsonNode sizeNode = r.require("size", "[n], [nx, ny] or [nx, ny, nz]");
      lut.dims = static_cast<int>(sizeNode.size());
      if (lut.dims < 1 || lut.dims > 3) sizeNode.fail(fmt::format("size: expected 1 to 3 dimensions, found {}", lut.dims));
      size_t entries = 1;
      for (int a = 0; a < lut.dims; ++a) {
        lut.size[a] = static_cast<int>(sizeNode[size_t(a)].integer(1, 4096));
        entries *= size_t(lut.size[a]);
      }
      if (entries > (size_t(1) << 24)) sizeNode.fail(fmt::format("a table of {} entries is too large (at most 2^24)", entries));
      lut.channels = static_cast<int>(r.integer("channels", 1, 1, 3));
      if (lut.channels == 2) r.get("channels")->fail("channels: 1 (grey) or 3 (RGB)");
      JsonNode values = r.require("values", "the table's entries, x fastest, then y, then z");
      lut.values = values.floats();
      if (lut.values.size() != entries * size_t(lut.channels))
        values.fail(fmt::format("values: expected {} numbers ({} entries × {} channels), found {}", entries * size_t(lut.channels), entries, lut.channels, lut.values.size()));
    } else {
      t.kind = TextureKind::Noise;
      t.noise.dimensions = static_cast<int>(r.integer("dimensions", 3, 1, 3));
      t.noise.noise = PerlinNoise(static_cast<uint32_t>(r.integer("seed", 0, 0, 0xffffffffll)));
      if (auto o = r.get("octaves")) {
        t.noise.octaves.clear();
        size_t count = o->size();
        if (count == 0 || count > 32) o->fail(fmt::format("octaves: expected 1 to 32 octaves, found {}", count));
        for (size_t i = 0; i < count; ++i) {
          ObjectReader orr((*o)[i]);
          NoiseOctave oc;
          oc.frequency = static_cast<float>(orr.number("frequency", 1.0, 0.0, 1e30));
          oc.weight = static_cast<float>(orr.number("weight", 1.0, -1e30, 1e30));
          orr.finish("a noise octave (frequency, weight)");
          t.noise.octaves.push_back(oc);
        }
      }
      const float frequency = static_cast<float>(r.number("frequency", 1.0, 0.0, 1e30));
      for (NoiseOctave& oc : t.noise.octaves) oc.frequency *= frequency;
      t.gain = static_cast<float>(r.number("gain", 0.5, -1e30, 1e30));
      t.offset = static_cast<float>(r.number("offset", 0.5, -1e30, 1e30));
      if (auto bake = r.get("bake")) {
        // Baked: evaluated once over the UV square (2D noise at (u, v, 0)) into an image that the
        // filters then read like any other, instead of evaluating per shaded point.
        const int n = static_cast<int>(bake->integer(1, 8192));
        context_.charge(textureBytesWithMips(n, n, 1, TexelFormat::Float), fmt::format("baked noise texture \"{}\" ({}×{} floats, with its mip levels)", name, n, n),
                        doc_.locate(bake->path));
        std::vector<uint8_t> bytes(size_t(n) * size_t(n) * sizeof(float));
        float* px = reinterpret_cast<float*>(bytes.data());
        for (int y = 0; y < n; ++y)
          for (int x = 0; x < n; ++x) px[size_t(y) * size_t(n) + size_t(x)] = t.offset + t.gain * t.noise(Vec3((x + 0.5f) / n, (y + 0.5f) / n, 0.0f));
        t.kind = TextureKind::Image;
        t.image = std::make_shared<TextureImage>(name, n, n, 1, TexelFormat::Float, ColorSpace::Linear, std::move(bytes));
      }
    }
    r.finish("a " + type + " texture");
    return t;
  }

  // A term is a constant (a colour or a number) or {"texture": name, "factor": constant, ...}.
  void parseSampler(ObjectReader& r, TextureBinding& b) {
    static const std::vector<std::string> filters{"nearest", "bilinear", "nearest_mip", "trilinear", "anisotropic", "ewa"};
    std::string f = r.choice("filter", filters, "trilinear");
    b.sampler.filter = static_cast<FilterMode>(std::find(filters.begin(), filters.end(), f) - filters.begin());
    static const std::vector<std::string> wraps{"repeat", "clamp", "mirror"};
    auto wrap = [&](const std::string& w) { return static_cast<WrapMode>(std::find(wraps.begin(), wraps.end(), w) - wraps.begin()); };
    std::string both = r.choice("wrap", wraps, "repeat");
    b.sampler.wrapU = wrap(r.choice("wrap_u", wraps, both));
    b.sampler.wrapV = wrap(r.choice("wrap_v", wraps, both));
    b.sampler.maxAnisotropy = static_cast<int>(r.integer("max_anisotropy", 16, 1, 64));
    b.sampler.lodBias = static_cast<float>(r.number("lod_bias", 0.0, -64.0, 64.0));
    if (auto t = r.get("transform")) {
      ObjectReader tr(*t);
      if (auto o = tr.get("offset")) b.transform.offset = o->vec2();
      if (auto s = tr.get("scale")) b.transform.scale = s->isNumber() ? Vec2(static_cast<float>(s->number())) : s->vec2();
      b.transform.rotationRadians = static_cast<float>(glm::radians(tr.number("rotation", 0.0, -1e6, 1e6)));
      tr.finish("a texture transform (offset, scale, rotation)");
    }
    const std::string coords = r.choice("coordinates", {"uv", "uv1", "object", "normal", "reflection"}, "uv");
    b.coordinates = coords == "object" ? TexCoordSource::Object : coords == "normal" ? TexCoordSource::Normal
                  : coords == "reflection" ? TexCoordSource::Reflection : coords == "uv1" ? TexCoordSource::Uv1 : TexCoordSource::Uv;
  }

  TextureBinding parseBinding(ObjectReader& r, bool asColor) {
    TextureBinding b;
    b.texture = textureByName(r.require("texture", "the name of an entry in \"textures\""), asColor);
    parseSampler(r, b);
    return b;
  }

  Rgb colorTerm(ObjectReader& mr, const char* key, Rgb fallback, TextureBinding& b) {
    auto n = mr.get(key);
    if (!n) return fallback;
    if (!n->isObject()) return n->rgb();
    ObjectReader r(*n);
    b = parseBinding(r, true);
    Rgb factor = r.rgb("factor", Rgb(1.0f));
    r.finish(std::string("a textured ") + key + " (texture, factor, filter, wrap, transform, ...)");
    return factor;
  }

  // "alpha": a number or {"texture", "factor", sampler…} (the texture's alpha channel, or a grey
  // image's value); "alpha_mode": "opaque" | "mask"; "alpha_cutoff".
  void parseAlpha(ObjectReader& r, Material& m) {
    if (auto a = r.get("alpha"); a && a->isObject()) {
      ObjectReader ar(*a);
      m.alphaMap = parseBinding(ar, false);
      m.alpha = static_cast<float>(ar.number("factor", 1.0, 0.0, 1.0));
      ar.finish("a textured alpha (texture, factor, filter, wrap, transform, ...)");
    } else {
      m.alpha = static_cast<float>(r.number("alpha", 1.0, 0.0, 1.0));
    }
    m.alphaMode = r.choice("alpha_mode", {"opaque", "mask"}, "opaque") == "mask" ? AlphaMode::Mask : AlphaMode::Opaque;
    m.alphaCutoff = static_cast<float>(r.number("alpha_cutoff", 0.5, 0.0, 1.0));
  }

  Material parseMaterial(const std::string& name, const JsonNode& n) {
    ObjectReader r(n);
    Material m;
    m.name = name;
    m.ambient = colorTerm(r, "ambient", m.ambient, m.maps[kMapAmbient]);
    m.diffuse = colorTerm(r, "diffuse", m.diffuse, m.maps[kMapDiffuse]);
    m.specular = colorTerm(r, "specular", m.specular, m.maps[kMapSpecular]);
    if (auto s = r.get("shininess"); s && s->isObject()) {
      ObjectReader sr(*s);
      m.maps[kMapShininess] = parseBinding(sr, false);
      m.shininess = static_cast<float>(sr.number("factor", 1.0, 0.0, 1e30));
      sr.finish("a textured shininess (texture, factor, filter, wrap, transform, ...)");
    } else {
      m.shininess = static_cast<float>(r.number("shininess", m.shininess, 0.0, 1e30));
    }
    m.emission = colorTerm(r, "emission", m.emission, m.maps[kMapEmission]);
    m.twoSided = r.boolean("two_sided", m.twoSided);
    m.reflectivity = colorTerm(r, "reflectivity", m.reflectivity, m.maps[kMapReflectivity]);
    if (auto nm = r.get("normal_map")) {
      ObjectReader nr(*nm);
      m.normalMap = parseBinding(nr, false);
      m.normalScale = static_cast<float>(nr.number("scale", 1.0, -1e6, 1e6));
      nr.finish("a normal map (texture, scale, filter, wrap, transform, ...)");
    }
    if (auto hm = r.get("height_map")) {
      ObjectReader hr(*hm);
      m.heightMap = parseBinding(hr, false);
      m.heightStrength = static_cast<float>(hr.number("strength", 1.0, -1e6, 1e6));
      m.heightEpsilon = static_cast<float>(hr.number("epsilon", 0.0, 0.0, 1.0));
      hr.finish("a height map (texture, strength, epsilon, filter, wrap, transform, ...)");
    }
    if (m.normalMap.bound() && m.heightMap.bound()) n.fail("a material has either \"normal_map\" or \"height_map\", not both");
    parseAlpha(r, m);
    parseReflection(r, m);
    r.finish("a material");
    return m;
  }

  void parseMaterials(const JsonNode& n) {
    ObjectReader r(n);
    for (auto it = n.value->begin(); it != n.value->end(); ++it) {
      auto child = r.get(it.key());
      materialIndex_[it.key()] = static_cast<uint32_t>(scene_.materials.size());
      scene_.materials.push_back(parseMaterial(it.key(), *child));
    }
  }

  uint32_t materialByName(const JsonNode& n) {
    const std::string& name = n.string();
    auto it = materialIndex_.find(name);
    if (it == materialIndex_.end()) {
      std::vector<std::string> names;
      for (auto& [k, v] : materialIndex_) names.push_back(k);
      n.fail("unknown material \"" + name + "\"" + suggestChoices(name, names));
    }
    return it->second;
  }

  uint32_t defaultMaterial() {
    if (defaultMaterial_ < 0) {
      Material m;
      m.name = "<default>";
      defaultMaterial_ = static_cast<int>(scene_.materials.size());
      scene_.materials.push_back(m);
    }
    return static_cast<uint32_t>(defaultMaterial_);
  }

  void collectShapes(const JsonNode& n) {
    ObjectReader r(n);
    for (auto it = n.value->begin(); it != n.value->end(); ++it) shapes_[it.key()] = ShapeDef{{}, false, *r.get(it.key())};
  }

  uint32_t addMesh(Mesh&& m, const JsonNode& where) {
    RepairReport rep = repairMesh(m);
    if (rep.anything()) scene_.warnings.add(where.source->locate(where.path).format() + " repaired mesh: " + rep.describe());
    scene_.meshes.push_back(std::make_shared<const Mesh>(std::move(m)));
    return static_cast<uint32_t>(scene_.meshes.size() - 1);
  }

  // A built-in shape is an (a + 1) × (b + 1) grid of vertices (position, normal, uv: 32 bytes)
  // and 2ab triangles (12 bytes), charged before it is built: objects that each place an inline
  // sphere of tessellation 4096 would otherwise allocate 8 M triangles apiece unchecked.
  void chargeGrid(int a, int b, const char* what, const JsonNode& n) {
    const uint64_t vertices = uint64_t(a + 1) * uint64_t(b + 1), triangles = 2 * uint64_t(a) * uint64_t(b);
    context_.charge(vertices * 32 + triangles * 12, fmt::format("{} of {} triangles", what, triangles), doc_.locate(n.path));
  }

  LoadedModel loadShape(const JsonNode& n, const std::string& name) {
    ObjectReader r(n);
    std::string type = r.require("type", "one of plane, box, sphere, torus, mesh, gltf").choice({"plane", "box", "sphere", "torus", "mesh", "gltf"});
    LoadedModel model;
    auto single = [&](Mesh&& m) {
      m.name = name;
      uint32_t id = addMesh(std::move(m), n);
      const Mesh& mesh = *scene_.meshes[id];
      model.parts.push_back({id, -1, Mat4(1.0f), name});
      model.bounds = mesh.bounds;
      model.triangles = mesh.triangleCount();
    };
    if (type == "plane") {
      float sx = 1, sz = 1;
      if (auto s = r.get("size")) {
        if (s->isNumber()) sx = sz = static_cast<float>(s->number(1e-30, 1e30));
        else { Vec2 v = s->vec2(); sx = v.x; sz = v.y; }
      }
      int sub = static_cast<int>(r.integer("subdivisions", 1, 1, 2048));  // ≤ 8 M triangles
      chargeGrid(sub, sub, "a plane", n);
      single(makePlane(sx, sz, sub));
    } else if (type == "box") {
      Vec3 size(1.0f);
      if (auto s = r.get("size")) size = s->isNumber() ? Vec3(static_cast<float>(s->number(1e-30, 1e30))) : s->vec3();
      single(makeBox(size));
    } else if (type == "sphere") {
      float radius = static_cast<float>(r.number("radius", 1.0, 1e-30, 1e30));
      int tess = static_cast<int>(r.integer("tessellation", 32, 3, 4096));  // ≤ 8 M triangles
      chargeGrid(tess, std::max(2, tess / 2), "a sphere", n);
      single(makeSphere(radius, tess));
    } else if (type == "torus") {
      float major = static_cast<float>(r.number("major_radius", 1.0, 1e-30, 1e30));
      float minor = static_cast<float>(r.number("minor_radius", 0.3, 1e-30, 1e30));
      int tess = static_cast<int>(r.integer("tessellation", 48, 3, 4096));
      chargeGrid(tess, std::max(3, tess / 2), "a torus", n);
      single(makeTorus(major, minor, tess));
    } else if (type == "mesh") {
      Mesh m;
      auto pos = r.require("positions", "flat array of x, y, z").floats();
      if (pos.size() % 3 != 0) r.get("positions")->fail(fmt::format("positions: expected a multiple of 3 numbers, found {}", pos.size()));
      for (size_t i = 0; i < pos.size(); i += 3) m.positions.push_back(Vec3(pos[i], pos[i + 1], pos[i + 2]));
      if (auto nn = r.get("normals")) {
        auto v = nn->floats();
        if (v.size() != pos.size()) nn->fail(fmt::format("normals: expected {} numbers (one normal per position), found {}", pos.size(), v.size()));
        for (size_t i = 0; i < v.size(); i += 3) m.normals.push_back(Vec3(v[i], v[i + 1], v[i + 2]));
      }
      if (auto uv = r.get("uvs")) {
        auto v = uv->floats();
        if (v.size() != pos.size() / 3 * 2) uv->fail(fmt::format("uvs: expected {} numbers (one u, v per position), found {}", pos.size() / 3 * 2, v.size()));
        for (size_t i = 0; i < v.size(); i += 2) m.uvs.push_back(Vec2(v[i], v[i + 1]));
      }
      if (auto cn = r.get("colors")) {  // linear RGB or RGBA per position
        auto v = cn->floats();
        const size_t n = pos.size() / 3;
        if (v.size() != 3 * n && v.size() != 4 * n)
          cn->fail(fmt::format("colors: expected {} (RGB) or {} (RGBA) numbers, one colour per position, found {}", 3 * n, 4 * n, v.size()));
        const size_t k = v.size() / std::max<size_t>(n, 1);
        for (size_t i = 0; i < n; ++i) m.colors.push_back(Vec4(v[k * i], v[k * i + 1], v[k * i + 2], k == 4 ? v[k * i + 3] : 1.0f));
      }
      if (auto ix = r.get("indices")) {
        size_t count = ix->size();
        if (count % 3 != 0) ix->fail(fmt::format("indices: expected a multiple of 3 (triangles), found {}", count));
        for (size_t i = 0; i < count; ++i) {
          int64_t k = (*ix)[i].integer(0, 0xffffffffll);
          if (static_cast<size_t>(k) >= m.positions.size())
            (*ix)[i].fail(fmt::format("index {} is out of range: the mesh has {} positions", k, m.positions.size()));
          m.indices.push_back(static_cast<uint32_t>(k));
        }
      } else {
        if (m.positions.size() % 3 != 0) n.fail("a mesh without indices needs a multiple of 3 positions (one triangle per three)");
        for (uint32_t i = 0; i < m.positions.size(); ++i) m.indices.push_back(i);
      }
      single(std::move(m));
    } else {  // gltf
      JsonNode file = r.require("file", "path of a .gltf or .glb file, relative to the scene");
      std::string path = resolvePath(file);
      bool lights = r.boolean("import_lights", true);
      const SourceLocation where = file.source->locate(file.path);
      model = models_ ? models_->load(path, name, scene_, where, context_) : loadGltf(path, name, scene_, where, context_);
      if (!lights) model.lights.clear();
    }
    r.finish("a " + type + " shape");
    return model;
  }

  const LoadedModel& shapeByName(const JsonNode& ref) {
    const std::string& name = ref.string();
    auto it = shapes_.find(name);
    if (it == shapes_.end()) {
      std::vector<std::string> names;
      for (auto& [k, v] : shapes_) names.push_back(k);
      ref.fail("unknown shape \"" + name + "\"" + suggestChoices(name, names));
    }
    if (!it->second.loaded) {  // loaded once, however many objects place it
      it->second.model = loadShape(it->second.node, name);
      it->second.loaded = true;
    }
    return it->second.model;
  }

  void parseObjects(const JsonNode& n) {
    size_t count = n.size();
    std::vector<LoadedModel> inlineModels;  // keeps inline shapes alive for this loop
    for (size_t i = 0; i < count; ++i) {
      JsonNode o = n[i];
      ObjectReader r(o);
      std::string name = r.string("name", fmt::format("object{}", i));
      JsonNode shapeNode = r.require("shape", "the name of an entry in \"shapes\", or a shape object");
      const LoadedModel* model;
      LoadedModel inlineModel;
      if (shapeNode.isString()) model = &shapeByName(shapeNode);
      else { inlineModel = loadShape(shapeNode, name); model = &inlineModel; }
      std::optional<uint32_t> material;
      if (auto m = r.get("material")) material = materialByName(*m);
      DMat4 worldFromModel(1.0);
      if (auto t = r.get("transform")) worldFromModel = parseTransform(*t);
      bool visible = r.boolean("visible", true);
      r.finish("an object");
      if (!visible) continue;
      // An object places every part and light of its model: a model shared by many objects
      // multiplies, so the instances are charged before they are made.
      context_.charge(saturatingMul(model->parts.size() + model->lights.size(), sizeof(Instance) + 64), fmt::format("object \"{}\": {} instances", name, model->parts.size()),
                      doc_.locate(o.path));
      for (const auto& part : model->parts) {
        uint32_t mat = material ? *material : (part.material >= 0 ? static_cast<uint32_t>(part.material) : defaultMaterial());
        DMat4 m = worldFromModel * part.modelFromMesh;
        if (!isFinite(Mat4(m))) o.fail("the object's transform combined with the model's is not finite");
        scene_.instances.push_back({model->parts.size() == 1 ? name : name + "/" + part.name, part.mesh, mat, m});
      }
      for (Light l : model->lights) {
        l.position = DVec3(worldFromModel * DVec4(l.position, 1.0));
        Vec3 d = Vec3(DMat3(worldFromModel) * DVec3(l.direction));
        float len = glm::length(d);
        l.direction = len > 0.0f ? d / len : l.direction;
        l.name = name + "/" + l.name;
        scene_.lights.push_back(l);
      }
    }
  }

  void parseLights(const JsonNode& n) {
    size_t count = n.size();
    for (size_t i = 0; i < count; ++i) {
      JsonNode ln = n[i];
      ObjectReader r(ln);
      Light l;
      l.name = r.string("name", fmt::format("light{}", i));
      std::string type = r.require("type", "ambient, point, spot or directional").choice({"ambient", "point", "spot", "directional"});
      l.type = type == "ambient" ? LightType::Ambient : type == "point" ? LightType::Point : type == "spot" ? LightType::Spot : LightType::Directional;
      l.diffuse = r.rgb("intensity", Rgb(1.0f));
      l.specular = r.rgb("specular", l.diffuse);
      if (l.type == LightType::Point || l.type == LightType::Spot) {
        l.position = r.dvec3("position", DVec3(0.0));
        if (auto a = r.get("attenuation")) {
          ObjectReader ar(*a);
          l.attenuation.constant = static_cast<float>(ar.number("constant", 1.0, 0.0, 1e30));
          l.attenuation.linear = static_cast<float>(ar.number("linear", 0.0, 0.0, 1e30));
          l.attenuation.quadratic = static_cast<float>(ar.number("quadratic", 0.0, 0.0, 1e30));
          ar.finish("attenuation (constant, linear, quadratic)");
          if (l.attenuation.constant + l.attenuation.linear + l.attenuation.quadratic <= 0.0f)
            a->fail("attenuation: at least one of constant, linear, quadratic must be positive");
        }
      }
      if (l.type == LightType::Spot || l.type == LightType::Directional) {
        auto d = r.get("direction");
        auto t = r.get("target");
        if (d && t) ln.fail("a light has either \"direction\" or \"target\", not both");
        DVec3 dir = d ? d->dvec3() : t ? t->dvec3() - l.position : DVec3(0, -1, 0);
        double len = glm::length(dir);
        if (!(len > 0.0) || !std::isfinite(len)) (d ? *d : t ? *t : ln).fail("the light direction must be a non-zero vector");
        l.direction = Vec3(dir / len);
      }
      if (l.type == LightType::Spot) {
        l.cutoffDegrees = static_cast<float>(r.number("cutoff", 45.0, 0.0, 90.0));
        l.spotExponent = static_cast<float>(r.number("exponent", 0.0, 0.0, 1e30));
        if (auto inner = r.get("inner_cutoff")) {
          l.innerCutoffDegrees = static_cast<float>(inner->number(0.0, 90.0));
          if (l.innerCutoffDegrees > l.cutoffDegrees)
            inner->fail(fmt::format("inner_cutoff ({:g}°) must not exceed cutoff ({:g}°): the falloff runs from the inner cone out to the cutoff",
                                    l.innerCutoffDegrees, l.cutoffDegrees));
        }
      }
      if (l.type == LightType::Point || l.type == LightType::Spot) {
        l.range = static_cast<float>(r.number("range", 0.0, 0.0, 1e30));
        if (auto a = r.get("area")) l.area = parseArea(*a, l);
      }
      if (l.type != LightType::Ambient) l.shadow = parseShadow(r, l);
      r.finish("a " + type + " light");
      scene_.lights.push_back(l);
    }
  }

  // "area": {"shape": "sphere" | "disk" | "rect", "radius" | "width", "height", "normal", "samples", "seed"}.
  AreaLight parseArea(const JsonNode& n, const Light& l) {
    ObjectReader o(n);
    AreaLight a;
    const std::string shape = o.require("shape", "sphere, disk or rect").choice({"sphere", "disk", "rect"});
    a.shape = shape == "sphere" ? AreaLight::Shape::Sphere : shape == "disk" ? AreaLight::Shape::Disk : AreaLight::Shape::Rect;
    if (a.shape == AreaLight::Shape::Rect) {
      a.width = static_cast<float>(o.require("width", "the rectangle's width (> 0)").number(1e-30, 1e30));
      a.height = static_cast<float>(o.require("height", "the rectangle's height (> 0)").number(1e-30, 1e30));
    } else {
      a.radius = static_cast<float>(o.require("radius", "the " + shape + "'s radius (> 0)").number(1e-30, 1e30));
    }
    if (a.shape != AreaLight::Shape::Sphere) {
      // Faces along the spot's axis, or "normal" (a point light's panel; default facing down).
      if (auto nn = o.get("normal")) {
        const DVec3 v = nn->dvec3();
        const double len = glm::length(v);
        if (!(len > 0.0) || !std::isfinite(len)) nn->fail("normal: the direction the light's face looks must be a non-zero vector");
        a.normal = Vec3(v / len);
      } else if (l.type == LightType::Spot) {
        a.normal = l.direction;
      }
    }
    a.samples = static_cast<int>(o.integer("samples", a.samples, 1, 64));
    a.seed = static_cast<uint32_t>(o.integer("seed", 0, 0, 0xffffffffLL));
    o.finish(a.shape == AreaLight::Shape::Rect ? "a rectangle light (shape, width, height, normal, samples, seed)"
             : a.shape == AreaLight::Shape::Disk ? "a disk light (shape, radius, normal, samples, seed)"
                                                 : "a sphere light (shape, radius, samples, seed)");
    return a;
  }

  // "shadow": "none" | "raytraced" | "shadowmap" | "stencil" | "projective", or {"technique": ...,
  // the technique's parameters}.
  ShadowTechnique parseShadow(ObjectReader& r, Light& l) {
    auto n = r.get("shadow");
    if (!n) return ShadowTechnique::None;
    const std::string t = techniqueChoice(*n, {"none", "raytraced", "shadowmap", "stencil", "projective", "lightmap", "pcss", "vsm"}, [&](ObjectReader& o, const std::string& t) -> std::string {
      if (t == "lightmap") {
        LightmapSettings& m = l.lightmap;
        m.density = static_cast<float>(o.number("density", m.density, 1e-30, 1e30));
        m.maxSize = static_cast<int>(o.integer("max_size", m.maxSize, 1, 16384));
        m.samples = static_cast<int>(o.integer("samples", m.samples, 1, 16));
        if (auto rs = o.get("receivers")) {
          for (size_t k = 0; k < rs->size(); ++k) {
            ProjectiveShadowSettings named;  // the same name lookup as a projective receiver, without the plane
            objectInstances((*rs)[k], named);
            m.receivers.insert(m.receivers.end(), named.receiverInstances.begin(), named.receiverInstances.end());
          }
        }
        return "a light map (technique, density, max_size, samples, receivers)";
      }
      if (t == "stencil") {
        const std::string mode = o.choice("mode", {"auto", "zpass", "zfail"}, "auto");
        l.stencil.mode = mode == "zpass" ? StencilMode::ZPass : mode == "zfail" ? StencilMode::ZFail : StencilMode::Auto;
        l.stencil.bits = static_cast<int>(o.integer("stencil_bits", l.stencil.bits, 1, 32));
        return "a stencil shadow (technique, mode, stencil_bits)";
      }
      if (t == "projective") {
        parseReceiver(o.require("receiver", "the name of the object the shadows fall on (a planar object)"), l.projective);
        return "a projective shadow (technique, receiver)";
      }
      if (t != "shadowmap" && t != "pcss" && t != "vsm") return "a shadow (technique)";
      ShadowMapSettings& m = l.shadowMap;
      if (t != "shadowmap") return parseSoftShadowMap(o, t, l);
      parseDepthMap(o, m);
      m.normalOffset = static_cast<float>(o.number("normal_offset", m.normalOffset, 0.0, 1e6));
      if (auto pcf = o.get("pcf"); pcf && pcf->isString()) {
        pcf->choice({"light"});
        if (!l.area.present()) pcf->fail("pcf: \"light\" sizes the kernel from the light's area, and this light has none (give it \"area\", or a kernel width 1, 3, 5, …)");
        m.pcfFromLight = true;
        m.filterTaps = static_cast<int>(o.integer("filter_taps", m.filterTaps, 1, 16));
      } else {
        m.pcf = static_cast<int>(o.integer("pcf", m.pcf, 1, 15));
        if (m.pcf % 2 == 0) o.get("pcf")->fail(fmt::format("pcf: the kernel width must be odd (1, 3, 5, …), found {}", m.pcf));
      }
      const std::string fit = o.choice("fit", {"view", "scene"}, "view");
      m.fit = fit == "scene" ? ShadowMapSettings::Fit::Scene : ShadowMapSettings::Fit::View;
      m.cascades = static_cast<int>(o.integer("cascades", m.cascades, 1, 8));
      m.splitLambda = static_cast<float>(o.number("split_lambda", m.splitLambda, 0.0, 1.0));
      m.cascadeBlend = static_cast<float>(o.number("cascade_blend", m.cascadeBlend, 0.0, 0.5));
      if (m.cascades > 1 && l.type != LightType::Directional)
        o.get("cascades")->fail(fmt::format("cascades: only a directional light's map is split into cascades (this light is a {} light); remove it, or use 1",
                                            l.type == LightType::Spot ? "spot" : "point"));
      if (m.cascades > 1 && m.fit == ShadowMapSettings::Fit::Scene)
        o.get("cascades")->fail("cascades: cascades split the camera's view, so they need \"fit\": \"view\" (the default), not \"scene\"");
      return m.pcfFromLight ? "a shadow map with a light-sized kernel (technique, resolution, bias, slope_bias, normal_offset, pcf, filter_taps, fit)"
                            : "a shadow map (technique, resolution, bias, slope_bias, normal_offset, pcf, fit, cascades, split_lambda, cascade_blend)";
    });
    if (t == "projective" && !n->isObject()) n->fail("a projective shadow needs its receiver: {\"technique\": \"projective\", \"receiver\": \"<object name>\"}");
    if ((t == "pcss" || t == "vsm") && !n->isObject()) n->fail(t + " needs a light with an \"area\"; give the shadow as {\"technique\": \"" + t + "\", ...} on such a light");
    if (t == "pcss") return ShadowTechnique::Pcss;
    if (t == "vsm") return ShadowTechnique::Vsm;
    return t == "raytraced" ? ShadowTechnique::RayTraced : t == "shadowmap" ? ShadowTechnique::ShadowMap
         : t == "stencil"   ? ShadowTechnique::Stencil   : t == "projective" ? ShadowTechnique::Projective
         : t == "lightmap"  ? ShadowTechnique::Lightmap  : ShadowTechnique::None;
  }

  // What every depth-map technique reads: the map's size and its biases (in texels).
  static void parseDepthMap(ObjectReader& o, ShadowMapSettings& m) {
    m.resolution = static_cast<int>(o.integer("resolution", m.resolution, 1, 16384));
    m.bias = static_cast<float>(o.number("bias", m.bias, 0.0, 1e30));
    m.slopeBias = static_cast<float>(o.number("slope_bias", m.slopeBias, 0.0, 1e6));
  }

  // "pcss" and "vsm": a perspective depth map from an area light (point or spot), and the
  // technique's own parameters.
  std::string parseSoftShadowMap(ObjectReader& o, const std::string& t, Light& l) {
    if (!l.area.present())
      o.node().fail(t + " softens shadows by the light's size, and this light has no \"area\" (give it {\"shape\": \"sphere\" | \"disk\" | \"rect\", ...}, or use \"shadowmap\")");
    ShadowMapSettings& m = l.shadowMap;
    parseDepthMap(o, m);
    if (t == "pcss") {
      m.blockerSearch = static_cast<int>(o.integer("blocker_search", m.blockerSearch, 1, 16));
      m.filterTaps = static_cast<int>(o.integer("filter_taps", m.filterTaps, 1, 16));
      return "a pcss shadow (technique, resolution, bias, slope_bias, blocker_search, filter_taps)";
    }
    m.lightBleeding = static_cast<float>(o.number("light_bleeding", m.lightBleeding, 0.0, 0.99));
    return "a vsm shadow (technique, resolution, bias, slope_bias, light_bleeding)";
  }

  // The receiver of projective shadows: every instance the object made (all parts of a model),
  // which must lie in one plane, the plane shadows are flattened onto.
  // The instances an object name made (all parts of a model), for receivers.
  void objectInstances(const JsonNode& n, ProjectiveShadowSettings& p) {
    p.receiver = n.string();
    std::vector<std::string> names;
    for (uint32_t i = 0; i < scene_.instances.size(); ++i) {
      const std::string& in = scene_.instances[i].name;
      if (in == p.receiver || in.rfind(p.receiver + "/", 0) == 0) p.receiverInstances.push_back(i);
      names.push_back(in.substr(0, in.find('/')));
    }
    if (p.receiverInstances.empty()) n.fail("unknown object \"" + p.receiver + "\" (the receiver must be a visible object)" + suggestChoices(p.receiver, names));
  }

  void parseReceiver(const JsonNode& n, ProjectiveShadowSettings& p) {
    objectInstances(n, p);
    // The plane through the largest triangle; every vertex must lie on it (relative tolerance).
    std::vector<DVec3> points;
    DVec3 best(0.0);
    double extent = 0.0;
    for (uint32_t i : p.receiverInstances) {
      const Instance& inst = scene_.instances[i];
      const Mesh& m = *scene_.meshes[inst.mesh];
      const size_t first = points.size();
      for (const Vec3& v : m.positions) points.push_back(DVec3(inst.worldFromObject * DVec4(DVec3(v), 1.0)));
      for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        const DVec3 &a = points[first + m.indices[t]], &b = points[first + m.indices[t + 1]], &c = points[first + m.indices[t + 2]];
        DVec3 nrm = glm::cross(b - a, c - a);
        if (glm::length(nrm) > glm::length(best)) { best = nrm; p.plane = DVec4(glm::normalize(nrm), -glm::dot(glm::normalize(nrm), a)); }
      }
    }
    for (const DVec3& q : points) extent = std::max(extent, glm::length(q - points.front()));
    if (!(glm::length(best) > 0.0)) n.fail("the receiver \"" + p.receiver + "\" has no triangle with an area: it spans no plane");
    for (const DVec3& q : points) {
      const double d = glm::dot(DVec3(p.plane), q) + p.plane.w;
      if (std::abs(d) > 1e-4 * extent)
        n.fail(fmt::format("the receiver \"{}\" is not planar (a vertex lies {:g} off the plane of its largest triangle, {:g} of its size): projective shadows fall on a plane",
                           p.receiver, d, d / extent));
    }
  }

  void parseRender(const JsonNode& n) {
    ObjectReader r(n);
    scene_.render.maxDepth = static_cast<int>(r.integer("max_depth", 4, 0, 64));
    scene_.render.rayTracedPrimary = r.choice("primary", {"raster", "raytraced"}, "raster") == "raytraced";
    if (auto ss = r.get("supersample")) {
      scene_.render.supersample = static_cast<int>(ss->integer(1, 64));
      const int64_t side = int64_t(std::max(scene_.film.width, scene_.film.height)) * scene_.render.supersample;
      if (side > 4 * int64_t(kMaxFilmSide))
        ss->fail(fmt::format("supersample {} makes the internal film {} pixels wide, more than {}", scene_.render.supersample, side, 4 * kMaxFilmSide));
    }
    if (auto m = r.get("msaa")) {
      scene_.render.msaa = static_cast<int>(m->integer(1, 8));
      const int n = scene_.render.msaa;
      if (n != 1 && n != 2 && n != 4 && n != 8)  // raster/sample_pattern.h has these
        m->fail(fmt::format("expected 1, 2, 4 or 8 samples per pixel (the standard multisample patterns), got {}", scene_.render.msaa));
    }
    r.finish("render");
  }

  void parseCompare(const JsonNode& n) {
    ObjectReader r(n);
    scene_.compare.groups = parseSweepGroups(r);
    if (auto ref = r.get("reference")) scene_.compare.referenceOverrides = overridesOf(*ref);
    scene_.compare.repeat = static_cast<int>(r.integer("repeat", 3, 1, 100));
    scene_.compare.threshold = r.number("threshold", 0.05, 0.0, 1e30);
    r.finish("compare (vary, variants, groups, reference, repeat, threshold)");
  }

  void parseFog(const JsonNode& n) {
    ObjectReader r(n);
    Fog& f = scene_.fog;
    std::string mode = r.choice("mode", {"none", "linear", "exp", "exp2"}, "none");
    f.mode = mode == "linear" ? FogMode::Linear : mode == "exp" ? FogMode::Exp : mode == "exp2" ? FogMode::Exp2 : FogMode::None;
    f.color = r.rgb("color", f.color);
    if (f.mode == FogMode::Exp || f.mode == FogMode::Exp2) f.density = static_cast<float>(r.number("density", 1.0, 0.0, 1e30));
    if (f.mode == FogMode::Linear) {
      f.start = static_cast<float>(r.number("start", 0.0, 0.0, 1e30));
      f.end = static_cast<float>(r.number("end", 1.0, 0.0, 1e30));
      if (!(f.end > f.start)) n.fail(fmt::format("fog: end ({:g}) must be greater than start ({:g})", f.end, f.start));
    }
    r.finish(mode == "none" ? "fog" : "fog with mode " + mode);
  }
};

}  // namespace

namespace {
Scene parseWithBudget(JsonSource& doc, const std::string& baseDir, const ParseOptions& options, MemoryBudget& budget) {
  applyOverrides(doc, options.overrides);
  Scene scene = SceneParser(doc, baseDir, options, budget).parse();
  scene.loadedBytes = budget.used();
  return scene;
}
}  // namespace

Scene parseScene(JsonSource& doc, const std::string& baseDir, const ParseOptions& options) {
  MemoryBudget budget(options.maxMemoryBytes ? options.maxMemoryBytes : defaultMemoryLimit());
  return parseWithBudget(doc, baseDir, options, budget);
}

bool isModelFile(const std::string& path) {
  const std::string e = lowerExtension(path);
  return e == ".gltf" || e == ".glb";
}

namespace {
// A model where a scene is expected: the starting scene `glint scene-from` writes around it by
// default (the model's camera, a key light with a shadow map, a fill light, a ground), parsed in
// memory with the same overrides, so -D film.width=… and every check apply. The model is read
// once: the scene's load finds it in the cache the starting scene's load filled.
Scene loadModelAsScene(const std::string& path, const ParseOptions& options) {
  GltfCache ownCache;
  ParseOptions parse = options;
  if (!parse.models) parse.models = &ownCache;
  SceneFromOptions from;
  from.modelPathFromScene = fs::path(path).filename().string();
  from.maxMemoryBytes = options.maxMemoryBytes;
  from.sandbox = options.sandbox;
  from.models = parse.models;
  const SceneFromResult start = sceneFromModel(path, from);
  // Messages about the generated text name it so: `glint scene-from` writes the same scene to read.
  JsonSource doc = JsonSource::parse(start.scene.dump(2), path + " (as the scene glint scene-from writes for it)");
  const std::string dir = fs::path(path).parent_path().string();
  return parseScene(doc, dir.empty() ? "." : dir, parse);
}
}  // namespace

Scene loadScene(const std::string& path, const ParseOptions& options) {
  if (isModelFile(path)) return loadModelAsScene(path, options);
  MemoryBudget budget(options.maxMemoryBytes ? options.maxMemoryBytes : defaultMemoryLimit());
  FileIdentity identity;
  JsonSource doc = JsonSource::load(path, &budget, &identity);
  std::string dir = fs::path(path).parent_path().string();
  Scene scene = parseWithBudget(doc, dir.empty() ? "." : dir, options, budget);
  scene.inputFiles.insert(scene.inputFiles.begin(), identity);
  return scene;
}

}  // namespace glint
