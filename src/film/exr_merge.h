// `glint merge`: crop windows of one render (`glint render --crop`, each an EXR whose data window
// sits inside the full frame's display window) joined into the full frame's EXR, bit for bit the
// file a single render writes: each pixel's channels are copied in their stored type (half, float,
// uint32), never converted, in the same channel order, compression and attributes.
//
// Refused (InputError, nothing written): a tile that is not such an EXR, tiles of different
// renders (their display windows, channels, types, compression, or the glint:scene, glint:overrides,
// glint:version and glint:techniques attributes differ), and tiles that overlap or leave pixels
// of the frame uncovered — each named.
//
// The frame is written strip by strip (exr_writer's strips), each strip's rows read from the tiles
// that cover it: memory is one strip, whatever the frame's size. The merged file keeps every
// attribute of the tiles but glint:crop; glint:renderSeconds becomes the tiles' sum.
#pragma once
#include <string>
#include <vector>

namespace glint {

struct MergeSummary {
  int width = 0, height = 0, channels = 0;
  size_t tiles = 0;
};

MergeSummary mergeExrTiles(const std::vector<std::string>& tiles, const std::string& output);

}  // namespace glint
