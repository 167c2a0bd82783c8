// Setup and binning (the "setup" and "bins" of llvmpipe's split): transforms vertices to clip
// space, culls, clips, snaps triangles to fixed point, and files each one in the screen tiles
// its bounding box touches. The result is consumed by the per-tile rasterizer and by the
// shading pass, which looks triangles up by id.
//
// Work is split into chunks by position in the submission order, never by thread, so the bins
// and therefore the image are identical for any number of threads.
#pragma once
#include <atomic>
#include <span>
#include <vector>

#include "core/large_buffer.h"
#include "raster/clipper.h"
#include "raster/pass_state.h"

namespace glint {

constexpr uint32_t kNoTriangle = 0xffffffffu;
constexpr uint32_t kNotClipped = 0xffffffffu;

// A triangle ready to rasterize. Vertices are ordered so that the signed area is positive
// (edge functions are ≥ 0 inside); `corner` maps them back to the original triangle.
struct SetupTriangle {
  int32_t x[3], y[3];  // fixed point, y down
  float depth[3];      // reversed-Z depth z/w
  float invW[3];       // 1/w, for perspective-correct interpolation
  uint32_t draw;       // index into the pass's draw list
  uint32_t primitive;  // triangle index in the mesh
  uint32_t clip;       // kNotClipped, or index into the chunk's clip records
  uint8_t corner[3];   // which original corner each vertex is (unclipped triangles)
  uint8_t backFacing;
};

// A vertex after the vertex stage (set-up's scratch). x, y, depth and invW are valid only when
// `clipCode` is 0.
struct ScreenVertex {
  int32_t x, y;          // fixed point, y down
  float depth, invW;
  uint32_t clipCode;     // near, far, guard band: non-zero means the triangle needs clipping
  uint32_t frustumCode;  // the view frustum proper, for culling
};

// Barycentric coordinates, with respect to the original triangle, of a clipped triangle's vertices.
struct ClipRecord {
  Vec3 bary[3];
};

struct SetupCounters {
  std::atomic<uint64_t> trianglesIn{0}, frustumCulled{0}, backfaceCulled{0}, degenerate{0}, clipped{0}, setup{0};
};

// Triangle ids in the visibility buffer: chunk in the top 8 bits, index within the chunk below.
constexpr int kChunkShift = 24;
constexpr uint32_t kMaxChunks = 256;
constexpr uint32_t kMaxTrianglesPerChunk = 1u << kChunkShift;

struct TriangleChunk {
  FrameVector<SetupTriangle> triangles;
  std::vector<ClipRecord> clips;
  // The bins, flattened (a counting sort after setup rather than a growing vector per tile):
  // tile t holds the indices into `triangles` binEntries[binStart[t] .. binStart[t + 1]), in order.
  std::vector<uint32_t> binStart;
  FrameVector<uint32_t> binEntries;

  // Set-up scratch: the tiles each triangle touches, until the chunk is binned.
  struct TileSpan {
    uint16_t tx0, ty0, tx1, ty1;  // tiles per axis ≤ 4·16384/64 (supersampled films) fit
  };
  std::vector<TileSpan> spans;

  std::span<const uint32_t> bin(int tile) const { return {binEntries.data() + binStart[tile], binStart[tile + 1] - binStart[tile]}; }
};

struct TriangleBins {
  TileGrid grid;
  std::vector<TriangleChunk> chunks;

  // The vertex stage's output per draw, scratch of set-up. setupAndBinInto keeps it (its pages
  // are reused by the next frame, like the chunks'); releaseScratch frees it for a render that
  // does not repeat, so that rasterization does not hold it.
  std::vector<FrameVector<ScreenVertex>> vertexScratch;
  void releaseScratch() { std::vector<FrameVector<ScreenVertex>>().swap(vertexScratch); }

  const SetupTriangle& triangle(uint32_t id) const { return chunks[id >> kChunkShift].triangles[id & (kMaxTrianglesPerChunk - 1)]; }
  const ClipRecord& clipRecord(uint32_t id, uint32_t clip) const { return chunks[id >> kChunkShift].clips[clip]; }
  size_t triangleCount() const;
  bool tileIsEmpty(int tile) const {
    for (const auto& c : chunks)
      if (c.binStart[tile + 1] != c.binStart[tile]) return false;
    return true;
  }
};

// Runs vertex transform, culling, clipping, setup and binning for `draws` (parallel, deterministic).
TriangleBins setupAndBin(const std::vector<DrawItem>& draws, const PassState& state, const Viewport& viewport, SetupCounters& counters);
// The same into `out`, reusing the storage its chunks and vertex scratch already have: repeated
// frames then touch no fresh pages (the first frame's page faults cost more than the set-up
// itself at 5 M triangles). The scratch stays in `out` (releaseScratch).
void setupAndBinInto(const std::vector<DrawItem>& draws, const PassState& state, const Viewport& viewport, SetupCounters& counters,
                     TriangleBins& out);

}  // namespace glint
