// Built-in shapes, each centred at the origin of its object space.
#pragma once
#include "scene/scene.h"

namespace glint {
// A square in the XZ plane (normal +Y), size × size, with `subdivisions` quads per side.
Mesh makePlane(float sizeX, float sizeZ, int subdivisions);
// An axis-aligned box with the given full extents; flat-shaded faces, 24 vertices.
Mesh makeBox(Vec3 size);
// A UV sphere with `tessellation` segments around and tessellation/2 rings; smooth normals.
Mesh makeSphere(float radius, int tessellation);
// A torus around +Y in the XZ plane: `tessellation` segments around the ring, tessellation/2
// (≥ 3) around the tube; smooth normals; closed (seam positions repeat exactly).
Mesh makeTorus(float majorRadius, float minorRadius, int tessellation);
}  // namespace glint
