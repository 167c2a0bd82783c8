// The visibility pass's fragment writes for one row of a triangle, as one lane loop: the depth
// test (Greater: strictly nearer in reversed-Z), the depth write and the triangle id, for the
// row's covered columns at once instead of a test and a branch per pixel.
#pragma once
#include <cstdint>

namespace glint {

// Lanes a span is processed in: `depth` and `ids` must hold writeDepthSpan's n rounded up to a
// multiple of this (TileTarget pads its arrays by it). The lanes past n are read and written
// back unchanged.
constexpr int kDepthSpanLanes = 8;

// For k < n: d_k = rowDepth + ddx · k (rasterizeCoverage's depth of column lo + k, bit for bit);
// where d_k > depth[k], depth[k] = d_k and ids[k] = id. Returns the number of such k. A NaN
// depth fails the test, as rasterizeTile's per-pixel `!(d > depth)` does.
uint32_t writeDepthSpan(float* depth, uint32_t* ids, int n, float rowDepth, float ddx, uint32_t id);

}  // namespace glint
