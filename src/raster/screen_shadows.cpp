#include "raster/screen_shadows.h"

#include <fmt/format.h>

#include "raster/projective_shadow.h"
#include "raster/shadow_volume.h"

namespace glint {

ScreenShadows prepareScreenShadows(const Scene& scene, const View& view, const Viewport& viewport, const std::vector<ShadowTechnique>& techniques) {
  ScreenShadows out;
  out.slotOfLight.assign(scene.lights.size(), -1);
  std::vector<MeshAdjacency> adjacency;  // built once per mesh, only if some light uses volumes
  for (uint32_t i = 0; i < scene.lights.size(); ++i) {
    const ShadowTechnique t = techniques[i];
    if (t != ShadowTechnique::Stencil && t != ShadowTechnique::Projective) continue;
    const Light& light = scene.lights[i];
    ScreenShadowLight slot;
    slot.light = i;
    slot.technique = t;
    SetupCounters counters;
    if (t == ShadowTechnique::Stencil) {
      if (adjacency.empty())
        for (const auto& m : scene.meshes) adjacency.push_back(meshAdjacency(*m));
      ShadowVolumes volumes = buildShadowVolumes(scene, view, light, adjacency);
      slot.state = shadowVolumeState(volumes.zFail, light.stencil.bits);
      slot.bins = setupAndBin(volumes.draws, slot.state, viewport, counters);
      slot.triangles = volumes.triangles;
      slot.summary = fmt::format("{}; {} volume triangles, {} silhouette edges{}", volumes.why, volumes.triangles, volumes.silhouetteEdges,
                                 volumes.openCasters ? fmt::format("; {} caster(s) not closed meshes: every triangle casts its own prism (open-edge extrusion)", volumes.openCasters) : "");
    } else {
      ProjectedShadows projected = buildProjectedShadows(scene, view, light);
      slot.state = projectedShadowState();
      slot.bins = setupAndBin(projected.draws, slot.state, viewport, counters);
      slot.isReceiver.assign(scene.instances.size(), 0);
      for (uint32_t r : projected.receiverInstances) slot.isReceiver[r] = 1;
      slot.triangles = projected.mesh ? projected.mesh->triangleCount() : 0;
      slot.summary = projected.why;
    }
    out.slotOfLight[i] = static_cast<int>(out.lights.size());
    out.lights.push_back(std::move(slot));
  }
  return out;
}

uint64_t resolveScreenShadows(const ScreenShadows& shadows, const TriangleBins& visibility, const std::vector<uint32_t>& drawInstance, int tile,
                              const TileTarget& vis, uint32_t* stencil, uint8_t* litSlots, SampleOffset sample) {
  constexpr int kPixels = TileTarget::kPixels;
  uint64_t fragments = 0;
  for (size_t s = 0; s < shadows.lights.size(); ++s) {
    const ScreenShadowLight& slot = shadows.lights[s];
    uint8_t* lit = litSlots + s * kPixels;
    if (slot.technique == ShadowTechnique::Projective) {
      // Stencil 1 where the receiver is the visible surface; flattened occluders raise it to 2.
      for (int i = 0; i < kPixels; ++i) {
        const uint32_t id = vis.id[i];
        stencil[i] = id != kNoTriangle && slot.isReceiver[drawInstance[visibility.triangle(id).draw]] ? 1u : 0u;
      }
    } else {
      std::fill(stencil, stencil + kPixels, 0u);
    }
    if (!slot.bins.chunks.empty()) fragments += stencilTile(slot.bins, tile, slot.state, vis.depth, stencil, sample);
    for (int i = 0; i < kPixels; ++i)
      lit[i] = slot.technique == ShadowTechnique::Projective ? (stencil[i] != 2u) : (stencil[i] == 0u);
  }
  return fragments;
}

}  // namespace glint
