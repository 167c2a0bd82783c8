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
  size_t normalsComputed = 0, normalsRepaired = 0, uvsRepaired = 0, colorsRepaired = 0;
  bool anything() const { return badIndex + repeatedIndex + nonFiniteVertex + zeroArea + normalsRepaired + uvsRepaired + colorsRepaired > 0; }
  void add(const RepairReport& r) {
    badIndex += r.badIndex; repeatedIndex += r.repeatedIndex; nonFiniteVertex += r.nonFiniteVertex; zeroArea += r.zeroArea;
    normalsComputed += r.normalsComputed; normalsRepaired += r.normalsRepaired; uvsRepaired += r.uvsRepaired; colorsRepaired += r.colorsRepaired;
  }
  std::string describe() const;
};

// Validates and repairs `mesh` in place; fills mesh.bounds.
RepairReport repairMesh(Mesh& mesh);

}  // namespace glint
