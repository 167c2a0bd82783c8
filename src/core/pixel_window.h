// A window of a frame's pixels, half-open like pbrt's pixel bounds: x0 ≤ x < x1, y0 ≤ y < y1.
// `glint render --crop` renders and writes only these pixels, bit for bit the same as the full
// frame's (R14 splits big frames with it). The empty window (the default) means the whole frame.
#pragma once
#include <algorithm>

namespace glint {

struct PixelWindow {
  int x0 = 0, x1 = 0, y0 = 0, y1 = 0;

  bool whole() const { return x1 <= x0 || y1 <= y0; }
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  // Does it share a pixel with [ax0, ax1) × [ay0, ay1)? The whole frame shares every pixel.
  bool overlaps(int ax0, int ay0, int ax1, int ay1) const { return whole() || (ax0 < x1 && x0 < ax1 && ay0 < y1 && y0 < ay1); }
  // This window in a frame `factor` times larger on each side (a supersampled render's).
  PixelWindow scaled(int factor) const { return {x0 * factor, x1 * factor, y0 * factor, y1 * factor}; }
  // The window, or the whole w×h frame when it is whole().
  PixelWindow within(int w, int h) const { return whole() ? PixelWindow{0, w, 0, h} : *this; }
};

}  // namespace glint
