// Projective planar shadows (Blinn 1988, the lecture's shadowProjectionMatrix(light, plane)):
// every occluder is flattened onto the receiver's plane P along the rays from the light L,
//   M = (P·L)·I − L·Pᵀ,   M·v = (P·L)·v − (P·v)·L,
// with L homogeneous: (position, 1) for point and spot lights, (−direction, 1·0) for directional
// ones. The flattened triangles are drawn through the stencil buffer: 1 where the receiver is
// visible, a fragment passes only where the stencil is 1 and increments it, so overlapping
// shadows count once (no double-darkening) and nothing lands outside the receiver.
//
// Degenerate configurations, detected and skipped rather than drawn as anti-shadows:
//  - the light in the receiver's plane (P·L = 0, within a relative 1e-6): M is singular; no shadow;
//  - occluder parts below the plane (P·v < 0, on the far side from the light): they cannot shadow
//    the lit side; clipped away;
//  - occluder parts beyond the light (P·v ≥ P·L for a point light): M sends them to the other side
//    of the light, with w ≤ 0 — the classic anti-shadow; clipped away.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "scene/view.h"
#include "raster/pass_state.h"
#include "scene/scene.h"

namespace glint {

// shadowProjectionMatrix(light, plane) as in the lecture, column-major like glm: maps a
// homogeneous point to its shadow on `plane` (a, b, c, d: ax + by + cz + d = 0).
DMat4 shadowProjectionMatrix(const DVec4& light, const DVec4& plane);

struct ProjectedShadows {
  std::unique_ptr<Mesh> mesh;  // flattened occluders in render space (positions, indices); draws point to it
  std::vector<DrawItem> draws;
  std::vector<uint32_t> receiverInstances;
  bool degenerate = false;  // the light lies in the plane: nothing drawn
  size_t trianglesClipped = 0;  // occluder triangles cut at the plane or behind the light
  std::string why;
};

ProjectedShadows buildProjectedShadows(const Scene& scene, const View& view, const Light& light);

// Stencil state: test EQUAL 1, increment on pass, no depth test (the shadow lies on the receiver).
PassState projectedShadowState();

}  // namespace glint
