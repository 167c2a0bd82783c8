// What a pixel's surface point is: the original triangle's perspective-correct barycentrics from
// its unsnapped clip-space vertices in double (raster/barycentric_planes.h), or from the snapped
// set-up triangle where those are degenerate. One triangle at a time, or a tile's triangles in
// lanes (the shade pass sets them up so, in the order it will meet them): the same bits.
#pragma once
#include "raster/barycentric_planes.h"
#include "raster/rasterizer.h"
#include "shading/surface_shader.h"

namespace glint {

// The interpolation planes of visible triangle `id` relative to pixel (originX, originY).
BarycentricPlanes interpolationPlanes(const ShadeContext& ctx, const TriangleBins& bins, uint32_t id, int originX, int originY);
// The same for triangles ids[0 … n), 1 ≤ n ≤ BarycentricPlanesLanes::kLanes: lane j of lanes.a,
// .b and .c is triangle ids[j]'s (every lane, the snapped fallback included).
void interpolationPlanesLanes(const ShadeContext& ctx, const TriangleBins& bins, const uint32_t* ids, int n, int originX, int originY,
                              BarycentricPlanesLanes& lanes);
// Those barycentrics at pixel (px, py), evaluated in double (the shading loop's float planes are
// tested against them; the precision reference shades with them).
DVec3 originalBarycentricsDouble(const ShadeContext& ctx, const TriangleBins& bins, uint32_t id, int px, int py);

}  // namespace glint
