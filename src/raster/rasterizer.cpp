#include "raster/rasterizer.h"

namespace glint {

uint64_t rasterizeTile(const TriangleBins& bins, int tile, const PassState& state, TileTarget& target) {
  const TileRect rect = tileRect(bins.grid, tile);
  target.clear(rect);
  uint64_t passed = 0;
  float* depth = target.depth;
  uint32_t* ids = target.id;
  for (uint32_t c = 0; c < bins.chunks.size(); ++c) {
    const TriangleChunk& chunk = bins.chunks[c];
    for (uint32_t local : chunk.bins[tile]) {
      const uint32_t id = (c << kChunkShift) | local;
      const SetupTriangle& t = chunk.triangles[local];
      rasterizeTriangle(t, rect, [&](int px, int py, float d) {
        size_t i = target.index(px, py);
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
