#include "raster/rasterizer.h"

#include "raster/sample_pattern.h"

namespace glint {

Vec3 originalBarycentrics(const TriangleBins& bins, uint32_t id, const SetupTriangle& t, int px, int py, SampleOffset sample) {
  // λ_i ∝ the edge function of the edge opposite vertex i at the pixel centre (exact integers),
  // times 1/w_i for perspective; then through the setup vertices' own barycentrics when clipped.
  const int64_t sx = sampleCoord(px, sample.x), sy = sampleCoord(py, sample.y);
  auto edge = [&](int a, int b) { return double(int64_t(t.x[b]) - t.x[a]) * double(sy - t.y[a]) - double(int64_t(t.y[b]) - t.y[a]) * double(sx - t.x[a]); };
  double q0 = std::max(0.0, edge(1, 2)) * t.invW[0], q1 = std::max(0.0, edge(2, 0)) * t.invW[1], q2 = std::max(0.0, edge(0, 1)) * t.invW[2];
  const double sum = q0 + q1 + q2;
  if (!(sum > 0.0)) q0 = q1 = q2 = 1.0 / 3.0;  // a pixel on all three edges at once: a degenerate sliver
  else { q0 /= sum; q1 /= sum; q2 /= sum; }
  const Vec3 q(static_cast<float>(q0), static_cast<float>(q1), static_cast<float>(q2));
  if (t.clip == kNotClipped) {
    Vec3 b(0.0f);
    for (int i = 0; i < 3; ++i) b[t.corner[i]] += q[i];
    return b;
  }
  const ClipRecord& r = bins.clipRecord(id, t.clip);
  return q.x * r.bary[0] + q.y * r.bary[1] + q.z * r.bary[2];
}

uint64_t rasterizeTile(const TriangleBins& bins, int tile, const PassState& state, TileTarget& target, const std::vector<DrawItem>* draws, SampleOffset sample) {
  const TileRect rect = tileRect(bins.grid, tile);
  target.clear(rect);
  uint64_t passed = 0;
  float* depth = target.depth;
  uint32_t* ids = target.id;
  // The visibility pass's usual state writes a row's fragments at once (raster/depth_span).
  const bool spans = state.depthTest == DepthTest::Greater && state.depthWrite;
  for (uint32_t c = 0; c < bins.chunks.size(); ++c) {
    const TriangleChunk& chunk = bins.chunks[c];
    for (uint32_t local : chunk.bin(tile)) {
      const uint32_t id = (c << kChunkShift) | local;
      const SetupTriangle& t = chunk.triangles[local];
      const AlphaMask* mask = draws ? (*draws)[t.draw].alphaMask : nullptr;
      auto write = [&](int px, int py, float d) {
        size_t i = target.index(px, py);
        // Strictly greater: of two equal depths the earlier triangle stays (deterministic).
        if (state.depthTest == DepthTest::Greater && !(d > depth[i])) return;
        if (state.depthWrite) depth[i] = d;
        ids[i] = id;
        ++passed;
      };
      if (spans && !mask) {
        const TriangleCoverage cov = TriangleCoverage::make(t, rect, sample);
        coverageRows(cov, [&](int64_t py, int64_t lo, int64_t hi, float rowDepth) {
          const size_t i = target.index(int(lo), int(py));
          if (lo < hi) passed += writeDepthSpan(depth + i, ids + i, int(hi - lo + 1), rowDepth, cov.depth.ddx, id);
          else write(int(lo), int(py), rowDepth);  // one pixel, most rows of a fine mesh: not worth a vector
        });
        continue;
      }
      if (!mask) rasterizeTriangle(t, rect, write, sample);
      else  // the alpha test before the depth test: a cut-out fragment leaves what is behind it
        rasterizeTriangle(
            t, rect, [&](int px, int py, float d) {
              if (mask->keeps(t.primitive, originalBarycentrics(bins, id, t, px, py, sample))) write(px, py, d);
            },
            sample);
    }
  }
  return passed;
}

uint64_t rasterizeTileSamples(const TriangleBins& bins, int tile, const PassState& state, TileTarget* const* targets, const SamplePattern& pattern,
                              const std::vector<DrawItem>* draws) {
  const TileRect rect = tileRect(bins.grid, tile);
  for (int s = 0; s < pattern.count; ++s) targets[s]->clear(rect);
  const int32_t lo = pattern.minOffset(), hi = pattern.maxOffset();
  uint64_t passed = 0;
  for (uint32_t c = 0; c < bins.chunks.size(); ++c) {
    const TriangleChunk& chunk = bins.chunks[c];
    for (uint32_t local : chunk.bin(tile)) {
      const uint32_t id = (c << kChunkShift) | local;
      const SetupTriangle& t = chunk.triangles[local];
      TriangleCoverage cov;
      cov.minX = std::min({t.x[0], t.x[1], t.x[2]}), cov.maxX = std::max({t.x[0], t.x[1], t.x[2]});
      cov.minY = std::min({t.y[0], t.y[1], t.y[2]}), cov.maxY = std::max({t.y[0], t.y[1], t.y[2]});
      // No sample of the tile's pixels inside the box: nothing to set up.
      if (ceilDiv(cov.minX - hi, kSubpixelOne) > rect.x1 - 1 || floorDiv(cov.maxX - lo, kSubpixelOne) < rect.x0 ||
          ceilDiv(cov.minY - hi, kSubpixelOne) > rect.y1 - 1 || floorDiv(cov.maxY - lo, kSubpixelOne) < rect.y0)
        continue;
      cov.setUp(t);
      const AlphaMask* mask = draws ? (*draws)[t.draw].alphaMask : nullptr;
      for (int s = 0; s < pattern.count; ++s) {
        cov.setSample(pattern.at[size_t(s)], rect);
        if (cov.empty()) continue;
        float* depth = targets[s]->depth;
        uint32_t* ids = targets[s]->id;
        auto write = [&](int px, int py, float d) {
          const size_t i = size_t(py - rect.y0) * TileGrid::kTileSize + size_t(px - rect.x0);
          if (state.depthTest == DepthTest::Greater && !(d > depth[i])) return;  // rasterizeTile's rule
          if (state.depthWrite) depth[i] = d;
          ids[i] = id;
          ++passed;
        };
        if (!mask) rasterizeCoverage(cov, write);
        else
          rasterizeCoverage(cov, [&](int px, int py, float d) {
            if (mask->keeps(t.primitive, originalBarycentrics(bins, id, t, px, py, pattern.at[size_t(s)]))) write(px, py, d);
          });
      }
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

uint64_t stencilTile(const TriangleBins& bins, int tile, const PassState& state, const float* depth, uint32_t* stencil, SampleOffset sample) {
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
      }, sample);
    }
  }
  return fragments;
}

}  // namespace glint
