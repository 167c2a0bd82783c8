// Rasterizer coverage: every pixel centre a mesh covers is written exactly once (top-left
// rule, fixed-point snapping), for shared-edge grids, sliver fans, sub-pixel triangles, huge
// triangles and triangles crossing the near plane.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <memory>
#include <cmath>
#include <iomanip>

#include <random>

#include "plan/render_plan.h"
#include "technique/registry.h"
#include "scene/view.h"
#include "shading/shade_pass.h"
#include "raster/clipper.h"
#include "raster/fixed_point.h"
#include "raster/rasterizer.h"

using namespace glint;

namespace {

// Counts, per pixel, how many triangles cover it (no depth test, no culling).
std::vector<int> coverageCounts(const Mesh& mesh, const Mat4& clipFromObject, int w, int h, SetupCounters* countersOut = nullptr) {
  DrawItem d{&mesh, clipFromObject, 0, true};
  PassState state;
  state.cullBackFaces = false;
  SetupCounters counters;
  TriangleBins bins = setupAndBin({d}, state, Viewport{w, h}, counters);
  std::vector<int> counts(size_t(w) * h, 0);
  for (int tile = 0; tile < bins.grid.count(); ++tile) {
    TileRect rect = tileRect(bins.grid, tile);
    for (const auto& chunk : bins.chunks)
      for (uint32_t local : chunk.bin(tile))
        rasterizeTriangle(chunk.triangles[local], rect, [&](int x, int y, float depth) {
          EXPECT_TRUE(std::isfinite(depth));
          EXPECT_GE(depth, -1e-6f);
          EXPECT_LE(depth, 1.0f + 1e-6f);
          ++counts[size_t(y) * w + x];
        });
  }
  if (countersOut) {
    countersOut->clipped = counters.clipped.load();
    countersOut->setup = counters.setup.load();
  }
  return counts;
}

// An n×n grid over [x0,x1]×[y0,y1] in the z = 0 plane, interior vertices jittered.
Mesh gridMesh(int n, float x0, float y0, float x1, float y1, float jitter, unsigned seed) {
  Mesh m;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-jitter, jitter);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      float fx = float(i) / n, fy = float(j) / n;
      Vec3 p(x0 + (x1 - x0) * fx, y0 + (y1 - y0) * fy, 0.0f);
      if (i > 0 && i < n && j > 0 && j < n) p += Vec3(u(rng) * (x1 - x0) / n, u(rng) * (y1 - y0) / n, 0.0f);
      m.positions.push_back(p);
      m.normals.push_back(Vec3(0, 0, 1));
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      // Alternate the diagonal so edges run in every direction.
      if ((i + j) % 2) m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
      else m.indices.insert(m.indices.end(), {a, b, c, b, d, c});
    }
  for (auto& p : m.positions) m.bounds.extend(p);
  return m;
}

void expectAllOnce(const std::vector<int>& counts, int w, int h) {
  int holes = 0, doubles = 0;
  for (int i = 0; i < w * h; ++i) {
    holes += counts[i] == 0;
    doubles += counts[i] > 1;
  }
  EXPECT_EQ(holes, 0) << "pixels never written";
  EXPECT_EQ(doubles, 0) << "pixels written more than once";
}

}  // namespace

// Identity clip transform: object x, y are NDC; the grid overshoots the viewport on all sides.
TEST(Raster, SharedEdgeGridWritesEveryPixelOnce) {
  const int w = 203, h = 157;  // not multiples of the tile size
  for (unsigned seed : {1u, 2u, 3u}) {
    Mesh m = gridMesh(37, -1.3f, -1.2f, 1.25f, 1.3f, 0.2f, seed);  // small enough that no triangle folds over
    Mat4 clip(1.0f);
    clip[3][2] = 0.5f;  // z = 0.5, inside the reversed-Z depth range
    expectAllOnce(coverageCounts(m, clip, w, h), w, h);
  }
}

