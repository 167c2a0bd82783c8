// The film: linear RGB radiance per pixel plus the AOVs a scene asked for.
#pragma once
#include <string>
#include <vector>

#include "core/large_buffer.h"
#include "core/math.h"
#include "film/film_precision.h"
#include "film/half_samples.h"
#include "scene/scene.h"

namespace glint {

// What the surface AOVs record of a visible point (shading/surface_aovs computes them).
struct SurfaceAovs {
  Vec3 position{0.0f};  // world space
  Vec2 uv{0.0f};
  Rgb albedo{0.0f};
  uint32_t instanceId = 0, materialId = 0;  // 1 + index; 0: no surface
};

// dst[0..n) = value. std::fill_n of a 12-byte vector is a scalar loop that reloads the value
// every element (the destination might alias it); this stores eight at a time, 96 bytes, three
// whole vectors. For the film's colour and vector planes: a row of background, a cleared AOV.
void fillVec3(Vec3* dst, size_t n, Vec3 value);

struct Film {
  int width = 0, height = 0;
  // Every pixel is written by the shade pass (background included); storage starts uninitialised.
  // Colour and coverage are written through setColor/setAlpha (and the fills), which store them in
  // the film's precision: `color` and `alpha` for Float, `colorHalf` (R, G, B) and `alphaHalf`
  // for Half; the other pair is empty.
  FrameVector<Rgb> color;
  FrameVector<uint16_t> colorHalf;
  FrameVector<float> depth;    // empty unless the depth AOV is on
  FrameVector<Vec3> normal;    // empty unless the normal AOV is on
  FrameVector<float> alpha;    // coverage; empty when film.alpha is off
  FrameVector<uint16_t> alphaHalf;
  // The surface AOVs, each empty unless asked for.
  FrameVector<Vec3> position;
  FrameVector<Vec2> uv;
  FrameVector<Rgb> albedo;
  FrameVector<uint32_t> instanceId, materialId;
  // The visibility AOV, per light (Scene::lights index): empty planes for ambient lights, and no
  // planes at all when the AOV is off. Channel V.<visibilityNames[i]>.
  std::vector<FrameVector<float>> visibility;
  std::vector<std::string> visibilityNames;
  uint64_t nonFiniteRepaired = 0;  // pixels whose shading produced NaN/Inf, written as 0

  Film() = default;
  // `lights` sizes the visibility AOV (when s.visibilityAov).
  explicit Film(const FilmSettings& s, const std::vector<Light>& lights = {}, FilmPrecision p = FilmPrecision::Float);
  size_t index(int x, int y) const { return static_cast<size_t>(y) * width + x; }
  // Whether this film has the size, channels and precision asked for (a reused film is reallocated if not).
  bool matches(const FilmSettings& s, const std::vector<Light>& lights = {}, FilmPrecision p = FilmPrecision::Float) const;

  // Which pair of planes the film has (a film has at least one pixel).
  FilmPrecision precision() const { return colorHalf.empty() ? FilmPrecision::Float : FilmPrecision::Half; }
  bool hasAlpha() const { return !alpha.empty() || !alphaHalf.empty(); }
  void setColor(size_t i, const Rgb& c) {
    if (colorHalf.empty()) {
      color[i] = c;
      return;
    }
    uint16_t* h = &colorHalf[3 * i];
    h[0] = halfSample(c.x), h[1] = halfSample(c.y), h[2] = halfSample(c.z);
  }
  void setAlpha(size_t i, float a) {
    if (!alpha.empty()) alpha[i] = a;
    else if (!alphaHalf.empty()) alphaHalf[i] = halfSample(a);
  }
  // Pixels [first, first + n) all `c` (all `a`; nothing without coverage).
  void fillColor(size_t first, size_t n, const Rgb& c);
  void fillAlpha(size_t first, size_t n, float a);
  // `count` pixels' colours, pixel[k]'s from r[k], g[k], b[k] (a shading batch's lanes).
  void setColors(const size_t* pixel, int count, const float* r, const float* g, const float* b);
  // The colour of pixels [first, first + n) as floats, RGB interleaved (a half film's decoded exactly).
  void colorFloats(size_t first, size_t n, float* out) const;
  Rgb colorAt(size_t i) const;
  float alphaAt(size_t i) const { return !alpha.empty() ? alpha[i] : halfToFloat(alphaHalf[i]); }
  bool hasVisibility() const { return !visibility.empty(); }
  bool hasSurfaceAovs() const { return !position.empty() || !uv.empty() || !albedo.empty() || !instanceId.empty() || !materialId.empty(); }
  void writeSurfaceAovs(size_t i, const SurfaceAovs& a) {
    if (!position.empty()) position[i] = a.position;
    if (!uv.empty()) uv[i] = a.uv;
    if (!albedo.empty()) albedo[i] = a.albedo;
    if (!instanceId.empty()) instanceId[i] = a.instanceId;
    if (!materialId.empty()) materialId[i] = a.materialId;
  }
  // Pixels [first, first + count) see no surface (the visibility AOV included).
  void clearSurfaceAovs(size_t first, size_t count);
  void clearVisibility(size_t first, size_t count);
};

// The visibility AOV's channel names, V.<name> per light (an ambient light's is unused): the
// light's name, "light<i>" without one, with "#<i>" appended to a repeated one.
std::vector<std::string> visibilityChannelNames(const std::vector<Light>& lights);

}  // namespace glint
