// The "rast" stage: for one screen tile, walk its bin in submission order and visit every
// pixel centre each triangle covers, row by row (span traversal), with a depth test. A
// multisampled pass runs the same traversal once per sample position (SampleOffset: the sample
// instead of the centre), each into its own target.
//
// Coverage rule: a pixel is covered when its centre is strictly inside all three edges, or on
// an edge that is a top or a left edge (D3D/OpenGL top-left rule). With the vertex order of
// SetupTriangle (positive area, y down) an edge a→b is
//   top  when it is horizontal and runs towards +x (dy = 0, dx > 0),
//   left when it runs upwards on screen (dy < 0).
// Two triangles sharing an edge see it with opposite orientation, so exactly one of them owns
// the pixels on it: no gaps, no double writes.
#pragma once
#include <algorithm>
#include <iterator>

#include "raster/depth_span.h"
#include "raster/fixed_point.h"
#include "raster/triangle_setup.h"

namespace glint {

// Edge function E(p) = dx·(p.y − a.y) − dy·(p.x − a.x), biased by −1 off top-left edges so
// that "covered" is E ≥ 0 in integers.
struct EdgeFunction {
  int64_t dx, dy, ax, ay, bias;
  static EdgeFunction make(int32_t ax, int32_t ay, int32_t bx, int32_t by) {
    int64_t dx = int64_t(bx) - ax, dy = int64_t(by) - ay;
    bool topLeft = dy < 0 || (dy == 0 && dx > 0);
    return {dx, dy, ax, ay, topLeft ? 0 : 1};
  }
  int64_t at(int64_t sx, int64_t sy) const { return dx * (sy - ay) - dy * (sx - ax) - bias; }
  // Clamps [lo, hi] (pixel columns) to the columns covered on the row with sample y `sy`, for
  // samples `ox` into their pixel (kSubpixelHalf: the centres).
  void clampSpan(int64_t sy, int64_t& lo, int64_t& hi, int64_t ox = kSubpixelHalf) const {
    // covered ⇔ dy·sx ≤ K with K = dx·(sy − ay) + dy·ax − bias, sx = 256·px + ox.
    int64_t k = dx * (sy - ay) + dy * ax - bias;
    if (dy > 0) hi = std::min(hi, floorDiv(k - ox * dy, kSubpixelOne * dy));
    else if (dy < 0) lo = std::max(lo, ceilDiv(ox * dy - k, -kSubpixelOne * dy));  // divisor made positive
    else if (k < 0) hi = lo - 1;  // horizontal edge with the row outside it
  }
};

// Depth plane d(x, y) in pixel-centre coordinates, from the three vertices.
struct DepthPlane {
  float d0, ddx, ddy, x0, y0;
  static DepthPlane make(const SetupTriangle& t) {
    double x[3], y[3];
    for (int i = 0; i < 3; ++i) { x[i] = t.x[i] / double(kSubpixelOne); y[i] = t.y[i] / double(kSubpixelOne); }
    double e1x = x[1] - x[0], e1y = y[1] - y[0], e2x = x[2] - x[0], e2y = y[2] - y[0];
    double det = e1x * e2y - e2x * e1y;  // > 0: setup dropped zero-area triangles
    double dd1 = double(t.depth[1]) - t.depth[0], dd2 = double(t.depth[2]) - t.depth[0];
    DepthPlane p;
    p.ddx = static_cast<float>((dd1 * e2y - dd2 * e1y) / det);
    p.ddy = static_cast<float>((dd2 * e1x - dd1 * e2x) / det);
    p.d0 = t.depth[0];
    p.x0 = static_cast<float>(x[0]);
    p.y0 = static_cast<float>(y[0]);
    return p;
  }
};

struct TileRect {
  int x0, y0, x1, y1;  // pixels, half-open
};

inline TileRect tileRect(const TileGrid& g, int tile) {
  int tx = tile % g.tilesX, ty = tile / g.tilesX;
  int x0 = tx * TileGrid::kTileSize, y0 = ty * TileGrid::kTileSize;
  return {x0, y0, std::min(x0 + TileGrid::kTileSize, g.width), std::min(y0 + TileGrid::kTileSize, g.height)};
}

// What both traversals of a triangle start from: its edges, depth plane, the sample position
// in the pixel and the pixel bounds inside the tile (inclusive; empty when px0 > px1 or py0 > py1).
struct TriangleCoverage {
  EdgeFunction e0, e1, e2;
  DepthPlane depth;
  SampleOffset sample;
  float sampleX, sampleY;  // the sample's position in its pixel, in pixels (0.5: the centre)
  int64_t minX, maxX, minY, maxY;  // the triangle's bounds in fixed point
  int64_t px0, px1, py0, py1;
  static TriangleCoverage make(const SetupTriangle& t, const TileRect& rect, SampleOffset sample = {}) {
    TriangleCoverage c;
    c.minX = std::min({t.x[0], t.x[1], t.x[2]}), c.maxX = std::max({t.x[0], t.x[1], t.x[2]});
    c.minY = std::min({t.y[0], t.y[1], t.y[2]}), c.maxY = std::max({t.y[0], t.y[1], t.y[2]});
    c.setSample(sample, rect);
    if (!c.empty()) c.setUp(t);
    return c;
  }
  // Edges and depth plane (bounds first: make, or minX … maxY and setSample).
  void setUp(const SetupTriangle& t) {
    e0 = EdgeFunction::make(t.x[0], t.y[0], t.x[1], t.y[1]);
    e1 = EdgeFunction::make(t.x[1], t.y[1], t.x[2], t.y[2]);
    e2 = EdgeFunction::make(t.x[2], t.y[2], t.x[0], t.y[0]);
    depth = DepthPlane::make(t);
  }
  // The pixel bounds for another sample position: a multisampled pass sets a triangle up once.
  void setSample(SampleOffset s, const TileRect& rect) {
    sample = s;
    sampleX = static_cast<float>(s.x) / float(kSubpixelOne);  // exact: a multiple of 1/256
    sampleY = static_cast<float>(s.y) / float(kSubpixelOne);
    px0 = std::max<int64_t>(rect.x0, ceilDiv(minX - s.x, kSubpixelOne));
    px1 = std::min<int64_t>(rect.x1 - 1, floorDiv(maxX - s.x, kSubpixelOne));
    py0 = std::max<int64_t>(rect.y0, ceilDiv(minY - s.y, kSubpixelOne));
    py1 = std::min<int64_t>(rect.y1 - 1, floorDiv(maxY - s.y, kSubpixelOne));
  }
  bool empty() const { return px0 > px1 || py0 > py1; }
  // The depth at the first covered pixel `lo` of row `py`; a row's others step from it by ddx.
  float rowDepth(int64_t py, int64_t lo) const {
    return depth.d0 + depth.ddy * (static_cast<float>(py) + sampleY - depth.y0) + depth.ddx * (static_cast<float>(lo) + sampleX - depth.x0);
  }
};

// Span traversal: each row's covered columns from the three edges' bounds (clampSpan), at three
// divisions per row whatever the row's width. row(py, lo, hi, depth) per row with covered
// columns lo…hi (inclusive), `depth` the depth at lo (a row's others step from it by ddx).
template <class Row>
inline void spanRows(const TriangleCoverage& c, Row&& row) {
  for (int64_t py = c.py0; py <= c.py1; ++py) {
    int64_t sy = sampleCoord(static_cast<int>(py), c.sample.y);
    int64_t lo = c.px0, hi = c.px1;
    c.e0.clampSpan(sy, lo, hi, c.sample.x);
    c.e1.clampSpan(sy, lo, hi, c.sample.x);
    c.e2.clampSpan(sy, lo, hi, c.sample.x);
    if (lo > hi) continue;
    row(py, lo, hi, c.rowDepth(py, lo));
  }
}

// Column traversal: every pixel of the bounds tested, the edge functions stepped by −dy per
// column. E ≥ 0 on all three edges is exactly clampSpan's bound, so the rows are spanRows'
// (tested); cheaper for the narrow triangles of a dense mesh. Each edge function is linear in
// the column, so each edge covers a ray of the row and the three cover an interval: the row is
// its first and last covered column. (Found with min and max instead of ?: the 40 k frame was
// 1.2 % faster and the 1 M frame 1.3 % slower: docs/PERFORMANCE.md, stop 43.)
template <class Row>
inline void columnRows(const TriangleCoverage& c, Row&& row) {
  const int64_t step0 = c.e0.dy * kSubpixelOne, step1 = c.e1.dy * kSubpixelOne, step2 = c.e2.dy * kSubpixelOne;
  const int64_t sx0 = sampleCoord(static_cast<int>(c.px0), c.sample.x);
  for (int64_t py = c.py0; py <= c.py1; ++py) {
    const int64_t sy = sampleCoord(static_cast<int>(py), c.sample.y);
    int64_t f0 = c.e0.at(sx0, sy), f1 = c.e1.at(sx0, sy), f2 = c.e2.at(sx0, sy);
    int64_t lo = c.px1 + 1, hi = c.px0 - 1;  // empty unless a column is covered
    for (int64_t px = c.px0; px <= c.px1; ++px, f0 -= step0, f1 -= step1, f2 -= step2) {
      const bool covered = (f0 | f1 | f2) >= 0;  // no edge function negative
      lo = covered && px < lo ? px : lo;
      hi = covered ? px : hi;
    }
    if (lo <= hi) row(py, lo, hi, c.rowDepth(py, lo));
  }
}

// Bounds narrower than this many columns are traversed by column, wider ones by span
// (interleaved A/B at 1 M triangles: 4 and 8 columns both 7 % faster than spans only).
constexpr int64_t kNarrowSpan = 8;

// The covered rows of a coverage: row(py, lo, hi, depth) as spanRows and columnRows give them.
template <class Row>
inline void coverageRows(const TriangleCoverage& c, Row&& row) {
  if (c.empty()) return;
  if (c.px1 - c.px0 < kNarrowSpan) columnRows(c, row);
  else spanRows(c, row);
}
// Visits the pixels whose sample the coverage covers: visit(px, py, depth) per pixel, row by
// row, the depth at that sample (a row's first depth stepped by ddx).
template <class Visit>
inline void rasterizeCoverage(const TriangleCoverage& c, Visit&& visit) {
  coverageRows(c, [&](int64_t py, int64_t lo, int64_t hi, float rowDepth) {
    for (int64_t px = lo; px <= hi; ++px) visit(static_cast<int>(px), static_cast<int>(py), rowDepth + c.depth.ddx * static_cast<float>(px - lo));
  });
}
// Visits the pixels of `rect` whose sample `sample` (the centre by default) triangle `t` covers.
template <class Visit>
inline void rasterizeTriangle(const SetupTriangle& t, const TileRect& rect, Visit&& visit, SampleOffset sample = {}) {
  rasterizeCoverage(TriangleCoverage::make(t, rect, sample), visit);
}

// Depth and visibility (triangle id) of one tile, kept per tile so that it stays in cache and
// no frame-sized depth buffer is allocated. Pixel (x, y) of the frame is at
// (y − rect.y0)·kTileSize + (x − rect.x0).
struct TileTarget {
  static constexpr int kPixels = TileGrid::kTileSize * TileGrid::kTileSize;
  static constexpr float kClearDepth = -1.0f;  // below any depth in [0, 1]
  TileRect rect;
  // Padded by a span's lanes (raster/depth_span.h): a row's vector may reach past the last pixel.
  float depth[kPixels + kDepthSpanLanes];
  uint32_t id[kPixels + kDepthSpanLanes];
  void clear(const TileRect& r) {
    rect = r;
    std::fill(std::begin(depth), std::end(depth), kClearDepth);
    std::fill(std::begin(id), std::end(id), kNoTriangle);
  }
  size_t index(int x, int y) const { return size_t(y - rect.y0) * TileGrid::kTileSize + size_t(x - rect.x0); }
};

// Rasterizes one tile of `bins` into `target` with `state` at each pixel's sample `sample`;
// returns fragments that passed. With `draws` (the list `bins` was set up from), the fragments of
// alpha-masked draws are tested first.
uint64_t rasterizeTile(const TriangleBins& bins, int tile, const PassState& state, TileTarget& target,
                       const std::vector<DrawItem>* draws = nullptr, SampleOffset sample = {});

// The same for each sample position of `pattern` (render.msaa), sample s into *targets[s]: each
// triangle is read and set up once for all of them. Returns fragments that passed, all samples.
struct SamplePattern;
uint64_t rasterizeTileSamples(const TriangleBins& bins, int tile, const PassState& state, TileTarget* const* targets, const SamplePattern& pattern,
                              const std::vector<DrawItem>* draws = nullptr);

// Perspective-correct barycentrics, in the original mesh triangle, of pixel (px, py)'s sample
// `sample` in set-up triangle `t` (id `id` of `bins`): from the exact edge functions and 1/w,
// then through the clipped vertices' own barycentrics.
Vec3 originalBarycentrics(const TriangleBins& bins, uint32_t id, const SetupTriangle& t, int px, int py, SampleOffset sample = {});

// A stencil-only pass over one tile: each fragment of `bins` runs the stencil test, then the
// depth test against `depth` (the tile's visibility depth, not written), and applies the front or
// back face's operation to `stencil` (kPixels counters, same layout as TileTarget). Returns the
// fragments rasterized. `sample`: the pixels' sample position, the one `depth` was rasterized at.
uint64_t stencilTile(const TriangleBins& bins, int tile, const PassState& state, const float* depth, uint32_t* stencil, SampleOffset sample = {});

}  // namespace glint