TEST(Raster, VertexOnPixelCentresGridIsWatertight) {
  // Vertices exactly on pixel centres and edges through them: the top-left rule decides.
  const int w = 64, h = 64;
  Mesh m = gridMesh(16, -1.0f - 1.0f / 64, -1.0f - 1.0f / 64, 1.0f + 3.0f / 64, 1.0f + 3.0f / 64, 0.0f, 0);
  Mat4 clip(1.0f);
  clip[3][2] = 0.5f;
  expectAllOnce(coverageCounts(m, clip, w, h), w, h);
}

TEST(Raster, SliverFanCoversQuadOnce) {
  // A fan of 2000 slivers around an off-centre point covering a quad larger than the screen.
  const int w = 128, h = 96;
  Mesh m;
  m.positions.push_back(Vec3(0.123f, -0.077f, 0.0f));
  const int perSide = 500;
  std::vector<Vec3> ring;
  for (int s = 0; s < 4; ++s)
    for (int i = 0; i < perSide; ++i) {
      float t = float(i) / perSide * 2.4f - 1.2f;
      Vec3 p = s == 0 ? Vec3(t, -1.2f, 0) : s == 1 ? Vec3(1.2f, t, 0) : s == 2 ? Vec3(-t, 1.2f, 0) : Vec3(-1.2f, -t, 0);
      ring.push_back(p);
    }
  for (auto& p : ring) m.positions.push_back(p);
  for (uint32_t i = 0; i < ring.size(); ++i) {
    uint32_t a = 1 + i, b = 1 + (i + 1) % static_cast<uint32_t>(ring.size());
    m.indices.insert(m.indices.end(), {0u, a, b});
  }
  m.normals.assign(m.positions.size(), Vec3(0, 0, 1));
  for (auto& p : m.positions) m.bounds.extend(p);
  Mat4 clip(1.0f);
  clip[3][2] = 0.5f;
  expectAllOnce(coverageCounts(m, clip, w, h), w, h);
}

TEST(Raster, SubPixelTrianglesAreWatertight) {
  // 400×400 quads over a 64×64 screen: most triangles cover no pixel centre at all.
  const int w = 64, h = 64;
  Mesh m = gridMesh(400, -1.05f, -1.05f, 1.05f, 1.05f, 0.3f, 7);
  Mat4 clip(1.0f);
  clip[3][2] = 0.5f;
  expectAllOnce(coverageCounts(m, clip, w, h), w, h);
}

TEST(Raster, HugeTrianglesAreClippedWithoutCracks) {
  // Two triangles with vertices at ±1e30 covering the screen; guard-band clipping must keep
  // the shared diagonal watertight.
  const int w = 96, h = 80;
  Mesh m;
  float big = 1e30f;
  m.positions = {Vec3(-big, -big, 0), Vec3(big, -big * 0.7f, 0), Vec3(-big * 0.9f, big, 0), Vec3(big, big, 0)};
  m.indices = {0, 1, 2, 1, 3, 2};
  m.normals.assign(4, Vec3(0, 0, 1));
  for (auto& p : m.positions) m.bounds.extend(p);
  Mat4 clip(1.0f);
  clip[2][2] = 0.0f;
  clip[3][2] = 0.5f;
  SetupCounters c;
  auto counts = coverageCounts(m, clip, w, h, &c);
  EXPECT_EQ(c.clipped.load(), 2u);
  expectAllOnce(counts, w, h);
}

TEST(Raster, GroundPlaneCrossingNearPlaneHasNoCracks) {
  // A camera looking along a ground grid that extends behind it: every pixel below the
  // horizon is covered exactly once, none above it.
  const int w = 160, h = 120;
  Mesh m = gridMesh(40, -50.0f, -50.0f, 50.0f, 50.0f, 0.3f, 11);
  // Rotate the grid from z = 0 to the y = −1 plane.
  for (auto& p : m.positions) p = Vec3(p.x, -1.0f, p.y);
  m.bounds = {};
  for (auto& p : m.positions) m.bounds.extend(p);
  Camera cam;
  cam.fovYDegrees = 60.0f;
  cam.near = 0.1f;
  cam.far = 1000.0f;
  View v = makeView(cam, w, h);
  SetupCounters c;
  auto counts = coverageCounts(m, v.clipFromRender, w, h, &c)  /* camera at the origin: render = world */;
  EXPECT_GT(c.clipped.load(), 0u);
  int doubles = 0, holesBelow = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      int k = counts[size_t(y) * w + x];
      doubles += k > 1;
      // Rows clearly below the horizon (which is the middle row) within the grid's extent.
      if (y > h / 2 + 3 && k == 0) ++holesBelow;
    }
  EXPECT_EQ(doubles, 0);
  EXPECT_EQ(holesBelow, 0);
}

