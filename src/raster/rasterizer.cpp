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
    for (uint32_t local : chunk.bin(tile)) {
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

namespace {
uint32_t applyStencilOp(StencilOp op, uint32_t value, uint32_t ref, uint32_t mask) {
  switch (op) {
    case StencilOp::Keep: return value;
    case StencilOp::Zero: return 0;
    case StencilOp::Replace: return ref & mask;
    case StencilOp::Increment: return (value + 1) & mask;  // INCR_WRAP
    case StencilOp::Decrement: return (value - 1) & mask;  // DECR_WRAP (unsigned wrap, then masked)
  }
  return value;
}
}  // namespace

uint64_t stencilTile(const TriangleBins& bins, int tile, const PassState& state, const float* depth, uint32_t* stencil) {
  const TileRect rect = tileRect(bins.grid, tile);
  const StencilState& st = state.stencil;
  const uint32_t mask = st.bits >= 32 ? 0xffffffffu : (1u << st.bits) - 1u;
  const uint32_t ref = st.ref & mask;
  uint64_t fragments = 0;
  for (uint32_t c = 0; c < bins.chunks.size(); ++c) {
    const TriangleChunk& chunk = bins.chunks[c];
    for (uint32_t local : chunk.bin(tile)) {
      const SetupTriangle& t = chunk.triangles[local];
      const StencilFaceOps& ops = t.backFacing ? st.back : st.front;
      rasterizeTriangle(t, rect, [&](int px, int py, float d) {
        const size_t i = size_t(py - rect.y0) * TileGrid::kTileSize + size_t(px - rect.x0);
        ++fragments;
        uint32_t& s = stencil[i];
        const bool stencilPass = st.test == StencilTest::Always || ((s & mask) == ref) == (st.test == StencilTest::Equal);
        if (!stencilPass) { s = applyStencilOp(ops.sfail, s, ref, mask); return; }
        // The same strict test as the visibility pass: a tie fails, so a volume face that
        // coincides with the visible surface (the same triangle) counts as behind it.
        const bool depthPass = state.depthTest == DepthTest::Always || d > depth[i];
        s = applyStencilOp(depthPass ? ops.zpass : ops.zfail, s, ref, mask);
      });
    }
  }
  return fragments;
}

}  // namespace glint
