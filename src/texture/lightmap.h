// Light maps: one light's diffuse lighting and shadowing of one object, stored per texel of an
// automatic atlas and looked up where the object is shaded.
//
// Atlas: one chart per triangle (no seams shared between triangles to get wrong), laid out
// isometrically at `density` texels per scene unit — the longest edge along u, the apex above it
// — in a cell with a one-texel gutter, cells shelf-packed. Gutter texels are baked at the nearest
// point of their own triangle (dilation by construction), so bilinear lookups at a chart's border
// read values continuous with its inside: no dark seams.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "core/math.h"
#include "scene/scene.h"

namespace glint {

struct LightmapChart {
  Vec2 corner[3];          // texel coordinates of the triangle's corners (texel centres at i + ½)
  int x0, y0, x1, y1;      // the cell in the atlas, half-open, gutter included
};

struct Lightmap {
  int width = 0, height = 0;
  float density = 0.0f;              // texels per unit actually used (lowered to fit max_size²)
  std::vector<LightmapChart> charts;  // per triangle of the mesh (degenerate ones get an empty cell)
  std::vector<Vec4> texels;           // width × height: rgb = diffuse irradiance factor, a = visibility

  // Bilinear lookup at barycentrics `b` of triangle `primitive` (clamped to the cell).
  Vec4 sample(uint32_t primitive, const Vec3& b) const;
};

// One light's maps: per instance, null for the instances it does not bake.
struct LightLightmaps {
  std::vector<std::unique_ptr<Lightmap>> perInstance;
};

// Lays out the atlas of `mesh` placed by `renderFromObject` (texels not yet baked). Throws
// InputError when even one texel per triangle would exceed maxSize².
Lightmap makeLightmapAtlas(const Mesh& mesh, const Mat4& renderFromObject, float density, int maxSize, const std::string& objectName);

// Barycentrics of texel-space point q in a chart, clamped onto the triangle (for gutter texels).
Vec3 chartBarycentrics(const LightmapChart& c, const Vec2& q);

}  // namespace glint