TEST(Raster, TriangleBehindCameraAndAt1e30) {
  // One vertex behind the eye, one at 1e30 in front: clipped, finite, no crash.
  const int w = 64, h = 48;
  Mesh m;
  m.positions = {Vec3(0, -1, 5), Vec3(-1, -1, -1e30f), Vec3(1, -1, -1)};
  m.indices = {0, 1, 2};
  m.normals.assign(3, Vec3(0, 1, 0));
  for (auto& p : m.positions) m.bounds.extend(p);
  Camera cam;
  View v = makeView(cam, w, h);
  SetupCounters c;
  auto counts = coverageCounts(m, v.clipFromRender, w, h, &c)  /* camera at the origin: render = world */;
  int covered = 0;
  for (int k : counts) {
    EXPECT_LE(k, 1);
    covered += k;
  }
  EXPECT_GT(covered, 0);
}

TEST(Raster, TopLeftRuleOwnsSharedEdgeOnce) {
  // Two triangles sharing a vertical edge exactly through a column of pixel centres.
  const int w = 8, h = 8;
  Mesh m;
  // NDC x = 0 is the boundary between pixels 3 and 4; x = 1/8 passes through centres of column 4.
  float e = 1.0f / 8.0f;
  m.positions = {Vec3(e, -1, 0), Vec3(e, 1, 0), Vec3(-1, -1, 0), Vec3(1, 1, 0), Vec3(1, -1, 0)};
  m.indices = {0, 1, 2, 0, 4, 1};
  m.normals.assign(5, Vec3(0, 0, 1));
  for (auto& p : m.positions) m.bounds.extend(p);
  Mat4 clip(1.0f);
  clip[3][2] = 0.5f;
  auto counts = coverageCounts(m, clip, w, h);
  for (int y = 0; y < h; ++y) EXPECT_EQ(counts[size_t(y) * w + 4], 1) << "row " << y;
}

TEST(Raster, EdgeFunctionSpanMatchesPointTest) {
  // The per-row span (exact integer division) equals testing every pixel centre.
  std::mt19937 rng(5);
  std::uniform_int_distribution<int32_t> coord(-2000, 40 * 256);
  for (int iter = 0; iter < 3000; ++iter) {
    SetupTriangle t{};
    for (int k = 0; k < 3; ++k) { t.x[k] = coord(rng); t.y[k] = coord(rng); }
    int64_t area = int64_t(t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - int64_t(t.x[2] - t.x[0]) * (t.y[1] - t.y[0]);
    if (area == 0) continue;
    if (area < 0) { std::swap(t.x[1], t.x[2]); std::swap(t.y[1], t.y[2]); }
    TileRect rect{0, 0, 40, 40};
    std::vector<int> span(1600, 0), point(1600, 0);
    rasterizeTriangle(t, rect, [&](int x, int y, float) { ++span[y * 40 + x]; });
    EdgeFunction e0 = EdgeFunction::make(t.x[0], t.y[0], t.x[1], t.y[1]);
    EdgeFunction e1 = EdgeFunction::make(t.x[1], t.y[1], t.x[2], t.y[2]);
    EdgeFunction e2 = EdgeFunction::make(t.x[2], t.y[2], t.x[0], t.y[0]);
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 40; ++x) {
        int64_t sx = sampleCoord(x), sy = sampleCoord(y);
        point[y * 40 + x] = e0.at(sx, sy) >= 0 && e1.at(sx, sy) >= 0 && e2.at(sx, sy) >= 0;
      }
    ASSERT_EQ(span, point) << "iteration " << iter;
  }
}

