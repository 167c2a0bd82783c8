// Where a variant is worst: the square window of the per-pixel error map with the largest mean,
// so that the report can show each variant's worst region beside the reference's.
#pragma once
#include <vector>

namespace glint {

struct ErrorRegion {
  int x = 0, y = 0, size = 0;  // the window's top-left pixel and side
  double meanError = 0;        // the map's mean over it
};

// The window's side for a w×h image: a fifth of the shorter side, within [8, 64] pixels and never
// larger than the image.
int worstRegionSize(int width, int height);

// Every window position is tried (summed-area table in double, so O(w·h) whatever the side); a
// tie keeps the first in row-major order, so the choice is deterministic. Non-finite map values
// count as 1, the largest FLIP error. An empty map gives a zero-sized region.
ErrorRegion worstRegion(const std::vector<float>& map, int width, int height, int size);

}  // namespace glint
