// The editable scene: plain data produced by the parser (scene file → Scene) and read by the
// render plan and the passes. Units are the scene's own; angles are degrees in the file and
// radians here only where named so.
#pragma once
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/diagnostics.h"
#include "core/input_file.h"
#include "core/large_buffer.h"
#include "core/math.h"
#include "texture/environment.h"
#include "texture/texture.h"

namespace glint {

enum class Projection { Perspective, Orthographic };

struct Camera {
  Projection projection = Projection::Perspective;
  float fovYDegrees = 45.0f;  // perspective: full vertical field of view
  float orthoHeight = 2.0f;   // orthographic: height of the view volume in world units
  float near = 0.1f;
  float far = 1000.0f;
  // Camera looks down its −Z with +Y up (OpenGL convention). Scene transforms are kept in
  // double so that scenes far from the origin (1e6) lose nothing before render space (plan/view.h).
  DMat4 worldFromCamera{1.0};
};

enum class PixelType { Half, Float };

// OpenEXR's compression of the output: zip (lossless, 16-row blocks; the default), piz
// (lossless wavelet), dwaa (lossy DCT, 32-row blocks) or none.
enum class ExrCompression { Zip, Piz, Dwaa, None };
// zip's encoder effort on zlib's scale of 1–9 (OpenEXR's zipCompressionLevel); any level writes
// standard zip chunks. 1, the default, is Intel ISA-L's igzip level 1: on a 4K half RGBA film
// 6–9× faster than libdeflate's level 2 on one thread, for files 23–31 % larger. 2–9 are
// libdeflate's levels (2 was the encoder before; 6 and more for the smallest files).
constexpr int kDefaultZipLevel = 1;

// How 8-bit outputs (PNG, JPEG: previews) show scene-linear radiance, through OpenColorIO
// (film/view_transform): the sRGB curve, clipped, or ACES 1.0 SDR-video (highlights roll off).
enum class DisplayView { Standard, Filmic };

struct FilmSettings {
  int width = 640;
  int height = 480;
  PixelType pixelType = PixelType::Half;
  Rgb background{0.0f};
  bool depthAov = false;   // channel Z: eye-space depth along the view axis
  bool normalAov = false;  // channels N.X N.Y N.Z: world-space shading normal
  // The surface AOVs (film.h, SurfaceAovs): what the visible point is, from its triangle and
  // barycentrics, whichever technique shaded it.
  bool positionAov = false;    // P.X P.Y P.Z: world-space position
  bool uvAov = false;          // UV.U UV.V: the mesh's TEXCOORD_0 (0 without one)
  bool albedoAov = false;      // albedo.R .G .B: the diffuse colour after textures and vertex colours
  bool instanceIdAov = false;  // id.instance (uint32): 1 + Scene::instances index, 0 on the background
  bool materialIdAov = false;  // id.material (uint32): 1 + the material's index, 0 on the background
  // V.<light>: per non-ambient light, the visibility its shadow technique computed at the visible
  // point (1 lit, 0 shadowed, fractions from filtering and area lights; 1 where the light does not
  // reach; 0 on the background) — what `compare --channel V.<light>` measures.
  bool visibilityAov = false;
  bool alpha = true;       // channel A: coverage (1 where a surface is seen, 0 on the background)
  ExrCompression compression = ExrCompression::Zip;
  int zipLevel = kDefaultZipLevel;  // zip only
  float exposure = 0.0f;  // stops, applied before the view of 8-bit outputs (EXR, TIFF, HDR keep the radiance)
  DisplayView view = DisplayView::Standard;
};

// How an effect is computed: an approximation, or the ray-traced reference. R3 and R4 add
// techniques (environment maps, shadow maps, ...); "reference" rendering maps each to RayTraced.
enum class ShadowTechnique { None, RayTraced, ShadowMap, Stencil, Projective, Lightmap, Pcss, Vsm };

// "shadow": {"technique": "shadowmap", ...}: a depth map rendered from the light (perspective for
// spot lights, six 90° faces for point lights, orthographic fitted to the scene for directional
// lights), storing the distance along the light's axis. A point is lit when its own distance,
// less the bias, does not exceed the map's (docs/SHADOWS.md).
struct ShadowMapSettings {
  int resolution = 1024;
  float bias = 1.0f;          // constant, in texels (sizes of one map texel at the point): scale-free
  float slopeBias = 1.0f;     // in texels × tan(angle between normal and light)
  float normalOffset = 0.0f;  // lookup point moved along the normal, in texels
  int pcf = 1;                // kernel width in texels (1: one comparison, hard shadows)
  // Directional lights: what the orthographic map covers — "view", the camera's frustum clipped to
  // the scene's depth range (split into `cascades` maps by the practical scheme, λ between uniform
  // and logarithmic splits, with an optional blend band at each cascade's far end as a fraction of
  // its depth range), or "scene", the whole scene's bounds (one map).
  enum class Fit : uint8_t { View, Scene };
  Fit fit = Fit::View;
  int cascades = 1;
  float splitLambda = 0.75f;
  float cascadeBlend = 0.0f;
  // Area lights (docs/SOFT_SHADOWS.md). "pcf": "light": the kernel is as wide at the receiver as
  // the light (the penumbra of an occluder halfway to it: the fixed-penumbra classic).
  bool pcfFromLight = false;
  // "pcss" (Fernando 2005): a blockerSearch² search over the region of the map the light's area
  // sees through the point, then the penumbra w = L·(d_r − d_b)/d_b filtered by up to
  // filterTaps² bilinear comparisons. "vsm": variance shadow maps over a summed-area table, the
  // light-sized kernel; lightBleeding ∈ [0, 1) cuts Chebyshev's bound below that fraction.
  int blockerSearch = 4;
  int filterTaps = 4;
  float lightBleeding = 0.2f;
};

// "shadow": {"technique": "stencil", ...}: shadow volumes (silhouette edges extruded to infinity)
// counted in a stencil buffer against the visible depth, the lecture's counting; z-pass or z-fail
// (Carmack's reverse), chosen per frame by whether the camera may be inside a volume.
enum class StencilMode { Auto, ZPass, ZFail };
struct StencilShadowSettings {
  StencilMode mode = StencilMode::Auto;
  int bits = 32;  // counter width; counts wrap modulo 2^bits (8 is OpenGL's usual stencil buffer)
};

// "shadow": {"technique": "projective", "receiver": "floor"}: occluders flattened onto the
// receiver's plane by the lecture's shadowProjectionMatrix(light, plane), drawn through the stencil
// buffer so that overlaps do not double-darken and nothing spills past the receiver.
struct ProjectiveShadowSettings {
  std::string receiver;                   // object name as written in the scene
  std::vector<uint32_t> receiverInstances;  // Scene::instances it names (all parts of a model)
  DVec4 plane{0.0, 1.0, 0.0, 0.0};          // world space, unit normal: n·x + d = 0
};

// "shadow": {"technique": "lightmap", ...}: the light's diffuse lighting and its shadows baked per
// texel with Embree rays into a per-object atlas (one chart per triangle, padded), looked up at
// shading; specular stays per pixel, weighted by the baked visibility. Cached on disk by a hash
// of everything the bake depends on.
struct LightmapSettings {
  float density = 16.0f;  // texels per scene unit along each surface axis
  int maxSize = 2048;     // per object, the atlas holds at most maxSize² texels (density lowered to fit)
  int samples = 2;        // N×N visibility and lighting samples per texel
  std::vector<uint32_t> receivers;  // instances baked; empty: every instance
};

enum class ReflectionTechnique { None, RayTraced, EnvMap };

// "reflection": "envmap": the mirror direction looks up an environment map instead of tracing a
// ray. Without a probe it is the scene's environment (converted to `layout`/`size` when given);
// with one, a cube map of the scene rendered by the rasterizer from `probePosition` (the
// reflecting objects hidden), converted to `layout`. The distant-reflection assumption: the map
// is exact only for a point at the probe, or for an environment at infinity.
struct EnvmapReflection {
  bool probe = false;
  DVec3 probePosition{0.0};
  bool convert = false;  // layout/size given
  EnvLayout layout = EnvLayout::Cube;
  int size = 128;
};

// Material terms a texture can drive; each bound texture multiplies the term's constant (its
// factor), as glTF's baseColorFactor × baseColorTexture. Shininess reads the red channel.
enum MaterialMap : uint8_t { kMapAmbient, kMapDiffuse, kMapSpecular, kMapShininess, kMapEmission, kMapReflectivity, kMaterialMapCount };

// glTF's metallic-roughness, read per shaded point and mapped onto the terms below by
// scene/pbr_mapping.h: the base colour (baseColorTexture × baseColorFactor × COLOR_0), metallic
// (the blue channel of metallicRoughnessTexture × metallicFactor) and roughness (green × its
// factor); the occlusion texture's red channel scales the ambient term (M_D + F0), by
// 1 + strength·(R − 1).
// `enabled` only when a texture or vertex colours make the terms vary: otherwise the import folds
// the constants into ambient, diffuse, specular and shininess.
struct PbrTerms {
  bool enabled = false;
  Rgb baseColorFactor{1.0f};
  float metallicFactor = 1.0f, roughnessFactor = 1.0f, occlusionStrength = 1.0f;
  TextureBinding baseColor, metallicRoughness, occlusion;
};

// Coverage: a surface is opaque, or alpha-tested — present where alpha ≥ alphaCutoff, cut out
// elsewhere, in every pass that sees it (scene/alpha_mask.h). glTF's BLEND is drawn as MASK.
enum class AlphaMode : uint8_t { Opaque, Mask };

struct Material {
  std::string name;
  Rgb ambient{0.1f};
  Rgb diffuse{0.8f};
  Rgb specular{0.0f};
  float shininess = 32.0f;  // Blinn specular exponent
  Rgb emission{0.0f};
  bool twoSided = false;
  Rgb reflectivity{0.0f};  // mirror reflection weight: c += reflectivity · (radiance along the mirror direction)
  ReflectionTechnique reflection = ReflectionTechnique::None;
  EnvmapReflection envmap;  // reflection = EnvMap
  std::array<TextureBinding, kMaterialMapCount> maps;
  // Tangent-space normal map, OpenGL convention as glTF: n = 2·rgb − 1 in the frame (T, B, N) with
  // T along increasing u and B towards the image's top (B = w·N×T for glTF tangents); its XY
  // scaled by normalScale as glTF's normalTexture.scale.
  TextureBinding normalMap;
  float normalScale = 1.0f;
  // Height map turned into normals by the lecture's finite differences, in the frame
  // M = (u, v, w) of the polygon (docs/TEXTURES.md); heightStrength is the height of a texture
  // value 1 in UV units; heightEpsilon 0 means one texel of the base level.
  TextureBinding heightMap;
  float heightStrength = 1.0f;
  float heightEpsilon = 0.0f;
  PbrTerms pbr;  // glTF materials whose metallic-roughness varies per point
  // alpha = alpha × the alpha map (its alpha channel; a one-channel image's value) × the vertex
  // colour's alpha; glTF: baseColorFactor.a × baseColorTexture.a × COLOR_0.a.
  AlphaMode alphaMode = AlphaMode::Opaque;
  float alpha = 1.0f;
  float alphaCutoff = 0.5f;
  TextureBinding alphaMap;

