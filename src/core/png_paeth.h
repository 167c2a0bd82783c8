// PNG's Paeth predictor (PNG specification, filter type 4), shared by the PNG writer's filters
// (film/png_writer) and the PNG rows' unfiltering (texture/png_rows).
#pragma once
#include <cstdint>

namespace glint {

// The predictor of the byte with a to its left, b above and c above-left, with selects instead of
// branches so that loops over a row vectorise. In 16 bits: a, b, c ≤ 255, so p lies in
// [−255, 510] and each distance in [0, 765], and 16-bit lanes are twice as many as int's.
inline int16_t paeth(int16_t a, int16_t b, int16_t c) {
  const int16_t p = int16_t(a + b - c);
  const int16_t pa = p > a ? int16_t(p - a) : int16_t(a - p), pb = p > b ? int16_t(p - b) : int16_t(b - p),
                pc = p > c ? int16_t(p - c) : int16_t(c - p);
  return ((pa <= pb) & (pa <= pc)) ? a : pb <= pc ? b : c;
}

}  // namespace glint
