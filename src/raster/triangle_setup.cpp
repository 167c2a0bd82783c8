#include "raster/triangle_setup.h"

#include <tbb/parallel_for.h>

#include "core/lanes.h"
#include "raster/fixed_point.h"

namespace glint {

size_t TriangleBins::triangleCount() const {
  size_t n = 0;
  for (const auto& c : chunks) n += c.triangles.size();
  return n;
}

namespace {

struct Projector {
  double halfW, halfH;
  // Snap an NDC point to fixed-point screen coordinates (y down). Callers guarantee the
  // result fits: inside the guard band |x|, |y| < 2^19 pixels.
  void snap(double ndcX, double ndcY, int32_t& x, int32_t& y) const {
    x = static_cast<int32_t>(roundHalfAway((ndcX + 1.0) * halfW * kSubpixelOne));
    y = static_cast<int32_t>(roundHalfAway((1.0 - ndcY) * halfH * kSubpixelOne));
  }
};

// The vertex stage for `n` vertices of one draw: the clip-space position c = m·(p, w), the
// out-codes and, where no clipping is needed, the snapped screen position, depth and 1/w. The
// same operations in the same order as glm's m * Vec4 one vertex at a time (a test compares the
// bits), as lane loops over blocks: GCC vectorises them, where the one-vertex code was half of
// set-up's vertex work.
constexpr int kVertexBlock = 64;
GLINT_LANE_CLONES void vertexStage(const Mat4& m, const Vec3* positions, const float* vertexW, size_t n, const ClipPlanes& planes,
                                   uint32_t frustumMask, const Projector& proj, ScreenVertex* out) {
  const float m00 = m[0][0], m01 = m[0][1], m02 = m[0][2], m03 = m[0][3], m10 = m[1][0], m11 = m[1][1], m12 = m[1][2], m13 = m[1][3];
  const float m20 = m[2][0], m21 = m[2][1], m22 = m[2][2], m23 = m[2][3], m30 = m[3][0], m31 = m[3][1], m32 = m[3][2], m33 = m[3][3];
  const float gx = static_cast<float>(planes.guardX), gy = static_cast<float>(planes.guardY);
  const bool farClip = planes.far;
  for (size_t b = 0; b < n; b += kVertexBlock) {
    const int count = static_cast<int>(std::min<size_t>(kVertexBlock, n - b));
    float px[kVertexBlock], py[kVertexBlock], pz[kVertexBlock], pw[kVertexBlock];
    for (int k = 0; k < count; ++k) {
      px[k] = positions[b + size_t(k)].x;
      py[k] = positions[b + size_t(k)].y;
      pz[k] = positions[b + size_t(k)].z;
      pw[k] = vertexW ? vertexW[b + size_t(k)] : 1.0f;
    }
    float cx[kVertexBlock], cy[kVertexBlock], cz[kVertexBlock], cw[kVertexBlock];
    uint32_t clip[kVertexBlock], frustum[kVertexBlock];
    for (int k = 0; k < count; ++k) {
      // glm: (m[0]·x + m[1]·y) + (m[2]·z + m[3]·w), column by column.
      const float x = px[k], y = py[k], z = pz[k], w = pw[k];
      const float X = (m00 * x + m10 * y) + (m20 * z + m30 * w), Y = (m01 * x + m11 * y) + (m21 * z + m31 * w);
      const float Z = (m02 * x + m12 * y) + (m22 * z + m32 * w), W = (m03 * x + m13 * y) + (m23 * z + m33 * w);
      cx[k] = X; cy[k] = Y; cz[k] = Z; cw[k] = W;
      clip[k] = clipOutcode(X, Y, Z, W, gx, gy, farClip);
      frustum[k] = frustumOutcode(X, Y, Z, W) & frustumMask;
    }
    int32_t ix[kVertexBlock], iy[kVertexBlock];
    float depth[kVertexBlock], invW[kVertexBlock];
    for (int k = 0; k < count; ++k) {
      // Only vertices that need no clipping are projected (w > 0, inside the guard band); the
      // others get zeros, and are snapped from NDC 0 so that no ∞ or NaN is converted to an integer.
      const bool project = clip[k] == 0;
      const double iw = pick(project, 1.0 / static_cast<double>(pick(project, cw[k], 1.0f)), 0.0);
      const double nx = pick(project, static_cast<double>(cx[k]) * iw, 0.0), ny = pick(project, static_cast<double>(cy[k]) * iw, 0.0);
      int32_t x, y;
      proj.snap(nx, ny, x, y);
      const int32_t keep = -int32_t(project);  // all ones, or zero: a select GCC vectorises
      ix[k] = x & keep;
      iy[k] = y & keep;
      depth[k] = pick(project, static_cast<float>(static_cast<double>(cz[k]) * iw), 0.0f);
      invW[k] = static_cast<float>(iw);
    }
    for (int k = 0; k < count; ++k) out[b + size_t(k)] = ScreenVertex{ix[k], iy[k], depth[k], invW[k], clip[k], frustum[k]};
  }
}

// Guard band: ±2^18 pixels around the viewport keeps fixed-point products within int64.
ClipPlanes guardBand(const Viewport& vp) {
  ClipPlanes p;
  p.guardX = std::max(1.0, 262144.0 / vp.width);
  p.guardY = std::max(1.0, 262144.0 / vp.height);
  return p;
}

struct ChunkWriter {
  using TileSpan = TriangleChunk::TileSpan;
  TriangleChunk& chunk;
  const TileGrid& grid;
  const Viewport& vp;
  SetupCounters& counters;
  uint64_t culledBack = 0, degenerate = 0, setupCount = 0;

