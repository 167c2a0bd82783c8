#include "raster/depth_span.h"

#include "core/lanes.h"

namespace glint {

// Whole vectors of kDepthSpanLanes: a span of a dense mesh is a few pixels, and a remainder loop
// would write them lane by lane. The padding lanes keep what they held (pick), so they may be
// pixels of the next row or TileTarget's padding.
GLINT_LANE_CLONES uint32_t writeDepthSpan(float* __restrict depth, uint32_t* __restrict ids, int n, float rowDepth, float ddx, uint32_t id) {
  const int m = (n + kDepthSpanLanes - 1) & ~(kDepthSpanLanes - 1);
  uint32_t passed = 0;
  for (int k = 0; k < m; ++k) {
    const float d = rowDepth + ddx * float(k);
    const bool pass = (k < n) & (d > depth[k]);
    depth[k] = pick(pass, d, depth[k]);
    ids[k] = pick(pass, id, ids[k]);
    passed += uint32_t(pass);
  }
  return passed;
}

}  // namespace glint
