// Ray-traced primary visibility (render.primary = "raytraced"): one camera ray through each pixel
// centre, shaded exactly as the raster pass shades its pixels. Used to cross-check the
// rasterizer: away from silhouettes the two agree.
#pragma once
#include "film/film.h"
#include "raster/rasterizer.h"
#include "shading/shade_pass.h"

namespace glint {
ShadeCounts tracePrimaryTile(const ShadeContext& ctx, const TileRect& rect, Film& film);
}