  // Counting sort of the chunk's triangles into tiles, keeping their order within each tile.
  void bin() {
    std::vector<uint32_t>& start = chunk.binStart;
    start.assign(size_t(grid.count()) + 1, 0);
    const auto& spans = chunk.spans;
    for (const TriangleChunk::TileSpan& s : spans)
      for (int ty = s.ty0; ty <= s.ty1; ++ty)
        for (int tx = s.tx0; tx <= s.tx1; ++tx) ++start[size_t(ty) * grid.tilesX + tx + 1];
    for (size_t t = 1; t < start.size(); ++t) start[t] += start[t - 1];
    chunk.binEntries.resize(start.back());
    std::vector<uint32_t> next(start.begin(), start.end() - 1);
    for (uint32_t i = 0; i < spans.size(); ++i) {
      const TriangleChunk::TileSpan& s = spans[i];
      for (int ty = s.ty0; ty <= s.ty1; ++ty)
        for (int tx = s.tx0; tx <= s.tx1; ++tx) chunk.binEntries[next[size_t(ty) * grid.tilesX + tx]++] = i;
    }
  }

  // Twice the signed area of snapped vertices (y down), and whether a triangle with that area is
  // dropped before set-up: zero area, or a culled back face. Counter-clockwise in y-up NDC
  // (negative area with y down) is a front face, unless the transform mirrors.
  static int64_t area2(int32_t x0, int32_t y0, int32_t x1, int32_t y1, int32_t x2, int32_t y2) {
    const int64_t ax = int64_t(x1) - x0, ay = int64_t(y1) - y0, bx = int64_t(x2) - x0, by = int64_t(y2) - y0;
    return ax * by - bx * ay;
  }
  bool dropped(int64_t area, bool cullBack, bool mirrored) {
    if (area == 0) { ++degenerate; return true; }
    const bool front = (area < 0) != mirrored;
    if (!front && cullBack) { ++culledBack; return true; }
    return false;
  }

  // Files a triangle whose vertices are already snapped, unless it is dropped.
  void emit(const SetupTriangle& t, bool cullBack, bool mirrored, const ClipRecord* clip) {
    const int64_t area = area2(t.x[0], t.y[0], t.x[1], t.y[1], t.x[2], t.y[2]);
    if (!dropped(area, cullBack, mirrored)) emitKept(t, area, mirrored, clip);
  }

