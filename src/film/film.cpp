#include "film/film.h"

namespace glint {
Film::Film(const FilmSettings& s) : width(s.width), height(s.height) {
  size_t n = static_cast<size_t>(width) * height;
  color.resize(n);
  if (s.depthAov) depth.resize(n);
  if (s.normalAov) normal.resize(n);
  if (s.alpha) alpha.resize(n);
}
}  // namespace glint
