#include "compare/worst_region.h"

#include <algorithm>
#include <cmath>

namespace glint {

int worstRegionSize(int width, int height) {
  const int shorter = std::min(width, height);
  return std::min(shorter, std::clamp(shorter / 5, 8, 64));
}

ErrorRegion worstRegion(const std::vector<float>& map, int width, int height, int size) {
  ErrorRegion best;
  size = std::min({size, width, height});
  if (size <= 0 || map.size() < size_t(width) * size_t(height)) return best;
  // sat[(y)(w+1)+x]: the sum over [0,x)×[0,y).
  const size_t stride = size_t(width) + 1;
  std::vector<double> sat(stride * (size_t(height) + 1), 0.0);
  for (int y = 0; y < height; ++y) {
    double row = 0;
    for (int x = 0; x < width; ++x) {
      const float v = map[size_t(y) * width + x];
      row += std::isfinite(v) ? double(v) : 1.0;
      sat[(y + 1) * stride + x + 1] = sat[y * stride + x + 1] + row;
    }
  }
  double bestSum = -1;
  for (int y = 0; y + size <= height; ++y)
    for (int x = 0; x + size <= width; ++x) {
      const double s = sat[(y + size) * stride + x + size] - sat[y * stride + x + size] - sat[(y + size) * stride + x] + sat[y * stride + x];
      if (s > bestSum) {
        bestSum = s;
        best = {x, y, size, 0.0};
      }
    }
  best.meanError = bestSum / (double(size) * size);  // size > 0 here
  return best;
}

}  // namespace glint
