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
  // From the mesh's own unwrap (glTF TEXCOORD_1): charts share texels, every cell is the whole
  // atlas, and `owner` says which triangle bakes each texel (−1: none inside; dilated).
  bool fromTexcoord1 = false;
  std::vector<int32_t> owner;
  size_t claimedTexels = 0;      // texel centres inside some triangle
  size_t overlappingTexels = 0;  // … strictly inside a second one too (shared edges do not count)
  bool outsideUnitSquare = false;
  // A usable unwrap: inside [0, 1]² and (nearly) free of overlaps (≤ 1 % of its texels).
  bool validUnwrap() const { return !outsideUnitSquare && claimedTexels > 0 && overlappingTexels * 100 <= claimedTexels; }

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

// The atlas from the mesh's TEXCOORD_1 unwrap (check validUnwrap(): TEXCOORD_1 is not always a
// light-map unwrap — MultiUVTest's maps every face onto one square): square, sized so that the unwrap holds `density` texels per unit on average
// (at most maxSize); each texel is owned by the first triangle containing its centre.
Lightmap makeLightmapFromTexcoord1(const Mesh& mesh, const Mat4& renderFromObject, float density, int maxSize);

// Fills texels that no triangle owns from owned neighbours (average of the owned 8-neighbours,
// `passes` rings), so that bilinear taps across chart borders read no black.
void dilateLightmap(Lightmap& lm, int passes);

// Barycentrics of texel-space point q in a chart, clamped onto the triangle (for gutter texels).
Vec3 chartBarycentrics(const LightmapChart& c, const Vec2& q);

}  // namespace glint
