// Makes a loaded mesh safe to render: drops triangles that cannot be drawn (an index out of
// range, a repeated index, a non-finite vertex, zero area) and repairs attributes (missing,
// zero-length or NaN normals are recomputed from the faces; NaN UVs become 0). Counts what
// it did so the loader can warn.
#pragma once
#include <string>

#include "scene/scene.h"

namespace glint {

struct RepairReport {
  size_t badIndex = 0, repeatedIndex = 0, nonFiniteVertex = 0, zeroArea = 0;
  size_t normalsComputed = 0, normalsRepaired = 0, uvsRepaired = 0;
  bool anything() const { return badIndex + repeatedIndex + nonFiniteVertex + zeroArea + normalsRepaired + uvsRepaired > 0; }
  std::string describe() const;
};

// Validates and repairs `mesh` in place; fills mesh.bounds.
RepairReport repairMesh(Mesh& mesh);

}  // namespace glint
