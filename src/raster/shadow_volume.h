// Stencil shadow volumes (the lecture's "shadow volumes", Crow 1977; Heidmann's stencil counting;
// Everitt & Kilgard's robust z-fail). For each caster the volume is the region its light-facing
// surface hides from the light: near caps (the light-facing triangles themselves), sides (the
// silhouette edges extruded to infinity) and far caps (the caps projected to infinity; a
// directional light's far cap is one point and is left out). Extruded vertices are homogeneous
// with w = 0, so the volume is closed and reaches infinity exactly; the pass draws it without
// far-plane clipping (PassState::farClip) so that the far cap is not clipped away.
//
// Counting against the visible depth, lit ⇔ count = 0:
//   z-pass: +1 for front faces, −1 for back faces where the depth test passes (in front of the surface);
//   z-fail: +1 for back faces, −1 for front faces where it fails (behind the surface) — right even
//           when the camera is inside a volume or the near plane cuts one.
//
// Volumes are built in each caster's object space and drawn with the visibility pass's own
// clipFromObject, so a near cap rasterizes bit-identically to the surface it lies on: the strict
// depth test makes that tie "behind", which is the consistent answer for both counts.
//
// A closed mesh (every edge, after welding equal positions, shared by two triangles in opposite
// directions) uses its light-facing triangles. A mesh that is not closed cannot bound a volume;
// it is reported, and every triangle then casts its own prism, turned to face the light (the
// union of per-triangle volumes, whose shared sides cancel), so open surfaces shadow as ray
// tracing sees them.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "scene/view.h"
#include "raster/pass_state.h"
#include "raster/triangle_setup.h"
#include "scene/scene.h"

namespace glint {

// Edge structure of a mesh after welding vertices with equal positions.
struct MeshAdjacency {
  std::vector<uint32_t> weld;  // per vertex: the first vertex with the same position
  bool closed = true;
  size_t openEdges = 0;        // edges not shared by exactly two oppositely wound triangles
};
MeshAdjacency meshAdjacency(const Mesh& mesh);

// One caster's volume, in its object space: positions with homogeneous w (1, or 0 at infinity).
struct ShadowVolumeMesh {
  Mesh mesh;  // positions and indices only
  std::vector<float> w;
  uint32_t instance = 0;
};

struct ShadowVolumes {
  std::vector<std::unique_ptr<ShadowVolumeMesh>> volumes;
  std::vector<DrawItem> draws;  // point into `volumes`, with the view's clipFromObject per caster
  bool zFail = false;
  std::string why;              // why z-pass or z-fail
  size_t openCasters = 0;       // casters that are not closed meshes
  size_t silhouetteEdges = 0;
  size_t triangles = 0;
};

// Builds the volumes of `light` for every instance of `scene`, and decides z-pass or z-fail
// (StencilMode::Auto: z-fail when the camera may be inside some volume).
ShadowVolumes buildShadowVolumes(const Scene& scene, const View& view, const Light& light, const std::vector<MeshAdjacency>& adjacency);

// The stencil state of the chosen counting (counters of `bits` bits, wrapping).
PassState shadowVolumeState(bool zFail, int bits);

// Whether the camera (a ball of radius `nearRadius` around the render-space origin) may lie in
// the shadow of render-space `bounds` from `light` (render-space `lightPosition`): conservative,
// exact for the box itself.
bool cameraMayBeShadowed(const Light& light, const Vec3& lightPosition, const Bounds3& bounds, float nearRadius);

}  // namespace glint