  // emitKept for an unclipped triangle, straight from its screen vertices: the record is written
  // once, in place. (Built on the stack and copied, perf showed the copy's reloads stalling on
  // store forwarding at 5 M triangles.)
  void emitUnclipped(const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& c, uint32_t draw, uint32_t primitive, int64_t area,
                     bool mirrored) {
    const bool swap = area < 0;  // reordered to positive area, as emitKept does
    const ScreenVertex* v[3] = {&a, swap ? &c : &b, swap ? &b : &c};
    const TileSpan span = pixelSpan(std::min({a.x, b.x, c.x}), std::max({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}), std::max({a.y, b.y, c.y}));
    if (span.tx0 > span.tx1) { ++degenerate; return; }  // covers no pixel centre
    SetupTriangle& t = chunk.triangles.emplace_back();  // trivial: nothing is written twice
    for (int k = 0; k < 3; ++k) {
      t.x[k] = v[k]->x;
      t.y[k] = v[k]->y;
      t.depth[k] = v[k]->depth;
      t.invW[k] = v[k]->invW;
    }
    t.draw = draw;
    t.primitive = primitive;
    t.clip = kNotClipped;
    t.corner[0] = 0;
    t.corner[1] = swap ? 2 : 1;
    t.corner[2] = swap ? 1 : 2;
    t.backFacing = ((area < 0) != mirrored) ? 0 : 1;
    ++setupCount;
    chunk.spans.push_back(span);
  }

  // The tiles of the pixels with a sample (the centre, or any of a multisample pattern's:
  // Viewport::sampleMin..sampleMax) in the bounding box (x0..x1, y0..y1 in fixed point);
  // tx0 > tx1 when it holds none.
  TileSpan pixelSpan(int64_t minX, int64_t maxX, int64_t minY, int64_t maxY) const {
    const int64_t px0 = std::max<int64_t>(0, ceilDiv(minX - vp.sampleMax, kSubpixelOne));
    const int64_t px1 = std::min<int64_t>(vp.width - 1, floorDiv(maxX - vp.sampleMin, kSubpixelOne));
    const int64_t py0 = std::max<int64_t>(0, ceilDiv(minY - vp.sampleMax, kSubpixelOne));
    const int64_t py1 = std::min<int64_t>(vp.height - 1, floorDiv(maxY - vp.sampleMin, kSubpixelOne));
    if (px0 > px1 || py0 > py1) return {1, 0, 0, 0};
    return {static_cast<uint16_t>(px0 / TileGrid::kTileSize), static_cast<uint16_t>(py0 / TileGrid::kTileSize),
            static_cast<uint16_t>(px1 / TileGrid::kTileSize), static_cast<uint16_t>(py1 / TileGrid::kTileSize)};
  }

