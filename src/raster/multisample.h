// Multisampling (render.msaa): coverage and depth per sample, shading per pixel and primitive.
//
// A tile is rasterized once per sample position of the standard pattern, each sample into its
// own TileTarget (and each technique's tile step, the stencil passes, run per sample against
// that sample's depth, as GL's per-sample stencil does). The resolve then looks at each pixel's
// samples: where they all see the same triangle with the same screen-space shadow results (by
// far the most pixels) the pixel is shaded once at its centre, exactly as without MSAA; where
// they differ, each distinct (triangle, shadow results) group is a fragment, shaded once at the
// centroid of its samples (inside the triangle, as GL's centroid interpolation) and weighted by
// its share of the samples: a box resolve.
#pragma once
#include <array>
#include <memory>
#include <vector>

#include "raster/rasterizer.h"
#include "raster/sample_pattern.h"

namespace glint {

// One group of a pixel's samples that see the same triangle (or the background).
struct PixelFragment {
  uint16_t pixel = 0;        // in the tile (TileTarget layout)
  uint8_t firstSample = 0;   // its lowest sample: the screen-space shadow masks it reads are that sample's
  uint8_t samples = 0;       // how many of the pixel's samples it covers
  uint32_t id = kNoTriangle; // the triangle, or kNoTriangle for the background
  float dx = 0.0f, dy = 0.0f;  // its shading position: the centroid of its samples, in pixels from the centre
};

// What the resolve hands the shade pass besides the single-sample view of the tile.
struct ResolvedSamples {
  std::array<uint8_t, TileTarget::kPixels> edge{};  // 1: the pixel's samples differ, it is shaded by fragments
  std::vector<PixelFragment> fragments;             // the edge pixels', in pixel order
  std::vector<Rgb> color;                           // the shade pass's colour per fragment (scratch)
  std::vector<uint8_t> lit;  // per pixel, slot-major: the masks of its centre-shaded view (below)
};

// Per-thread storage of a multisampled tile: a target and the lit masks per sample.
struct MultisampleTile {
  SamplePattern pattern;
  int slots = 0;  // screen-space shadow slots
  std::vector<std::unique_ptr<TileTarget>> samples;
  std::vector<uint8_t> lit;  // sample-major, then slot-major, TileTarget::kPixels each
  ResolvedSamples resolved;
  MultisampleTile(const SamplePattern& p, int screenSlots);
  uint8_t* litOf(int sample) { return lit.data() + size_t(sample) * size_t(slots) * TileTarget::kPixels; }
  const uint8_t* litOf(int sample) const { return lit.data() + size_t(sample) * size_t(slots) * TileTarget::kPixels; }
};

// Resolves `tile`'s samples (rasterized, their tile steps run) into `vis` and tile.resolved. `vis`
// gets, per pixel, the triangle most of its samples see (ties: the lowest sample; the background
// only where no triangle is seen) with that sample's depth: the single-sample view the AOV passes read.
void resolveSamples(MultisampleTile& tile, TileTarget& vis);

}  // namespace glint
