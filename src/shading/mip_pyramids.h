// The mip pyramids a frame will read, built before its tiles run.
//
// A pyramid is otherwise built lazily, on the first lookup that needs a level above 0: inside a
// tile, where the one thread that builds it holds up every other tile that reads the texture
// (a real glTF asset's 2048² sRGB textures took 0.3 s of a 0.5 s raster+shade that way).
// Built here, the textures go in parallel and each level's rows too.
#pragma once
#include "scene/scene.h"

namespace glint {

// Builds the pyramid of every image a material of `scene` reads through a filter that uses mip
// levels (readsMipLevels), in every binding the shading reads (Material::forEachShadingBinding):
// the colour maps, normal and height maps and glTF's PBR textures. Not the alpha map, which the
// alpha mask reads at its finest level. Returns how many pyramids this call built (0: none
// needed, or all built).
int buildMipPyramids(const Scene& scene);

}  // namespace glint
