#include "raster/rasterizer.h"

namespace glint {

uint64_t rasterizeTile(const TriangleBins& bins, int tile, const PassState& state, VisibilityTarget& target) {
  const TileRect rect = tileRect(bins.grid, tile);
  uint64_t passed = 0;
  float* depth = target.depth.data();
  uint32_t* ids = target.id.data();
  const size_t stride = static_cast<size_t>(target.width);
  for (uint32_t c = 0; c < bins.chunks.size(); ++c) {
    const TriangleChunk& chunk = bins.chunks[c];
    for (uint32_t local : chunk.bins[tile]) {
      const uint32_t id = (c << kChunkShift) | local;
      const SetupTriangle& t = chunk.triangles[local];
      rasterizeTriangle(t, rect, [&](int px, int py, float d) {
        size_t i = static_cast<size_t>(py) * stride + static_cast<size_t>(px);
        // Strictly greater: of two equal depths the earlier triangle stays (deterministic).
        if (state.depthTest == DepthTest::Greater && !(d > depth[i])) return;
        if (state.depthWrite) depth[i] = d;
        ids[i] = id;
        ++passed;
      });
    }
  }
  return passed;
}

}  // namespace glint
