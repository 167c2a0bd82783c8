// The surface AOVs (world position, UV, albedo, instance and material ids): what the visible
// point is, computed from its triangle and barycentrics apart from the shading kernels, so that
// every path (the per-pixel and batched shade pass, the double-precision twin, ray-traced
// primaries) records the same thing and none of them pays for AOVs it was not asked for.
#pragma once
#include "film/film.h"
#include "raster/rasterizer.h"
#include "shading/surface_shader.h"

namespace glint {

// The AOVs of the point at barycentrics `bary` (of the original corners) of triangle `primitive`
// of scene instance `instance`. `duv` filters the albedo's textures (zero: the finest level).
// Position in double through the instance's double transform.
SurfaceAovs surfaceAovs(const ShadeContext& ctx, uint32_t instance, uint32_t primitive, const DVec3& bary, const UvDerivatives& duv);

// The visibility AOV of the shaded point `s` at pixel `i` (every light with a plane).
void writeVisibilityAovs(const ShadeContext& ctx, const SurfaceSample& s, Film& film, size_t i, TraceCounts& counts);

// The raster path's AOVs for every pixel of the tile `vis` holds, background included, from the
// same interpolation planes the shade pass uses (interpolationPlanes).
void writeSurfaceAovTile(const ShadeContext& ctx, const TriangleBins& bins, const TileTarget& vis, Film& film);

}  // namespace glint
