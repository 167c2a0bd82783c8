// The shading pass (a deferred resolve of the visibility buffer): for each pixel the
// rasterizer kept, reconstruct the surface point from the triangle id with perspective-correct
// barycentrics, shade it with Blinn-Phong and fog, and write the film and AOVs. Every visible
// pixel is shaded exactly once, whatever the overdraw.
#pragma once
#include "film/film.h"
#include "plan/render_plan.h"
#include "raster/barycentric_planes.h"
#include "raster/multisample.h"
#include "raster/rasterizer.h"
#include "shading/interpolation_planes.h"
#include "shading/surface_shader.h"

namespace glint {

struct ShadeCounts {
  uint64_t shaded = 0;
  uint64_t batched = 0;    // of shaded: through a ShadeBatch
  uint64_t nonFinite = 0;  // pixels whose shading gave NaN/Inf, written as 0 (tests keep it 0)
  uint64_t edgePixels = 0;  // multisampled: pixels shaded by fragment (their samples differ)
  uint64_t setups = 0;         // triangles' shading set-ups (a tile sets up each triangle it meets, at least once)
  uint64_t setupsInLanes = 0;  // of setups: their interpolation planes set up in lanes with the tile's others
  TraceCounts rays;
};

// Writes one shaded pixel (colour after fog, AOVs) and counts it.
void writeShadedPixel(const ShadeContext& ctx, const SurfaceSample& s, size_t pixel, Film& film, ShadeCounts& counts);
// The colour writeShadedPixel writes (shaded, fogged, non-finite results as 0, counted), and the
// point's view depth in `z`.
Rgb shadedColor(const ShadeContext& ctx, const SurfaceSample& s, ShadeCounts& counts, float& z);

// Shades the pixels of the tile `vis` holds (background included); `screenLit` is the tile's
// screen-space shadow results (slot-major, TileTarget::kPixels per slot), null without any.
// Multisampled (`msaa`, whose resolve made `vis` and `screenLit`): the pixels whose samples agree
// are shaded from `vis` as above, the others fragment by fragment and box-resolved
// (raster/multisample.h).
ShadeCounts shadeTile(const ShadeContext& ctx, const TriangleBins& bins, const TileTarget& vis, Film& film, const uint8_t* screenLit = nullptr,
                      MultisampleTile* msaa = nullptr);
// The precision reference (R5): the same pixels — the same visibility buffer — reconstructed and
// shaded in double: barycentrics from the unsnapped vertices in double, vertices and normals transformed
// by the scene's double transforms, Blinn-Phong and fog evaluated with T = double, rounded to
// float once when written. Untextured terms, every light visible: shadows are binary decisions,
// not arithmetic, so a comparison renders the float side without shadows too.
ShadeCounts shadeTileInDouble(const ShadeContext& ctx, const TriangleBins& bins, const TileTarget& vis, Film& film);

// The visibility AOV of the tile `vis` holds (film.hasVisibility()): each pixel's point as the
// shade pass reconstructs it, each light's visibility as its shading reads it
// (surfaceLightVisibility; `screenLit` as for shadeTile). Returns the shadow rays it traced.
TraceCounts writeVisibilityTile(const ShadeContext& ctx, const TriangleBins& bins, const TileTarget& vis, Film& film, const uint8_t* screenLit);

// Per-sample ray-traced shadows of a multisampled frame (render.msaa): for each pixel of `target`
// (one sample's visibility, rasterized at `sample`) that sees a surface, the point at that sample
// on it, and for each light of `lights` the visibility its shading would read there as a ray:
// lit[k · TileTarget::kPixels + pixel] = 1 where lights[k] is not occluded (or does not reach).
// The resolve then splits a pixel's samples by it, as by a stencil mask. Returns the rays traced.
TraceCounts traceSampleShadows(const ShadeContext& ctx, const TriangleBins& bins, const TileTarget& target, SampleOffset sample,
                               const std::vector<uint32_t>& lights, uint8_t* lit);

// Writes the background into a tile no triangle touches.
void fillBackground(const ShadeContext& ctx, const TileRect& rect, Film& film);

}  // namespace glint
