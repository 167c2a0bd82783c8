#include "film/film.h"

#include <algorithm>
#include <cstring>
#include <string>

namespace glint {
void fillVec3(Vec3* dst, size_t n, const Vec3 value) {
  float eight[24];
  for (int k = 0; k < 8; ++k) { eight[3 * k] = value.x; eight[3 * k + 1] = value.y; eight[3 * k + 2] = value.z; }
  size_t i = 0;
  for (; i + 8 <= n; i += 8) std::memcpy(static_cast<void*>(dst + i), eight, sizeof eight);
  for (; i < n; ++i) dst[i] = value;
}

Film::Film(const FilmSettings& s, const std::vector<Light>& lights, FilmPrecision p) : width(s.width), height(s.height) {
  size_t n = static_cast<size_t>(width) * height;
  const bool half = p == FilmPrecision::Half;
  if (half) colorHalf.resize(3 * n);
  else color.resize(n);
  if (s.depthAov) depth.resize(n);
  if (s.normalAov) normal.resize(n);
  if (s.alpha && half) alphaHalf.resize(n);
  else if (s.alpha) alpha.resize(n);
  if (s.positionAov) position.resize(n);
  if (s.uvAov) uv.resize(n);
  if (s.albedoAov) albedo.resize(n);
  if (s.instanceIdAov) instanceId.resize(n);
  if (s.materialIdAov) materialId.resize(n);
  if (s.visibilityAov && !lights.empty()) {
    visibilityNames = visibilityChannelNames(lights);
    visibility.resize(lights.size());
    for (size_t l = 0; l < lights.size(); ++l)
      if (lights[l].type != LightType::Ambient) visibility[l].resize(n);
  }
}

std::vector<std::string> visibilityChannelNames(const std::vector<Light>& lights) {
  std::vector<std::string> names;
  for (size_t l = 0; l < lights.size(); ++l) {
    // Channel names must differ (glTF lights may share a name): a repeated one gets its index.
    // (Appended piece by piece: GCC 12's false -Wrestrict, bug 105329, on "literal" + std::string.)
    std::string name = lights[l].name;
    if (name.empty()) name.append("light").append(std::to_string(l));
    if (std::find(names.begin(), names.end(), name) != names.end()) name.append("#").append(std::to_string(l));
    names.push_back(name);
  }
  return names;
}

bool Film::matches(const FilmSettings& s, const std::vector<Light>& lights, FilmPrecision p) const {
  const size_t n = static_cast<size_t>(s.width) * s.height;
  auto sized = [n](size_t have, bool on) { return have == (on ? n : 0); };
  const bool half = p == FilmPrecision::Half;
  return width == s.width && height == s.height && color.size() == (half ? 0 : n) && colorHalf.size() == (half ? 3 * n : 0) &&
         sized(depth.size(), s.depthAov) && sized(normal.size(), s.normalAov) && sized(alpha.size(), s.alpha && !half) &&
         sized(alphaHalf.size(), s.alpha && half) && sized(position.size(), s.positionAov) && sized(uv.size(), s.uvAov) && sized(albedo.size(), s.albedoAov) &&
         sized(instanceId.size(), s.instanceIdAov) && sized(materialId.size(), s.materialIdAov) &&
         visibility.size() == (s.visibilityAov ? lights.size() : 0) && (visibility.empty() || visibilityNames == visibilityChannelNames(lights)) &&
         std::all_of(visibility.begin(), visibility.end(), [&](const auto& v) { return v.empty() || v.size() == n; });
}

void Film::fillColor(size_t first, size_t n, const Rgb& c) {
  if (colorHalf.empty()) return fillVec3(color.data() + first, n, c);
  // Eight pixels' 48 bytes at a time, as fillVec3.
  const uint16_t h[3] = {halfSample(c.x), halfSample(c.y), halfSample(c.z)};
  uint16_t eight[24];
  for (int k = 0; k < 24; ++k) eight[k] = h[k % 3];
  uint16_t* dst = colorHalf.data() + 3 * first;
  size_t i = 0;
  for (; i + 8 <= n; i += 8) std::memcpy(dst + 3 * i, eight, sizeof eight);
  for (; i < n; ++i) std::memcpy(dst + 3 * i, h, sizeof h);
}

void Film::fillAlpha(size_t first, size_t n, float a) {
  if (!alpha.empty()) std::fill_n(alpha.begin() + ptrdiff_t(first), n, a);
  else if (!alphaHalf.empty()) std::fill_n(alphaHalf.begin() + ptrdiff_t(first), n, halfSample(a));
}

void Film::setColors(const size_t* pixel, int count, const float* r, const float* g, const float* b) {
  if (colorHalf.empty()) {
    for (int k = 0; k < count; ++k) color[pixel[k]] = Rgb(r[k], g[k], b[k]);
    return;
  }
  // The lanes converted together (F16C where the CPU has it), then scattered.
  constexpr int kMax = 64;
  uint16_t h[3][kMax];
  for (int k0 = 0; k0 < count; k0 += kMax) {
    const int n = std::min(kMax, count - k0);
    halfSamples(r + k0, h[0], size_t(n));
    halfSamples(g + k0, h[1], size_t(n));
    halfSamples(b + k0, h[2], size_t(n));
    for (int k = 0; k < n; ++k) {
      uint16_t* d = &colorHalf[3 * pixel[k0 + k]];
      d[0] = h[0][k], d[1] = h[1][k], d[2] = h[2][k];
    }
  }
}

void Film::colorFloats(size_t first, size_t n, float* out) const {
  if (colorHalf.empty()) {
    std::memcpy(out, &color[first], sizeof(Rgb) * n);  // a run of pixels is contiguous
    return;
  }
  const uint16_t* h = colorHalf.data() + 3 * first;
  for (size_t k = 0; k < 3 * n; ++k) out[k] = halfToFloat(h[k]);
}

Rgb Film::colorAt(size_t i) const {
  if (colorHalf.empty()) return color[i];
  const uint16_t* h = &colorHalf[3 * i];
  return Rgb(halfToFloat(h[0]), halfToFloat(h[1]), halfToFloat(h[2]));
}

void Film::clearSurfaceAovs(size_t first, size_t count) {
  const auto at = [first](auto& v) { return v.begin() + ptrdiff_t(first); };
  if (!position.empty()) fillVec3(position.data() + first, count, Vec3(0.0f));
  if (!uv.empty()) std::fill_n(at(uv), count, Vec2(0.0f));
  if (!albedo.empty()) fillVec3(albedo.data() + first, count, Rgb(0.0f));
  if (!instanceId.empty()) std::fill_n(at(instanceId), count, 0u);
  if (!materialId.empty()) std::fill_n(at(materialId), count, 0u);
  clearVisibility(first, count);
}

void Film::clearVisibility(size_t first, size_t count) {
  for (auto& v : visibility)
    if (!v.empty()) std::fill_n(v.begin() + ptrdiff_t(first), count, 0.0f);
}
}  // namespace glint