// The column traversal (narrow triangles) and the span traversal give the same rows (covered
// columns lo…hi) in the same order with the same depth bits, for wide, narrow, sliver and off-tile triangles alike, and for
// triangles with their corners on pixel centres (edges through centres: an off-by-one in a span's
// bound shows only there).
TEST(Raster, ColumnAndSpanTraversalsAgreeBitForBit) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int32_t> coord(-3000, 70 * 256), offset(-12 * 256, 12 * 256);
  std::uniform_real_distribution<float> depth(0.0f, 1.0f);
  struct Row { int64_t y, lo, hi; uint32_t depthBits; bool operator==(const Row&) const = default; };
  size_t narrow = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    SetupTriangle t{};
    t.x[0] = coord(rng);
    t.y[0] = coord(rng);
    for (int k = 1; k < 3; ++k) {  // half of them within 12 pixels of the first vertex: mostly narrow
      t.x[k] = iter % 2 ? t.x[0] + offset(rng) / (iter % 7 == 1 ? 16 : 1) : coord(rng);
      t.y[k] = iter % 2 ? t.y[0] + offset(rng) : coord(rng);
    }
    if (iter % 3 == 2)  // vertices on pixel centres: edges through centres, where the top-left rule decides
      for (int k = 0; k < 3; ++k) {
        t.x[k] = (t.x[k] / 256) * 256 + 128;
        t.y[k] = (t.y[k] / 256) * 256 + 128;
      }
    for (float& d : t.depth) d = depth(rng);
    int64_t area = int64_t(t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - int64_t(t.x[2] - t.x[0]) * (t.y[1] - t.y[0]);
    if (area == 0) continue;
    if (area < 0) { std::swap(t.x[1], t.x[2]); std::swap(t.y[1], t.y[2]); std::swap(t.depth[1], t.depth[2]); }
    const TileRect rect{16, 8, 80, 72};
    const TriangleCoverage c = TriangleCoverage::make(t, rect);
    if (c.empty()) continue;
    narrow += c.px1 - c.px0 < kNarrowSpan;
    std::vector<Row> spans, columns;
    spanRows(c, [&](int64_t y, int64_t lo, int64_t hi, float d) { spans.push_back({y, lo, hi, std::bit_cast<uint32_t>(d)}); });
    columnRows(c, [&](int64_t y, int64_t lo, int64_t hi, float d) { columns.push_back({y, lo, hi, std::bit_cast<uint32_t>(d)}); });
    ASSERT_EQ(columns, spans) << "iteration " << iter;
  }
  EXPECT_GT(narrow, 3000u) << "the narrow case is exercised";
}