  bool textured() const {
    for (const TextureBinding& b : maps)
      if (b.bound()) return true;
    return normalMap.bound() || heightMap.bound() || pbr.enabled;
  }
  // f(binding) for every binding the shading reads (bound or not): the maps, normal and height
  // maps and the PBR textures. Not the alpha map: the alpha mask (scene/alpha_mask) reads it by
  // the mesh's own coordinates, at the finest level.
  template <class F>
  void forEachShadingBinding(F&& f) const {
    for (const TextureBinding& b : maps) f(b);
    for (const TextureBinding* b : {&normalMap, &heightMap, &pbr.baseColor, &pbr.metallicRoughness, &pbr.occlusion}) f(*b);
  }
  // Whether any bound texture the shading reads takes object-space coordinates.
  bool readsObjectPosition() const {
    bool any = false;
    forEachShadingBinding([&](const TextureBinding& b) { any = any || (b.bound() && b.coordinates == TexCoordSource::Object); });
    return any;
  }
  // Whether any bound texture the shading reads takes TEXCOORD_1.
  bool readsUv1() const {
    bool any = false;
    forEachShadingBinding([&](const TextureBinding& b) { any = any || (b.bound() && b.coordinates == TexCoordSource::Uv1); });
    return any;
  }
};

enum class LightType { Ambient, Point, Spot, Directional };

// OpenGL's attenuation 1 / (constant + linear·d + quadratic·d²).
struct Attenuation {
  float constant = 1.0f;
  float linear = 0.0f;
  float quadratic = 0.0f;
};

// "area": {"shape": ...}: a point or spot light with a size (docs/SOFT_SHADOWS.md). Its
// unshadowed Blinn-Phong term is the centre's; shadows scale it by the fraction V of the light's
// area visible from the point. Sphere: the disk of `radius` facing the point (its silhouette,
// exact for a distant point); disk of `radius` and rectangle `width` × `height` face along
// `normal` (the spot axis for spots), the rectangle's width along normal × Y (× Z when normal ∥ Y).
// The ray-traced V is `samples`² stratified occlusion rays per point, jittered by `seed`.
struct AreaLight {
  enum class Shape : uint8_t { None, Sphere, Disk, Rect };
  Shape shape = Shape::None;
  float radius = 0.0f, width = 0.0f, height = 0.0f;
  Vec3 normal{0.0f, -1.0f, 0.0f};
  int samples = 8;
  uint32_t seed = 0;
  bool present() const { return shape != Shape::None; }
  // The side of the square of the same area: the width a square kernel stands for.
  float squareSide() const {
    return shape == Shape::Rect ? std::sqrt(width * height) : std::sqrt(3.14159265f) * radius;
  }
};

struct Light {
  std::string name;
  LightType type = LightType::Point;
  Rgb diffuse{1.0f};   // I_D (and I_A for an ambient light)
  Rgb specular{1.0f};  // I_S
  DVec3 position{0.0};                 // point, spot (world space, double like all placements)
  Vec3 direction{0.0f, -1.0f, 0.0f};   // spot axis s, or the direction light travels (directional); unit
  float cutoffDegrees = 180.0f;        // spot: half-angle of the cone
  float spotExponent = 0.0f;
  // spot: where KHR_lights_punctual's smooth falloff begins; from it out to the cutoff the spot
  // factor falls as t², t = (cos θ − cos cutoff)/(cos inner − cos cutoff). < 0: a hard cutoff.
  float innerCutoffDegrees = -1.0f;
  // point, spot: KHR_lights_punctual's range: the attenuation is windowed by
  // clamp(1 − (d/range)⁴, 0, 1), zero beyond it. 0: no range.
  float range = 0.0f;
  Attenuation attenuation;
  ShadowTechnique shadow = ShadowTechnique::None;
  ShadowMapSettings shadowMap;  // shadow = ShadowMap
  StencilShadowSettings stencil;          // shadow = Stencil
  ProjectiveShadowSettings projective;    // shadow = Projective
  LightmapSettings lightmap;              // shadow = Lightmap
  AreaLight area;                         // point, spot: a size (soft shadows)
};

enum class FogMode { None, Linear, Exp, Exp2 };

struct Fog {
  FogMode mode = FogMode::None;
  float density = 1.0f;  // exp, exp2
  float start = 0.0f;    // linear
  float end = 1.0f;      // linear
  Rgb color{0.0f};
};

// A triangle mesh in its own object space. Shared by every instance that places it.
// Its arrays are FrameVectors (core/large_buffer): resize() leaves them unwritten, so that a large
// mesh's pages are first touched by the parallel loops that fill them, not zeroed on one thread
// before (a 1 M-triangle sphere's arrays are 28 MB).
struct Mesh {
  std::string name;
  FrameVector<Vec3> positions;
  FrameVector<Vec3> normals;   // one per position (computed at load when absent)
  FrameVector<Vec2> uvs;       // TEXCOORD_0 when present, else empty
  FrameVector<Vec4> tangents;  // glTF TANGENT (xyz, w = bitangent sign) when present, else empty
  FrameVector<Vec2> lightmapUvs;  // glTF TEXCOORD_1 when present (a light-map unwrap), else empty
  // Vertex colours (glTF COLOR_0, an inline mesh's "colors"), linear RGBA, when present: they
  // multiply the base colour (glTF) or the diffuse and ambient terms (Glint's materials).
  FrameVector<Vec4> colors;
  FrameVector<uint32_t> indices;  // three per triangle
  Bounds3 bounds;