  // Files a triangle that `dropped` kept, of signed area `area`.
  void emitKept(SetupTriangle t, int64_t area, bool mirrored, const ClipRecord* clip) {
    ClipRecord rec;
    if (clip) rec = *clip;
    // Vertices are reordered to positive area.
    const bool front = (area < 0) != mirrored;
    if (area < 0) {
      std::swap(t.x[1], t.x[2]); std::swap(t.y[1], t.y[2]);
      std::swap(t.depth[1], t.depth[2]); std::swap(t.invW[1], t.invW[2]);
      std::swap(t.corner[1], t.corner[2]);
      if (clip) std::swap(rec.bary[1], rec.bary[2]);
    }
    t.backFacing = front ? 0 : 1;
    const TileSpan span = pixelSpan(std::min({t.x[0], t.x[1], t.x[2]}), std::max({t.x[0], t.x[1], t.x[2]}), std::min({t.y[0], t.y[1], t.y[2]}),
                                    std::max({t.y[0], t.y[1], t.y[2]}));
    if (span.tx0 > span.tx1) { ++degenerate; return; }  // covers no pixel centre
    if (clip) {
      t.clip = static_cast<uint32_t>(chunk.clips.size());
      chunk.clips.push_back(rec);
    } else {
      t.clip = kNotClipped;
    }
    chunk.triangles.push_back(t);
    ++setupCount;
    chunk.spans.push_back(span);
  }
};

// The clipping path of one triangle (some corner outside a clip plane): the transform redone in
// double so that huge or non-finite float clip coordinates do not poison the intersection points,
// the polygon clipped, snapped and emitted as a fan.
void emitClipped(const DrawItem& draw, uint32_t d, uint32_t prim, const ScreenVertex& a, const ScreenVertex& b, const ScreenVertex& cc,
                 const ClipPlanes& planes, const Projector& proj, const PassState& state, bool cullBack, ChunkWriter& writer) {
  const Mesh& mesh = *draw.mesh;
  const uint32_t i0 = mesh.indices[3 * prim], i1 = mesh.indices[3 * prim + 1], i2 = mesh.indices[3 * prim + 2];
  SetupTriangle t{};
  t.draw = static_cast<uint32_t>(d);
  t.primitive = prim;
  t.corner[0] = 0; t.corner[1] = 1; t.corner[2] = 2;
  DMat4 dm(draw.clipFromObject);
  auto w = [&](uint32_t i) { return draw.vertexW ? double(draw.vertexW[i]) : 1.0; };
  DVec4 p0 = dm * DVec4(DVec3(mesh.positions[i0]), w(i0)), p1 = dm * DVec4(DVec3(mesh.positions[i1]), w(i1)),
        p2 = dm * DVec4(DVec3(mesh.positions[i2]), w(i2));
  ClipPolygon poly = clipTriangle(p0, p1, p2, planes);
  if (poly.count < 3) return;
  int32_t sx[12], sy[12];
  float sd[12], siw[12];
  bool ok = true;
  const ScreenVertex* orig[3] = {&a, &b, &cc};
  for (int k = 0; k < poly.count; ++k) {
    // An original vertex inside every plane keeps the vertex stage's snapped position, so
    // that it matches the unclipped neighbours that share it exactly.
    if (poly.v[k].corner >= 0 && orig[poly.v[k].corner]->clipCode == 0) {
      const ScreenVertex& o = *orig[poly.v[k].corner];
      sx[k] = o.x; sy[k] = o.y; sd[k] = o.depth; siw[k] = o.invW;
      continue;
    }
    const DVec4& q = poly.v[k].clip;
    if (!(q.w > 0.0) || !std::isfinite(q.x + q.y + q.z + q.w)) { ok = false; break; }
    double iw = 1.0 / q.w;
    proj.snap(q.x * iw, q.y * iw, sx[k], sy[k]);
    sd[k] = static_cast<float>(state.farClip ? std::clamp(q.z * iw, 0.0, 1.0) : std::min(q.z * iw, 1.0));
    siw[k] = static_cast<float>(iw);
  }
  if (!ok) { ++writer.degenerate; return; }
  for (int k = 1; k + 1 < poly.count; ++k) {
    int idx[3] = {0, k, k + 1};
    ClipRecord rec;
    for (int j = 0; j < 3; ++j) {
      t.x[j] = sx[idx[j]]; t.y[j] = sy[idx[j]]; t.depth[j] = sd[idx[j]]; t.invW[j] = siw[idx[j]];
      rec.bary[j] = Vec3(poly.v[idx[j]].bary);
    }
    writer.emit(t, cullBack, draw.mirrored, &rec);
  }
}

}  // namespace

TriangleBins setupAndBin(const std::vector<DrawItem>& draws, const PassState& state, const Viewport& vp, SetupCounters& counters) {
  TriangleBins out;
  setupAndBinInto(draws, state, vp, counters, out);
  out.releaseScratch();
  return out;
}

void setupAndBinInto(const std::vector<DrawItem>& draws, const PassState& state, const Viewport& vp, SetupCounters& counters, TriangleBins& out) {
  out.grid = TileGrid(vp.width, vp.height);
  ClipPlanes planes = guardBand(vp);
  planes.far = state.farClip;
  // Without far clipping nothing is culled for lying beyond the far plane either.
  const uint32_t frustumMask = state.farClip ? ~0u : ~32u;
  const Projector proj{0.5 * vp.width, 0.5 * vp.height};

  // Vertex stage: clip-space position, out-codes and, where no clipping is needed, the snapped
  // screen position — once per vertex rather than once per triangle corner.
  std::vector<FrameVector<ScreenVertex>>& screen = out.vertexScratch;
  screen.resize(draws.size());
  for (size_t d = 0; d < draws.size(); ++d) {
    const Mesh& mesh = *draws[d].mesh;
    const Mat4 m = draws[d].clipFromObject;
    const float* vertexW = draws[d].vertexW;
    auto& sv = screen[d];
    sv.resize(mesh.positions.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, sv.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
      vertexStage(m, mesh.positions.data() + r.begin(), vertexW ? vertexW + r.begin() : nullptr, r.size(), planes, frustumMask, proj,
                  sv.data() + r.begin());
    });
  }