// rasterizeTile writes a row's fragments at once (writeDepthSpan) under the visibility pass's
// state; it must leave each tile as the per-pixel rule does: strictly greater depth wins, of
// equal depths the earlier triangle stays. Random overlapping triangles of all sizes, half of
// them coplanar copies (ties), over a viewport that is not a multiple of the tile size (spans at
// the tiles' last pixels use TileTarget's padding).
TEST(Raster, DepthSpansWriteWhatThePerPixelTestWrites) {
  const int w = 211, h = 149;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> ndc(-1.2f, 1.2f), size(0.002f, 0.6f), depthOf(0.1f, 0.9f);
  Mesh m;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 c(ndc(rng), ndc(rng), depthOf(rng));
    const float r = i % 4 == 0 ? size(rng) : size(rng) * 0.05f;  // mostly small: the column traversal
    const int copies = i % 2 ? 2 : 1;                            // a coplanar copy drawn after it
    std::uniform_real_distribution<float> off(-r, r);
    Vec3 p[3];
    for (Vec3& q : p) q = Vec3(c.x + off(rng), c.y + off(rng), std::clamp(c.z + 0.3f * off(rng), 0.05f, 0.95f));
    for (int k = 0; k < copies; ++k)
      for (const Vec3& q : p) {
        m.indices.push_back(uint32_t(m.positions.size()));
        m.positions.push_back(q);
        m.normals.push_back(Vec3(0, 0, 1));
      }
  }
  for (auto& q : m.positions) m.bounds.extend(q);
  DrawItem d{&m, Mat4(1.0f), 0, true};
  PassState state;
  state.cullBackFaces = false;
  SetupCounters counters;
  const TriangleBins bins = setupAndBin({d}, state, Viewport{w, h}, counters);
  auto target = std::make_unique<TileTarget>();
  uint64_t spanPassed = 0, pixelPassed = 0, differing = 0, written = 0;
  for (int tile = 0; tile < bins.grid.count(); ++tile) {
    spanPassed += rasterizeTile(bins, tile, state, *target);
    const TileRect rect = tileRect(bins.grid, tile);
    std::vector<float> depth(TileTarget::kPixels, TileTarget::kClearDepth);
    std::vector<uint32_t> ids(TileTarget::kPixels, kNoTriangle);
    for (uint32_t c = 0; c < bins.chunks.size(); ++c)
      for (uint32_t local : bins.chunks[c].bin(tile))
        rasterizeTriangle(bins.chunks[c].triangles[local], rect, [&](int x, int y, float z) {
          const size_t i = size_t(y - rect.y0) * TileGrid::kTileSize + size_t(x - rect.x0);
          if (!(z > depth[i])) return;
          depth[i] = z;
          ids[i] = (c << kChunkShift) | local;
          ++pixelPassed;
        });
    for (int i = 0; i < TileTarget::kPixels; ++i) {
      differing += std::bit_cast<uint32_t>(depth[size_t(i)]) != std::bit_cast<uint32_t>(target->depth[i]) || ids[size_t(i)] != target->id[i];
      written += ids[size_t(i)] != kNoTriangle;
    }
  }
  EXPECT_EQ(differing, 0u);
  EXPECT_EQ(spanPassed, pixelPassed);
  EXPECT_GT(written, uint64_t(w) * h / 2) << "most pixels covered";
  EXPECT_GT(pixelPassed, written + 10000) << "triangles overlap: many fragments overwrite others";
}

// The vertex stage's lane loops give each vertex the bits of the one-vertex formulas: glm's
// clip-space product, clipOutcode, frustumOutcode and the snap (NDC → 1/256 pixel, halfway away
// from zero), for vertices inside, outside the guard band, across the near and far planes and
// behind the eye, with w = 1 and with per-vertex w (shadow volumes' w = 0 among them).
TEST(Raster, VertexStageMatchesOneVertexFormulas) {
  const int w = 16384, h = 8192;  // a fine snap grid: an ulp of clip-space x or y shows in it
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> near(-3.0f, 3.0f), far(-3000.0f, 3000.0f), weight(-0.5f, 2.0f);
  Mesh mesh;
  std::vector<float> vertexW;
  for (int i = 0; i < 3000; ++i) {
    auto& d = i % 3 == 0 ? far : near;
    mesh.positions.push_back(Vec3(d(rng), d(rng), d(rng)));
    vertexW.push_back(i % 10 == 0 ? 0.0f : weight(rng));
  }
  for (uint32_t i = 0; i + 2 < mesh.positions.size(); i += 3) mesh.indices.insert(mesh.indices.end(), {i, i + 1, i + 2});
  mesh.normals.assign(mesh.positions.size(), Vec3(0, 0, 1));
  const Mat4 clipFromObject = glm::perspective(0.9f, float(w) / h, 0.5f, 50.0f) * glm::lookAt(Vec3(0.3f, 0.2f, 4.0f), Vec3(0.0f), Vec3(0.2f, 1.0f, 0.1f));  // a tilted up: no zero entry
  ClipPlanes planes;  // the guard band: ±2^18 pixels
  planes.guardX = std::max(1.0, 262144.0 / w);
  planes.guardY = std::max(1.0, 262144.0 / h);
  for (bool perVertexW : {false, true}) {
    SCOPED_TRACE(perVertexW ? "per-vertex w" : "w = 1");
    DrawItem d{&mesh, clipFromObject, 0, true};
    if (perVertexW) d.vertexW = vertexW.data();
    PassState state;
    state.cullBackFaces = false;
    SetupCounters counters;
    TriangleBins bins;
    setupAndBinInto({d}, state, Viewport{w, h}, counters, bins);
    ASSERT_EQ(bins.vertexScratch.size(), 1u);
    const auto& sv = bins.vertexScratch[0];
    ASSERT_EQ(sv.size(), mesh.positions.size());
    size_t projected = 0;
    for (size_t i = 0; i < sv.size(); ++i) {
      const Vec4 c = clipFromObject * Vec4(mesh.positions[i], perVertexW ? vertexW[i] : 1.0f);
      const uint32_t clip = clipOutcode(c, planes);
      ASSERT_EQ(sv[i].clipCode, clip) << i;
      ASSERT_EQ(sv[i].frustumCode, frustumOutcode(c)) << i;
      int32_t x = 0, y = 0;
      float depth = 0.0f, invW = 0.0f;
      if (clip == 0) {
        const double iw = 1.0 / static_cast<double>(c.w);
        x = static_cast<int32_t>(roundHalfAway((c.x * iw + 1.0) * (0.5 * w) * kSubpixelOne));
        y = static_cast<int32_t>(roundHalfAway((1.0 - c.y * iw) * (0.5 * h) * kSubpixelOne));
        depth = static_cast<float>(c.z * iw);
        invW = static_cast<float>(iw);
        ++projected;
      }
      ASSERT_EQ(sv[i].x, x) << i;
      ASSERT_EQ(sv[i].y, y) << i;
      ASSERT_EQ(std::bit_cast<uint32_t>(sv[i].depth), std::bit_cast<uint32_t>(depth)) << i;
      ASSERT_EQ(std::bit_cast<uint32_t>(sv[i].invW), std::bit_cast<uint32_t>(invW)) << i;
    }
    EXPECT_GT(projected, 300u);
    EXPECT_LT(projected, sv.size() - 300) << "some vertices need clipping";
  }
}