  size_t triangleCount() const { return indices.size() / 3; }
};

// One placement of a mesh: instancing draws the same Mesh several times without copying it.
struct Instance {
  std::string name;
  uint32_t mesh = 0;
  uint32_t material = 0;
  DMat4 worldFromObject{1.0};
};

struct RenderSettings {
  int maxDepth = 4;             // reflection bounces traced at most
  bool rayTracedPrimary = false;  // primary visibility by rays instead of the rasterizer (cross-check)
  bool reference = false;       // every technique replaced by its ray-traced counterpart (--reference)
  int supersample = 1;          // N×N samples per pixel on a regular grid, box-filtered (references)
  int msaa = 1;                 // multisampling: 1, 2, 4 or 8 samples per pixel at the standard positions
};

// A scene's default sweep for `glint compare`: each key path with the values (JSON text, as
// a -D value) it takes.
// The most variants one compare runs (the product of its lists is counted before it is built).
constexpr uint64_t kMaxSweepVariants = 10000;

// One part of a sweep: the cartesian product of `vary` (a variant per combination; one variant
// when empty), each with the overrides `set` under it. A named variant is a group with `set`
// only; the block's plain "vary" is a group without a name.
struct SweepGroup {
  std::string name;
  std::vector<std::pair<std::string, std::string>> set;
  std::vector<std::pair<std::string, std::vector<std::string>>> vary;
};

struct CompareSettings {
  std::vector<SweepGroup> groups;  // the sweep: "vary", then "variants", then "groups", in order
  int repeat = 3;
  double threshold = 0.05;
  // -D overrides applied to the reference render on top of --reference, e.g. a supersampled
  // reference for texture filters: {"render.supersample": 16}.
  std::vector<std::pair<std::string, std::string>> referenceOverrides;
};

struct Scene {
  std::string sourceFile;  // the scene file, for metadata and messages
  RenderSettings render;
  CompareSettings compare;
  Camera camera;
  FilmSettings film;
  std::vector<Material> materials;
  std::vector<Texture> textures;  // those a material binds (others are not loaded)
  // The environment at infinity: what the background and every escaping ray see (rays and
  // environment-mapped reflections alike). No image: the film's background colour.
  EnvironmentMap environment;
  std::vector<Light> lights;
  Fog fog;
  std::vector<std::shared_ptr<const Mesh>> meshes;
  std::vector<Instance> instances;
  Warnings warnings;
  // What loading holds in memory (decoded images, meshes, instances: what the load's MemoryBudget
  // was charged), part of the render's memory estimate.
  uint64_t loadedBytes = 0;
  // Every file the scene was read from (the scene file, models and the buffers and images they
  // name, textures, the environment): no output may be written over one of them.
  std::vector<FileIdentity> inputFiles;

  size_t triangleCount() const {
    size_t n = 0;
    for (const auto& i : instances) n += meshes[i.mesh]->triangleCount();
    return n;
  }
};

}  // namespace glint
