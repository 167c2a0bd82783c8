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

Film::Film(const FilmSettings& s, const std::vector<Light>& lights) : width(s.width), height(s.height) {
  size_t n = static_cast<size_t>(width) * height;
  color.resize(n);
  if (s.depthAov) depth.resize(n);
  if (s.normalAov) normal.resize(n);
  if (s.alpha) alpha.resize(n);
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

bool Film::matches(const FilmSettings& s, const std::vector<Light>& lights) const {
  const size_t n = static_cast<size_t>(s.width) * s.height;
  auto sized = [n](size_t have, bool on) { return have == (on ? n : 0); };
  return width == s.width && height == s.height && sized(depth.size(), s.depthAov) && sized(normal.size(), s.normalAov) &&
         sized(alpha.size(), s.alpha) && sized(position.size(), s.positionAov) && sized(uv.size(), s.uvAov) && sized(albedo.size(), s.albedoAov) &&
         sized(instanceId.size(), s.instanceIdAov) && sized(materialId.size(), s.materialIdAov) &&
         visibility.size() == (s.visibilityAov ? lights.size() : 0) && (visibility.empty() || visibilityNames == visibilityChannelNames(lights)) &&
         std::all_of(visibility.begin(), visibility.end(), [&](const auto& v) { return v.empty() || v.size() == n; });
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