// The shade pass interpolates with the original triangle's barycentrics from its unsnapped
// vertices (interpolationPlanes): the point they give must project back onto the pixel centre —
// to float rounding, not to the 1/512 pixel of the snapped vertices — everywhere, including
// triangles crossing the near plane.
TEST(Raster, ShadingBarycentricsMatchExactReference) {
  Scene scene;
  scene.film.width = 160;
  scene.film.height = 120;
  scene.camera.fovYDegrees = 60.0f;
  scene.camera.near = 0.1f;
  // The eye 0.05 above the plane y = −1, pitched down 30°: the near plane's lower edge dips
  // below the ground, so triangles in view cross the near plane.
  scene.camera.worldFromCamera = glm::translate(DMat4(1.0), DVec3(0, -0.95, 0)) * glm::rotate(DMat4(1.0), glm::radians(-30.0), DVec3(1, 0, 0));
  Mesh m = gridMesh(12, -6.0f, -6.0f, 6.0f, 6.0f, 0.2f, 3);
  for (auto& p : m.positions) p = Vec3(p.x, -1.0f, p.y);  // a ground plane through the near plane
  m.bounds = {};
  for (auto& p : m.positions) m.bounds.extend(p);
  m.normals.assign(m.positions.size(), Vec3(0, 1, 0));
  scene.meshes.push_back(std::make_shared<const Mesh>(m));
  scene.materials.push_back(Material{});
  scene.instances.push_back({"g", 0, 0, DMat4(1.0)});
  RenderPlan plan = makeRenderPlan(scene);
  plan.visibilityState.cullBackFaces = false;
  SetupCounters c;
  TriangleBins bins = setupAndBin(plan.draws, plan.visibilityState, plan.viewport, c);
  ASSERT_EQ(plan.draws.size(), 1u);
  ASSERT_GT(c.clipped.load(), 0u) << "in " << c.trianglesIn.load() << " frustum-culled " << c.frustumCulled.load() << " setup " << c.setup.load();
  const ShadeContext ctx = prepareShading(scene, plan, nullptr);
  double worst = 0.0;
  size_t checked = 0;
  for (int tile = 0; tile < bins.grid.count(); ++tile) {
    TileRect rect = tileRect(bins.grid, tile);
    for (uint32_t ch = 0; ch < bins.chunks.size(); ++ch)
      for (uint32_t local : bins.chunks[ch].bin(tile)) {
        uint32_t id = (ch << kChunkShift) | local;
        rasterizeTriangle(bins.triangle(id), rect, [&](int x, int y, float) {
          const DVec3 b = originalBarycentricsDouble(ctx, bins, id, x, y);
          EXPECT_NEAR(b.x + b.y + b.z, 1.0, 1e-12);
          for (int k = 0; k < 3; ++k) EXPECT_GE(b[k], 0.0);
          // World position from b, projected back in double, lands on the pixel centre. Pixels
          // the snapped edge owns may lie up to 1/512 pixel outside the unsnapped triangle
          // (clamped to its edge there): only interior pixels are held to the tight bound.
          const uint32_t* tri = &m.indices[3 * bins.triangle(id).primitive];
          const DVec3 p = b.x * DVec3(m.positions[tri[0]]) + b.y * DVec3(m.positions[tri[1]]) + b.z * DVec3(m.positions[tri[2]]);
          const DVec4 clip = DMat4(plan.view.clipFromRender) * (plan.view.renderFromWorld * DVec4(p, 1.0));
          double sx = (clip.x / clip.w * 0.5 + 0.5) * scene.film.width, sy = (0.5 - clip.y / clip.w * 0.5) * scene.film.height;
          const double err = std::max(std::abs(sx - (x + 0.5)), std::abs(sy - (y + 0.5)));
          if (std::min({b.x, b.y, b.z}) > 1e-3) worst = std::max(worst, err);
          else EXPECT_LT(err, 1.0 / 256.0);
          ++checked;
        });
      }
  }
  EXPECT_GT(checked, 5000u);
  // Snapped vertices reproject up to 1/512 pixel off (measured 2.0e-3 before R12); unsnapped,
  // the double evaluation is exact to rounding (measured below 1e-9).
  EXPECT_LT(worst, 1e-7) << "perspective-correct barycentrics must reproject onto the pixel centre (pixels)";
  RecordProperty("worst_reprojection_px", fmt::format("{:.3g}", worst));
  std::cout << "worst interior reprojection " << worst << " px over " << checked << " pixels\n";
}