  // Triangle order across all draws; chunks are fixed ranges of it.
  std::vector<uint64_t> drawStart(draws.size() + 1, 0);
  for (size_t d = 0; d < draws.size(); ++d) drawStart[d + 1] = drawStart[d] + draws[d].mesh->triangleCount();
  const uint64_t total = drawStart.back();
  counters.trianglesIn += total;
  uint32_t numChunks = static_cast<uint32_t>(std::clamp<uint64_t>((total + 8191) / 8192, 1, kMaxChunks));
  out.chunks.resize(numChunks);

  tbb::parallel_for(uint32_t(0), numChunks, [&](uint32_t c) {
    TriangleChunk& chunk = out.chunks[c];
    uint64_t begin = total * c / numChunks, end = total * (c + 1) / numChunks;
    chunk.triangles.clear();  // capacity kept from an earlier frame
    chunk.clips.clear();
    chunk.spans.clear();
    chunk.triangles.reserve(end - begin);
    chunk.spans.reserve(end - begin);
    ChunkWriter writer{chunk, out.grid, vp, counters};
    uint64_t culledFrustum = 0, clipped = 0;
    size_t d = std::upper_bound(drawStart.begin(), drawStart.end(), begin) - drawStart.begin() - 1;
    for (uint64_t g = begin; g < end; ++g) {
      while (g >= drawStart[d + 1]) ++d;
      const DrawItem& draw = draws[d];
      const Mesh& mesh = *draw.mesh;
      const auto& sv = screen[d];
      uint32_t prim = static_cast<uint32_t>(g - drawStart[d]);
      uint32_t i0 = mesh.indices[3 * prim], i1 = mesh.indices[3 * prim + 1], i2 = mesh.indices[3 * prim + 2];
      const ScreenVertex &a = sv[i0], &b = sv[i1], &cc = sv[i2];
      if (a.frustumCode & b.frustumCode & cc.frustumCode) { ++culledFrustum; continue; }
      bool cullBack = state.cullBackFaces && !draw.twoSided;
      if ((a.clipCode | b.clipCode | cc.clipCode) == 0) {
        // Half of a closed mesh faces away: drop it before building its set-up record.
        const int64_t area = ChunkWriter::area2(a.x, a.y, b.x, b.y, cc.x, cc.y);
        if (writer.dropped(area, cullBack, draw.mirrored)) continue;
        writer.emitUnclipped(a, b, cc, static_cast<uint32_t>(d), prim, area, draw.mirrored);
        continue;
      }
      ++clipped;
      emitClipped(draw, static_cast<uint32_t>(d), prim, a, b, cc, planes, proj, state, cullBack, writer);
    }
    writer.bin();
    counters.frustumCulled += culledFrustum;
    counters.clipped += clipped;
    counters.backfaceCulled += writer.culledBack;
    counters.degenerate += writer.degenerate;
    counters.setup += writer.setupCount;
  });
}

}  // namespace glint
