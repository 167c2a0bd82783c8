// Shadows decided per pixel of the visibility buffer: stencil shadow volumes and projected planar
// shadows. Both are stencil passes over a tile after its visibility pass, against the tile's own
// depth, so no frame-sized depth or stencil buffer is needed; the shade pass then reads, per pixel
// and light, whether the light reaches the surface. (OpenGL would redraw the scene additively per
// light with the stencil test "equal 0"; with a visibility buffer the lighting pass reads the
// stencil instead, which is the same result without the colour passes.)
#pragma once
#include <vector>

#include "scene/view.h"
#include "raster/rasterizer.h"
#include "raster/triangle_setup.h"
#include "scene/scene.h"

namespace glint {

struct ScreenShadowLight {
  uint32_t light = 0;
  ShadowTechnique technique = ShadowTechnique::Stencil;
  TriangleBins bins;       // the volumes' or flattened occluders' triangles, binned to the frame's tiles
  PassState state;
  std::vector<char> isReceiver;  // projective: per instance
  std::string summary;     // for --stats: technique choice and counts
  uint64_t triangles = 0;
};

struct ScreenShadows {
  std::vector<ScreenShadowLight> lights;  // one slot per light that uses a screen-space technique
  std::vector<int> slotOfLight;           // per scene light: its slot, or −1
  bool empty() const { return lights.empty(); }
};

// Builds the volumes or projections of every light whose effective technique is stencil or
// projective (`techniques`, per light) and sets them up against the view.
ScreenShadows prepareScreenShadows(const Scene& scene, const View& view, const Viewport& viewport, const std::vector<ShadowTechnique>& techniques);

// Runs every slot's stencil pass over `tile` against `vis` (its depth and triangle ids from
// `visibility`, whose draws map to instances through `drawInstance`), writing
// lit[slot · kPixels + pixel] = 1 where the slot's light reaches the visible surface; `stencil` is
// kPixels of scratch; `sample`: the pixels' sample position `vis` was rasterized at (a
// multisampled frame resolves each sample's target). Returns fragments drawn.
uint64_t resolveScreenShadows(const ScreenShadows& shadows, const TriangleBins& visibility, const std::vector<uint32_t>& drawInstance, int tile,
                              const TileTarget& vis, uint32_t* stencil, uint8_t* lit, SampleOffset sample = {});

}  // namespace glint