namespace {
// barycentricPlanes as it was written before it became a lane loop (glm's cross and dot,
// std::max over an initializer list, early returns): the formula the lanes must repeat bit for bit.
bool planesAsWritten(const DVec3 h[3], int width, int height, int originX, int originY, BarycentricPlanes& out) {
  DVec3 r[3];
  for (int k = 0; k < 3; ++k) r[k] = glm::cross(h[(k + 1) % 3], h[(k + 2) % 3]);
  const double det = glm::dot(h[0], r[0]);
  if (!(std::abs(det) > 0.0) || !std::isfinite(det)) return false;
  const double sx = 2.0 / width, sy = 2.0 / height;
  const double nx0 = sx * (originX + 0.5) - 1.0, ny0 = 1.0 - sy * (originY + 0.5);
  double largest = 0.0;
  for (int k = 0; k < 3; ++k) {
    out.a[k] = r[k].x * sx;
    out.b[k] = -r[k].y * sy;
    out.c[k] = r[k].x * nx0 + r[k].y * ny0 + r[k].z;
    largest = std::max({largest, std::abs(out.a[k]), std::abs(out.b[k]), std::abs(out.c[k])});
  }
  if (!(largest > 0.0) || !std::isfinite(largest)) return false;
  const double scale = (det > 0.0 ? 1.0 : -1.0) / largest;
  for (int k = 0; k < 3; ++k) {
    out.a[k] *= scale;
    out.b[k] *= scale;
    out.c[k] *= scale;
  }
  return true;
}
}  // namespace

