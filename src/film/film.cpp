#include "film/film.h"

namespace glint {
Film::Film(const FilmSettings& s) : width(s.width), height(s.height) {
  size_t n = static_cast<size_t>(width) * height;
  color.assign(n, s.background);
  if (s.depthAov) depth.assign(n, 0.0f);
  if (s.normalAov) normal.assign(n, Vec3(0.0f));
}
}  // namespace glint