// The planes in lanes (every lane count, every lane position) and one at a time give the bits of
// the formula as written, and refuse the same triangles: ordinary clip coordinates, dependent
// corners (det = 0), a corner at the eye, ±∞, NaN, 1e±300 and subnormal coordinates, −0.
TEST(Raster, BarycentricPlanesInLanesAreTheFormulasBits) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> odd = {0.0, -0.0, inf, -inf, nan, 1e300, -1e300, 1e-300, 4.9e-324, 1.0, -1.0};
  auto corners = [&](int i, DVec3 h[3]) {
    for (int k = 0; k < 3; ++k) h[k] = DVec3(u(rng), u(rng), 0.5 + std::abs(u(rng)));
    switch (i % 7) {
      case 1: h[2] = 0.5 * h[0] + 0.5 * h[1]; break;                           // dependent: det = 0
      case 2: h[1] = DVec3(0.0); break;                                        // a corner at the eye
      case 3: h[i % 3][(i / 3) % 3] = odd[size_t(i) % odd.size()]; break;      // one odd coordinate
      case 4: for (int k = 0; k < 3; ++k) h[k] *= (i % 2 ? 1e-160 : 1e160); break;  // over- and underflowing products
      case 5: h[0] = h[1]; break;                                              // two corners equal
      default: break;
    }
  };
  int refused = 0, lanesChecked = 0;
  for (int round = 0; round < 400; ++round) {
    const int n = 1 + round % BarycentricPlanesLanes::kLanes;
    const int width = 1 + round * 37 % 4000, height = 1 + round * 53 % 3000, ox = round * 64 % 4096, oy = round * 192 % 2048;
    BarycentricPlanesLanes lanes;
    DVec3 h[BarycentricPlanesLanes::kLanes][3];
    for (int j = 0; j < n; ++j) {
      corners(round * 16 + j, h[j]);
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) lanes.hom[k][c][j] = h[j][k][c];
    }
    for (int j = n; j < ((n + 7) & ~7); ++j)  // whole vectors: the contract's padding
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) lanes.hom[k][c][j] = lanes.hom[k][c][n - 1];
    barycentricPlanesLanes(n, width, height, ox, oy, lanes);
    for (int j = 0; j < n; ++j) {
      BarycentricPlanes want{}, one{};
      const bool ok = planesAsWritten(h[j], width, height, ox, oy, want);
      ASSERT_EQ(bool(lanes.ok[j]), ok) << "round " << round << " lane " << j;
      ASSERT_EQ(barycentricPlanes(h[j], width, height, ox, oy, one), ok) << "round " << round << " lane " << j;
      refused += !ok;
      ++lanesChecked;
      if (!ok) continue;
      for (int k = 0; k < 3; ++k) {
        const double got[3] = {lanes.a[k][j], lanes.b[k][j], lanes.c[k][j]}, single[3] = {one.a[k], one.b[k], one.c[k]};
        const double expect[3] = {want.a[k], want.b[k], want.c[k]};
        for (int e = 0; e < 3; ++e) {
          ASSERT_EQ(std::bit_cast<uint64_t>(got[e]), std::bit_cast<uint64_t>(expect[e])) << "round " << round << " lane " << j << " corner " << k << " plane term " << e;
          ASSERT_EQ(std::bit_cast<uint64_t>(single[e]), std::bit_cast<uint64_t>(expect[e])) << "round " << round << " lane " << j;
        }
      }
    }
  }
  EXPECT_GT(refused, 300) << "of " << lanesChecked << " lanes: the degenerate cases must be reached";
  EXPECT_LT(refused, lanesChecked / 2);
}

// The vertex stage's rounding equals std::llround: halfway cases away from zero, both signs,
// the values next to them, and a sweep of ordinary coordinates.
TEST(Raster, RoundHalfAwayIsLlround) {
  std::vector<double> xs = {0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 0.49999999999999994, -0.49999999999999994, 1e15 + 0.5, -1e15 - 0.5,
                            67108864.5, -67108864.5};
  for (double x = -70000.0; x <= 70000.0; x += 0.03125) xs.push_back(x);
  for (double x : std::vector<double>(xs)) {
    xs.push_back(std::nextafter(x, 1e300));
    xs.push_back(std::nextafter(x, -1e300));
  }
  for (double x : xs) ASSERT_EQ(roundHalfAway(x), std::llround(x)) << std::setprecision(17) << x;
}
